-- S.volume.from_heightfield (runtime/bridge/vdb_heightfield.cpp) against
-- S.volume.from_mesh(ground:extrude{...}) on the same grids: the voxels,
-- the values, the meshes, a sub-rectangle, a tunnel, bad inputs. The same
-- volume for 1 and 2 threads: tests/c/test_heightfield.c.
--
-- What "the same" means. from_heightfield's values are exact distances.
-- from_mesh's (OpenVDB's meshToLevelSet) are exact after its first passes
-- (core._volume_from_mesh_unrenormalised is that grid: it matches to float
-- precision), then a last pass moves every value within 0.8 voxel of the
-- surface by one Godunov step (MeshToVolume.h, Renormalize/MinCombine), by a
-- few hundredths of a voxel on curved ground and up to half a voxel at the
-- creases of a flat notch. So: exact distances to 1e-3 voxel, from_mesh's
-- values and meshes close on average, and equal where its last pass changes
-- nothing (a tilted plane).
local S = require "strata"
local core = require "strata.core"
local T = dofile "tests/lua/testlib.lua"

local h = 0.5
local depth = 10

-- noise heights and a flat notch, the kind of surface S.stamp leaves
local ground = S.grid { size = { 40, 30 }, cells = { 40, 30 } }:displace_noise { amplitude = 4, frequency = 0.08, seed = 3 }
ground = ground:set("P", ground:attr("P"):map(function(_, x, y, z)
  if x > -5 and x < 6 and z > -4 and z < 5 then return x, -1.5, z end
  return x, y, z
end))

local function report(what, c)
  print(string.format("%s: %d compared, max %.3g voxel, mean %.3g voxel, only heightfield %d, only reference %d, sign differs %d",
    what, c.compared, c.max_difference / h, c.mean_difference / h, c.only_a, c.only_b, c.sign_differs))
end

