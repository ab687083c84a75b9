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
T.check(est.voxels >= v:voxel_count() * 0.5, "estimate is not far below the real count")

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
T.raises(function() S.volume.from_mesh(box) end, "S.volume.from_mesh: option 'voxel' is required")
T.raises(function() S.volume.from_mesh(box, {}) end, "option 'voxel' is required (the voxel size")
T.raises(function() S.volume.from_mesh(box, { voxel = 1, band = 0 }) end, "option 'band' must be from 1 to 1000, got 0")
T.raises(function() S.volume.from_mesh(box, { voxle = 1 }) end, "unknown option 'voxle' (did you mean 'voxel'?)")
T.raises(function() S.volume.from_mesh(box, { voxel = "1" }) end, "option 'voxel' must be a number")
T.raises(function() S.volume.from_mesh(v, { voxel = 1 }) end, "argument 1 (mesh) must be a strata.Mesh, got a strata.Volume")
T.check(math.type(est.voxels) == "integer", "estimates are whole numbers")
T.raises(function() S.volume.from_mesh(S.grid { size = {4, 4}, cells = {2, 2} }, { voxel = 0.5 }) end, "numbered from 1")
T.raises(function() S.volume.from_mesh(box, { voxel = 0.0005 }) end, "test_volume.lua:")
T.raises(function() S.volume.load(S.out "none.vdb") end, "none.vdb")
T.raises(function() S.volume.load() end, "S.volume.load: argument 1 (path) is missing")
T.raises(function() S.volume.load(path, {}) end, "S.volume.load: takes 1 argument; got 2")
T.raises(function() v:save() end, "volume:save: argument 1 (path) is missing")
T.raises(function() v:to_mesh { adaptivity = 2 } end, "volume:to_mesh: option 'adaptivity' must be from 0 to 1, got 2")
T.raises(function() v:to_mesh { resolution = 0 } end, "option 'resolution' must be from 0.125 to 16, got 0")
T.raises(function() v:to_mesh { offset = 5 } end, "narrow band")
T.raises(function() v.voxel_count(box) end, "volume:voxel_count: expected a strata.Volume")
T.raises(function() v:voxel_count(1) end, "volume:voxel_count: takes 0 arguments; got 1")
T.raises(function() v:to_mseh {} end, "strata.Volume has no method 'to_mseh' (did you mean 'to_mesh'?)")

-- relative paths read from the recipe's folder (this file's), not the working
-- directory, and the error names the path tried
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$")
T.raises(function() S.volume.load "no_such_volume.vdb" end, here .. "/no_such_volume.vdb")
-- a relative path from this folder to the saved file: up to the deepest common
-- folder, then down (from the working directory it names another place)
local function relative(from, to)
  local a, b = {}, {}
  for p in from:gmatch("[^/]+") do a[#a + 1] = p end
  for p in to:gmatch("[^/]+") do b[#b + 1] = p end
  local i = 1
  while i <= #a and i < #b and a[i] == b[i] do i = i + 1 end
  return string.rep("../", #a - i + 1) .. table.concat(b, "/", i)
end
local abs_here = here:sub(1, 1) == "/" and here or (os.getenv("PWD") .. "/" .. here)
local abs_path = path:sub(1, 1) == "/" and path or (os.getenv("PWD") .. "/" .. path)
local rel = relative(abs_here, abs_path)
T.check(rel:sub(1, 1) ~= "/", "a relative path: " .. rel)
local near = S.volume.load(rel)
T.check(near:hash() == v:hash(), "a relative path resolves against the recipe's folder (" .. rel .. ")")
-- a Volume method table of its own: geometry methods are not volume methods
T.raises(function() v:crop {} end, "strata.Volume has no method 'crop'")

-- open meshes: a sheet as a shell, a box without its top by winding number
local sheet = S.grid { size = { 6, 6 }, cells = { 12, 12 } }
local shell = S.volume.from_mesh(sheet, { voxel = 0.1, fill = "shell", thickness = 0.5 }):to_mesh {}
T.check(shell:edges().closed, "a shell around a sheet is closed")
-- area x thickness, plus the rounded rim: half a cylinder of radius 0.25 m along the 24 m border
local expect = 36 * 0.5 + 24 * math.pi * 0.25 ^ 2 / 2
T.near(shell:signed_volume(), expect, expect * 0.04, "shell volume")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, fill = "solid" }) end,
  "option 'fill' must be one of closed, winding, shell, got \"solid\"")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, thickness = 1 }) end,
  "option 'thickness' applies only to fill = \"shell\" (fill is \"closed\")")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, fill = "shell", thickness = -1 }) end,
  "option 'thickness' must be more than 0, got -1")
-- an explicit 0 is a value, not "the default": a shell of no thickness is refused
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.1, fill = "shell", thickness = 0 }) end,
  "option 'thickness' must be more than 0, got 0")
T.raises(function() S.volume.from_mesh(sheet, { voxel = 0.5 }) end, 'fill = "winding"')

-- adaptive meshing with detail: a flat slab with a thin fin on it; adaptivity
-- alone merges the slab's top (and can bend the fin), with the fin as a detail
-- volume every voxel within reach of the fin is meshed as at adaptivity 0
do
  local slab = S.box { size = { 16, 2, 16 }, center = { 0, -1, 0 } }
  local fin = S.box { size = { 0.8, 2.5, 12 }, center = { 0, 0.75, 0 } }
  local vs = S.volume.from_mesh(slab, { voxel = 0.25 })
  local vf = S.volume.from_mesh(fin, { voxel = 0.25 })
  local both = vs:union(vf)
  local full = both:to_mesh {}
  local coarse = both:to_mesh { adaptivity = 0.5 }
  local kept = both:to_mesh { adaptivity = 0.5, detail = { vf }, detail_distance = 1 }
  -- faces on the fin and on the slab's top beside it (within 0.6 m): as many as at
  -- adaptivity 0 with the detail
  local function near_fin(m)
    local P, n = m:attr("P"):totable(), 0
    for f = 1, m:face_count() do
      local c = m:face(f)
      local x = (P[3 * c[1] - 2] + P[3 * c[2] - 2] + P[3 * c[3] - 2]) / 3
      local y = (P[3 * c[1] - 1] + P[3 * c[2] - 1] + P[3 * c[3] - 1]) / 3
      local z = (P[3 * c[1]] + P[3 * c[2]] + P[3 * c[3]]) / 3
      if math.abs(x) < 1 and math.abs(z) < 6 and y > -0.5 then n = n + 1 end
    end
    return n
  end
  T.check(coarse:face_count() < 0.5 * full:face_count(), string.format("adaptivity merges the flat slab (%d of %d faces)", coarse:face_count(), full:face_count()))
  T.check(kept:face_count() < full:face_count() and kept:face_count() > coarse:face_count(),
    string.format("detail keeps more than adaptivity alone (%d between %d and %d)", kept:face_count(), coarse:face_count(), full:face_count()))
  T.check(near_fin(kept) == near_fin(full), string.format("around the fin every voxel is meshed (%d against %d faces)", near_fin(kept), near_fin(full)))
  T.raises(function() both:to_mesh { adaptivity = 0.5, detail = { 3 } } end, "option 'detail' item 1 is a number, not a strata.Volume")
  local other = S.volume.from_mesh(fin, { voxel = 0.3 })
  T.raises(function() both:to_mesh { adaptivity = 0.5, detail = { other } } end, "detail volume 1 is on another voxel grid")
  T.raises(function() both:to_mesh { adaptivity = 0.5, detail = { vf }, detail_distance = -1 } end, "detail_distance")
end

T.done()
