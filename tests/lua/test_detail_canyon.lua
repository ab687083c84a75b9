-- The detail stage on a small canyon-like level, as recipes/canyon.lua runs
-- it: masks from the path on the rough surface, loop subdivision, masked rock
-- displacement. The path stays exactly where subdivision put it, rock moves
-- everything else, and face sources and groups survive both steps (issue 5).
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local voxel = 0.5
local ground = S.grid { size = { 40, 40 }, cells = { 40, 40 } }:displace_noise { amplitude = 3, frequency = 0.05, seed = 2 }
local path = S.curve { { -19, 0, -4 }, { 0, 0, 2 }, { 19, 0, -2 } }:smooth { segments = 8 }:resample { spacing = 1 }
  :project(ground, { offset = -1 })
  :sweep(S.profile.flat { width = 6, segments = 4 })
local stamped = S.stamp(ground, path, { blend = 4 })
local v = S.volume.from_mesh(stamped:extrude { depth = 6 }, { voxel = voxel })
local rough = v:to_mesh {}:fuse { distance = voxel / 2 }
  :keep_sourced({ { "terrain", stamped } }, { tolerance = voxel * 1.5 })
  :crop { min = { -18, -18 }, max = { 18, 18 } }

local masked = rough:distance_to(path, { blend = 4, mode = "3d", name = "path_mask" })
local dense, st = masked:subdivide { levels = 2, scheme = "loop" }
T.check(dense:face_count() == 16 * rough:face_count(), "two loop levels: 16 x the faces")
T.check(st.faces == dense:face_count(), "stats count the faces")

-- sources and groups survive subdivision: every child face has its parent's
local src = dense:attr("source", "face")
local lo, hi = src:range()
T.check(lo == 1 and hi == 1, "every face keeps its source")
local grp = dense:attr("group:terrain", "face")
T.check(grp:sum() == dense:face_count(), "the terrain group covers every face")

-- the mask is carried to the dense mesh: about 0 on the path (the meshed
-- surface lies within a fraction of a voxel of it), 1 away from it
local mask = dense:attr "path_mask"
local mlo, mhi = mask:range()
T.check(mlo < 1e-4 and mhi == 1, ("mask spans 0..1 (got %g..%g)"):format(mlo, mhi))

local layers = {
  { noise = { type = "worley", feature = "f1", frequency = 0.25, seed = 7, fractal = "fbm", octaves = 3 }, amplitude = 1.2, offset = -0.6 },
  { noise = { type = "veins", frequency = 0.15, seed = 8, width = 0.06 }, amplitude = 0.5, invert = true },
}
local rock, d = dense:displace { mask = "path_mask", layers = layers }
T.check(d.moved > 0 and d.min < 0 and d.max > 0, "rock moves points both ways")
local P0, P1, M = dense:attr "P", rock:attr "P", mask
local on_path, still, off_path, moved = 0, 0, 0, 0
for i = 1, #P0 do
  local a, b = P0[i], P1[i]
  local same = a[1] == b[1] and a[2] == b[2] and a[3] == b[3]
  local dist = math.sqrt((a[1] - b[1]) ^ 2 + (a[2] - b[2]) ^ 2 + (a[3] - b[3]) ^ 2)
  if M[i] < 1e-3 then
    on_path = on_path + 1
    if dist < 2e-3 then still = still + 1 end
  elseif M[i] == 1 then
    off_path = off_path + 1
    if not same then moved = moved + 1 end
  end
end
T.check(on_path > 500, on_path .. " points on the path")
T.check(still == on_path, ("every path point stays within 2 mm (%d of %d)"):format(still, on_path))
T.check(moved > 0.95 * off_path, ("rock moves the ground away from the path (%d of %d)"):format(moved, off_path))
T.check(rock:attr("source", "face"):sum() == rock:face_count(), "sources survive displacement")
-- a mask of exactly 0 leaves every point bit for bit where it was
local zero = dense:displace { mask = mask * 0, layers = layers }
local Z, unmoved = zero:attr "P", 0
for i = 1, #P0 do
  local a, b = P0[i], Z[i]
  if a[1] == b[1] and a[2] == b[2] and a[3] == b[3] then unmoved = unmoved + 1 end
end
T.check(unmoved == #P0, ("mask 0: no point moves (%d of %d in place)"):format(unmoved, #P0))

-- the same bytes for any thread count is checked by the canyon's e2e test;
-- here: the same input gives the same rock
T.check(dense:displace { mask = "path_mask", layers = layers }:hash() == rock:hash(), "displacement is deterministic")
T.done()