-- nearest vertex of b for every vertex of a, in voxels (a spatial hash of b's
-- points): dual contouring puts a vertex per surface cell, so two volumes
-- with the same values near the surface give the same vertices; an upper
-- bound of the distance between the surfaces
local function vertex_distances(a, b)
  local buckets = {}
  local Pb = b:attr("P"):totable()
  local function key(x, y, z) return math.floor(x / h) .. "," .. math.floor(y / h) .. "," .. math.floor(z / h) end
  for i = 1, #Pb, 3 do
    local k = key(Pb[i], Pb[i + 1], Pb[i + 2])
    local list = buckets[k] or {}
    list[#list + 1] = i
    buckets[k] = list
  end
  local out = {}
  local Pa = a:attr("P"):totable()
  for i = 1, #Pa, 3 do
    local x, y, z = Pa[i], Pa[i + 1], Pa[i + 2]
    local best = math.huge
    for dx = -1, 1 do for dy = -1, 1 do for dz = -1, 1 do
      for _, j in ipairs(buckets[key(x + dx * h, y + dy * h, z + dz * h)] or {}) do
        local ex, ey, ez = x - Pb[j], y - Pb[j + 1], z - Pb[j + 2]
        best = math.min(best, ex * ex + ey * ey + ez * ez)
      end
    end end end
    out[#out + 1] = math.sqrt(best) / h
  end
  return out
end
local function within(d, tol)
  local n, sum, max = 0, 0, 0
  for _, v in ipairs(d) do
    if v <= tol then n = n + 1 end
    sum, max = sum + math.min(v, 1), math.max(max, v)
  end
  return n / #d, sum / #d, max
end

-- ---- the whole grid ----
local t0 = core.now()
local hf = S.volume.from_heightfield(ground, { voxel = h, depth = depth })
local t_hf = core.now() - t0
local solid = ground:extrude { depth = depth }
t0 = core.now()
local fm = S.volume.from_mesh(solid, { voxel = h })
local t_fm = core.now() - t0
local exact = core._volume_from_mesh_unrenormalised(solid, h, 3)
print(string.format("from_heightfield %d voxels in %.3f s, from_mesh %d voxels in %.3f s", hf:voxel_count(), t_hf,
  fm:voxel_count(), t_fm))
T.check(hf:voxel_size() == h and hf:band() == 3, "voxel size and band")
T.check(math.abs(hf:voxel_count() - fm:voxel_count()) < 0.02 * fm:voxel_count(),
  ("active voxels within 2%% of from_mesh: %d vs %d"):format(hf:voxel_count(), fm:voxel_count()))
local lo1, hi1 = hf:bounds()
local lo2, hi2 = fm:bounds()
for k = 1, 3 do
  T.near(lo1[k], lo2[k], h + 1e-6, "bounds min " .. k)
  T.near(hi1[k], hi2[k], h + 1e-6, "bounds max " .. k)
end

-- exact distances: OpenVDB's own closest-triangle distances, within a voxel
-- of the surface (their signs there are not final before the last pass, so
-- the magnitudes are compared)
local c = core._volume_compare(hf, exact, h, nil, nil, true)
report("vs OpenVDB's exact distances, |d| < 1 voxel", c)
T.check(c.compared > 10000, "many voxels compared")
T.check(c.max_difference < 1e-3 * h, ("exact to 1e-3 voxel: max %.3g voxel"):format(c.max_difference / h))
-- and from_mesh's final values
c = core._volume_compare(hf, fm, h)
report("vs from_mesh, |d| < 1 voxel", c)
T.check(c.mean_difference < 0.01 * h, ("mean %.3g voxel"):format(c.mean_difference / h))
T.check(c.max_difference < 0.6 * h, ("max %.3g voxel (from_mesh's last pass at the notch's creases)"):format(c.max_difference / h))
T.check(c.sign_differs < 0.002 * c.both, ("inside and outside agree: %d of %d differ"):format(c.sign_differs, c.both))
c = core._volume_compare(hf, fm)
report("vs from_mesh, the whole band", c)
T.check(c.only_b == 0, "every voxel from_mesh has is active")

-- the meshes
local mh, mm = hf:to_mesh {}, fm:to_mesh {}
T.check(mh:edges().closed, "to_mesh of from_heightfield is closed")
local vol_h, vol_m = mh:signed_volume(), mm:signed_volume()
T.near(vol_h / vol_m, 1, 1e-3, "enclosed volumes agree")
-- each mesh's vertices against the other's surface (distance_to "3d")
local function surface_distances(a, b)
  local d = a:distance_to(b, { blend = 10 * h, mode = "3d", name = "d" }):attr("d"):totable()
  for i = 1, #d do d[i] = d[i] * 10 end -- the mask is d / blend: in voxels
  return d
end
local f1, m1, x1 = within(surface_distances(mh, mm), 0.05)
local f2, m2, x2 = within(surface_distances(mm, mh), 0.05)
print(string.format("to_mesh vertices within 0.05 voxel of the other's surface: %.2f%% and %.2f%%; mean %.4f, %.4f voxel; max %.3f, %.3f",
  100 * f1, 100 * f2, m1, m2, x1, x2))
T.check(f1 > 0.97 and f2 > 0.97, "97% of the vertices lie within 0.05 voxel of the other surface")
T.check(m1 < 0.01 and m2 < 0.01, "mean distance < 0.01 voxel")
local hd = core._hausdorff(mh, mm)
T.check(hd.mean_distance < 0.01 * h, ("mean surface distance %.4f voxel"):format(hd.mean_distance / h))

-- a tilted plane: from_mesh's last pass changes nothing, so everything agrees
local plane = S.grid { size = { 40, 30 }, cells = { 40, 30 } }
plane = plane:set("P", plane:attr("P"):map(function(_, x, _, z) return x, 0.3 * x + 0.17 * z + 0.05, z end))
local ph = S.volume.from_heightfield(plane, { voxel = h, depth = depth })
local pm = S.volume.from_mesh(plane:extrude { depth = depth }, { voxel = h })
c = core._volume_compare(ph, pm, h)
report("tilted plane vs from_mesh, |d| < 1 voxel", c)
T.check(c.max_difference < 1e-3 * h, ("tilted plane: max %.3g voxel"):format(c.max_difference / h))
f1 = within(vertex_distances(ph:to_mesh {}, pm:to_mesh {}), 0.05)
f2 = within(vertex_distances(pm:to_mesh {}, ph:to_mesh {}), 0.05)
T.check(f1 > 0.998 and f2 > 0.998, ("tilted plane: vertices agree (%.2f%%, %.2f%%)"):format(100 * f1, 100 * f2))

-- ---- a sub-rectangle on grid lines: from_mesh of the cropped grid ----
local rmin, rmax = { -12, -8 }, { 14, 9 }
local sub = S.volume.from_heightfield(ground, { voxel = h, depth = depth, min = rmin, max = rmax })
local crop_solid = ground:crop { min = rmin, max = rmax }:extrude { depth = depth }
local sub_exact = core._volume_from_mesh_unrenormalised(crop_solid, h, 3)
local sub_fm = S.volume.from_mesh(crop_solid, { voxel = h })
-- away from the walls (there the top runs on beyond the rectangle)
local margin = 3 * h + h
c = core._volume_compare(sub, sub_exact, h, { rmin[1] + margin, -100, rmin[2] + margin },
  { rmax[1] - margin, 100, rmax[2] - margin }, true)
report("sub-rectangle vs OpenVDB's exact distances inside", c)
T.check(c.compared > 1000 and c.max_difference < 1e-3 * h, "sub-rectangle: exact inside")
T.check(math.abs(sub:voxel_count() - sub_fm:voxel_count()) < 0.02 * sub_fm:voxel_count(),
  ("sub-rectangle: voxels %d vs %d"):format(sub:voxel_count(), sub_fm:voxel_count()))
local ms = sub:to_mesh {}
T.near(ms:signed_volume() / sub_fm:to_mesh {}:signed_volume(), 1, 2e-3, "sub-rectangle: enclosed volumes")

-- ---- any rectangle: off the grid lines, and one reaching past the grid ----
local odd = S.volume.from_heightfield(ground, { voxel = h, depth = depth, min = { -12.3, -8.6 }, max = { 13.7, 9.2 } })
local mo = odd:to_mesh {}
T.check(mo:edges().closed, "off-grid rectangle: closed mesh")
local lo, hi = mo:bounds()
T.near(lo[1], -12.3, 0.5 * h, "off-grid rectangle: x min")
T.near(hi[1], 13.7, 0.5 * h, "off-grid rectangle: x max")
T.near(lo[3], -8.6, 0.5 * h, "off-grid rectangle: z min")
T.near(hi[3], 9.2, 0.5 * h, "off-grid rectangle: z max")
-- the bottom: depth below the lowest ground inside the rectangle
local low = math.huge
for _, y in ipairs((ground:crop { min = { -12, -8 }, max = { 13, 9 } }:attr "P"):component(2):totable()) do
  low = math.min(low, y)
end
T.check(lo[2] < low - depth + 0.5 * h and lo[2] > low - depth - 1.5, ("bottom near %.2f, got %.2f"):format(low - depth, lo[2]))
local clipped = S.volume.from_heightfield(ground, { voxel = h, depth = depth, min = { 10, -100 }, max = { 100, 100 } })
local _, chi = clipped:to_mesh {}:bounds()
T.near(chi[1], 20, 0.5 * h, "a rectangle past the grid is clipped to it")
-- an absolute bottom
local flat = S.volume.from_heightfield(ground, { voxel = h, bottom = -20 })
local flo = flat:to_mesh {}:bounds()
T.near(flo[2], -20, 0.5 * h, "bottom = -20")

-- ---- a tube under the ground: interior tiles are inside, so it carves ----
local tube = S.curve { { -15, -7, 0 }, { 15, -7, 2 } }:resample { spacing = 1 }
  :sweep(S.profile.circle { radius = 2, segments = 24 }, { caps = true })
local tunnel = S.volume.from_mesh(tube, { voxel = h })
local carved = hf:subtract(tunnel)
local mc = carved:to_mesh {}
T.check(mc:edges().closed, "the carved solid meshes closed")
local removed = vol_h - mc:signed_volume()
local tube_volume = tube:signed_volume()
T.near(removed / tube_volume, 1, 0.03, ("the tunnel removes its volume (%.1f of %.1f m3)"):format(removed, tube_volume))
-- and the same through from_mesh
local removed_fm = vol_m - fm:subtract(tunnel):to_mesh {}:signed_volume()
T.near(removed / removed_fm, 1, 0.01, "as much as from_mesh's solid loses")

-- ---- bad inputs ----
T.raises(function() S.volume.from_heightfield(S.box(), { voxel = h }) end,
  "volume.from_heightfield: the ground is not a regular XZ grid (")
local bent = ground:set("P", ground:attr("P"):map(function(i, x, y, z)
  if i == 100 then return x + 0.3, y, z end
  return x, y, z
end))
T.raises(function() S.volume.from_heightfield(bent, { voxel = h }) end, "not a regular XZ grid (point 100 ")
T.raises(function() S.volume.from_heightfield(ground:crop { min = { -10, -10 }, max = { 0, 0 } }:extrude { depth = 2 }, { voxel = h }) end,
  "not a regular XZ grid")
T.raises(function() S.volume.from_heightfield(ground, { voxel = h, min = { 5, 0 }, max = { 1, 3 } }) end,
  "the rectangle is empty: min {5, 0} must be below max {1, 3}")
T.raises(function() S.volume.from_heightfield(ground, { voxel = h, depth = 5, bottom = -20 }) end, "not both")
T.raises(function() S.volume.from_heightfield(ground, { voxel = h, min = { 50, 50 }, max = { 60, 60 } }) end,
  "does not overlap the grid (x -20 to 20, z -15 to 15)")
T.raises(function() S.volume.from_heightfield(ground, { voxel = h, bottom = 0 }) end,
  "is not below the lowest ground inside the rectangle")
T.raises(function() S.volume.from_heightfield(ground, {}) end, "option 'voxel' is required")
T.raises(function() S.volume.from_heightfield(ground, { voxel = h, depht = 3 }) end, "did you mean 'depth'?")
T.raises(function() S.volume.from_heightfield(ground, { voxel = 1e-7 }) end, "memory cap")

T.done()
