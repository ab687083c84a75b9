-- S.volume.estimate returns one documented table ({voxels, bytes, voxel, band,
-- fill, thickness}), never a negative or wrapped count, and from_mesh refuses
-- degenerate meshes with a message instead of an empty volume.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

-- an ordinary estimate: whole numbers as integers
local box = S.grid { size = {10, 10}, cells = {4, 4} }:extrude { depth = 4 }
local est = S.volume.estimate(box, { voxel = 0.25 })
T.check(type(est) == "table", "one table, got " .. type(est))
T.check(select("#", S.volume.estimate(box, { voxel = 0.25 })) == 1, "one result")
local voxels, bytes = est.voxels, est.bytes
T.check(math.type(voxels) == "integer" and math.type(bytes) == "integer", "small estimates are integers")
T.check(voxels > 0 and bytes > voxels, "bytes exceed voxels")
-- what the estimate was made for, defaults filled in
T.check(est.voxel == 0.25 and est.band == 3 and est.fill == "closed" and est.thickness == nil,
  ("voxel %s, band %s, fill %s"):format(tostring(est.voxel), tostring(est.band), tostring(est.fill)))
local keys = {}
for k in pairs(est) do keys[#keys + 1] = k end
table.sort(keys)
T.check(table.concat(keys, ",") == "band,bytes,fill,voxel,voxels", "fields: " .. table.concat(keys, ","))
-- a wider band costs more; the estimate is an upper bound of what from_mesh builds
local wide = S.volume.estimate(box, { voxel = 0.25, band = 6 })
T.check(wide.band == 6 and wide.voxels > voxels and wide.bytes > bytes, "a wider band is estimated larger")
T.check(S.volume.from_mesh(box, { voxel = 0.25 }):voxel_count() <= voxels, "an upper bound")
-- a shell reports its thickness (two voxels when not given)
local sheet = S.grid { size = {6, 6}, cells = {6, 6} }
local sh = S.volume.estimate(sheet, { voxel = 0.1, fill = "shell" })
T.check(sh.fill == "shell" and math.abs(sh.thickness - 0.2) < 1e-12, "default shell thickness " .. tostring(sh.thickness))
local sh1 = S.volume.estimate(sheet, { voxel = 0.1, fill = "shell", thickness = 1 })
T.check(sh1.thickness == 1 and sh1.voxels > sh.voxels, "a thicker shell is estimated larger")
-- the options are from_mesh's, checked the same way
T.raises(function() S.volume.estimate(box, {}) end, "S.volume.estimate: option 'voxel' is required")
T.raises(function() S.volume.estimate(box, { voxel = 0 }) end, "option 'voxel' must be more than 0, got 0")
T.raises(function() S.volume.estimate(box, { voxel = 0.25, bnad = 2 }) end, "unknown option 'bnad' (did you mean 'band'?)")
T.raises(function() S.volume.estimate(box, { voxel = 0.25, thickness = 1 }) end, "applies only to fill = \"shell\"")
T.raises(function() S.volume.estimate({}, { voxel = 0.25 }) end, "argument 1 (mesh) must be a strata.Mesh")

-- a voxel size far too small for a 2 km box: about 6e20 bytes, past the
-- integer range (the cast used to wrap to a negative number)
local big = S.grid { size = {2000, 2000}, cells = {2, 2} }:extrude { depth = 2000 }
local e2 = S.volume.estimate(big, { voxel = 4e-6 })
local v2, b2 = e2.voxels, e2.bytes
T.check(v2 > 0 and b2 > 0, ("estimate must be positive, got %s voxels, %s bytes"):format(tostring(v2), tostring(b2)))
T.check(b2 > 1e20, "about 6e20 bytes, got " .. tostring(b2))
T.check(math.type(b2) == "float", "a count past 2^53 is a float")
T.check(b2 == math.floor(b2), "still a whole number")
-- just below and above 2^53 bytes both stay positive and ordered
local vs = { 2e-2, 2e-3, 2e-4, 2e-5 }
local last = 0
for _, h in ipairs(vs) do
  local b = S.volume.estimate(big, { voxel = h }).bytes
  T.check(b > last, ("estimates grow as the voxel shrinks (%g m: %s)"):format(h, tostring(b)))
  last = b
end
-- and from_mesh refuses it against the cap rather than trying
T.raises(function() S.volume.from_mesh(big, { voxel = 4e-6 }) end, "memory cap")

-- degenerate meshes: every face of zero area (collinear points)
local line = S.mesh { points = { {0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3} },
                      faces = { {1, 3, 2}, {1, 2, 4}, {2, 3, 4}, {1, 4, 3} } }
for _, fill in ipairs { "closed", "winding", "shell" } do
  T.raises(function() S.volume.from_mesh(line, { voxel = 0.1, fill = fill }) end, "zero area")
  T.raises(function() S.volume.estimate(line, { voxel = 0.1, fill = fill }) end, "zero area")
end
-- a flat closed mesh has area but no inside: winding says so; closed
-- (OpenVDB's flood fill) may make a thin solid, but never an empty volume
local flat = S.mesh { points = { {0, 0, 0}, {2, 0, 0}, {0, 0, 2}, {0.5, 0, 0.5} },
                      faces = { {1, 3, 2}, {1, 2, 4}, {2, 3, 4}, {1, 4, 3} } }
T.raises(function() S.volume.from_mesh(flat, { voxel = 0.1, fill = "winding" }) end, "volume.from_mesh: fill = \"winding\"")
local ok, closed = pcall(S.volume.from_mesh, flat, { voxel = 0.1, fill = "closed" })
if ok then
  T.check(closed:voxel_count() > 0 and closed:to_mesh {}:face_count() > 0, "a closed fill result is never empty")
else
  T.check(tostring(closed):find("volume.from_mesh", 1, true) ~= nil, tostring(closed))
end
-- its shell is a real solid
T.check(S.volume.from_mesh(flat, { voxel = 0.1, fill = "shell" }):voxel_count() > 0, "shell of a flat sheet")
-- no faces at all
local made, pts = pcall(S.mesh, { points = { {0, 0, 0}, {1, 0, 0}, {0, 1, 0} }, faces = {} })
if made then
  for _, fill in ipairs { "closed", "winding", "shell" } do
    T.raises(function() S.volume.from_mesh(pts, { voxel = 0.1, fill = fill }) end, "no faces")
  end
end
T.done()
