-- Volumes from Lua: closed solids round-trip through a level set; bad input is
-- refused with a message naming the problem and this file's line.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local box = S.grid { size = {10, 10}, cells = {10, 10} }:extrude { depth = 4 }
local v = S.volume.from_mesh(box, { voxel = 0.25 })
T.check(tostring(v):find("^strata.Volume: %d+ active voxels") ~= nil, tostring(v))
T.check(v:voxel_count() > 1000 and v:voxel_size() == 0.25 and v:band() == 3)
local lo, hi = v:bounds()
T.near(lo[1], -5, 1.0, "bounds x min")
T.near(hi[2], 0, 1.0, "bounds y max")
local est = S.volume.estimate(box, { voxel = 0.25 })
T.check(est >= v:voxel_count() * 0.5, "estimate is not far below the real count")

local m = v:to_mesh {}
T.check(m:edges().closed, "to_mesh is closed")
T.near(m:signed_volume(), 10 * 10 * 4, 10 * 10 * 4 * 0.03, "volume kept within 3%")
T.check(not m:has_nonfinite())
local inflated = v:to_mesh { offset = 0.5 }
T.check(inflated:signed_volume() > m:signed_volume(), "a positive offset grows the surface")

-- the same input meshes to the same bytes
T.check(S.volume.from_mesh(box, { voxel = 0.25 }):to_mesh {}:hash() == m:hash())

-- save and load
local path = S.out "box.vdb"
v:save(path)
local back = S.volume.load(path)
T.check(back:voxel_count() == v:voxel_count() and back:hash() == v:hash(), "vdb round trip")

-- bad input
T.raises(function() S.volume.from_mesh(box, { voxel = 0 / 0 }) end, "voxel")
T.raises(function() S.volume.from_mesh(box, { voxel = -1 }) end, "voxel")
T.raises(function() S.volume.from_mesh(box, { voxel = 0 }) end, "voxel")
T.raises(function() S.volume.from_mesh(box) end, "voxel")
T.raises(function() S.volume.from_mesh(box, {}) end, "'voxel' (the voxel size in metres) is required")
T.raises(function() S.volume.from_mesh(box, { voxel = 1, band = 0 }) end, "'band' must be at least 1")
T.raises(function() S.volume.from_mesh(box, { voxle = 1 }) end, "unknown option 'voxle'")
T.check(math.type(est) == "integer", "estimates are whole numbers")
T.raises(function() S.volume.from_mesh(S.grid { size = {4, 4}, cells = {2, 2} }, { voxel = 0.5 }) end, "numbered from 1")
T.raises(function() S.volume.from_mesh(box, { voxel = 0.0005 }) end, "test_volume.lua:")
T.raises(function() S.volume.load(S.out "none.vdb") end, "none.vdb")
T.raises(function() v:to_mesh { adaptivity = 2 } end, "adaptivity")

-- open meshes: a sheet as a shell, a box without its top by winding number
local sheet = S.grid { size = { 6, 6 }, cells = { 12, 12 } }
local shell = S.volume.from_mesh(sheet, { voxel = 0.1, fill = "shell", thickness = 0.5 }):to_mesh {}
T.check(shell:edges().closed, "a shell around a sheet is closed")
-- area x thickness, plus the rounded rim: half a cylinder of radius 0.25 m along the 24 m border
local expect = 36 * 0.5 + 24 * math.pi * 0.25 ^ 2 / 2
T.near(shell:signed_volume(), expect, expect * 0.04, "shell volume")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, fill = "solid" }) end, "'fill' must be")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, thickness = 1 }) end, "'thickness' applies only")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, fill = "shell", thickness = -1 }) end, "'thickness' must be")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.5 }) end, 'fill = "winding"')

T.done()
