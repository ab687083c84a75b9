-- keep_sourced on a small canyon-like level: every wall and bottom face of the
-- extrusion goes, every tunnel ceiling face (facing down, under the ground)
-- stays, and every face carries a valid source (issue 4's must-show).
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local voxel = 0.5
local ground = S.grid { size = { 40, 40 }, cells = { 40, 40 } }:displace_noise { amplitude = 3, frequency = 0.05, seed = 2 }
local tunnel = S.curve { { -15, -3, 0 }, { 15, -3, 0 } }  -- inside the level: its shell never meets the walls:resample { spacing = 1 }
  :sweep(S.profile.circle { radius = 1.5, segments = 16 }, { caps = true })
local v = S.volume.from_mesh(ground:extrude { depth = 6 }, { voxel = voxel })
  :subtract(S.volume.from_mesh(tunnel, { voxel = voxel }))
local raw = v:to_mesh {}:fuse { distance = voxel / 2 }
local kept, report = raw:keep_sourced({ { "terrain", ground }, { "tunnel", tunnel } }, { tolerance = voxel * 1.5 })
T.check(report.deleted > 0 and report.kept > 0, "some faces deleted, some kept")

-- every face has a valid source
local src = kept:attr("source", "face")
local lo, hi = src:range()
T.check(lo >= 1 and hi <= 2, ("source in 1..2 (got %s..%s)"):format(lo, hi))

-- the bottom (6 m below the lowest ground) is gone: nothing below the tunnel floor
local klo = select(1, kept:bounds())
T.check(klo[2] > -3 - 1.5 - voxel * 2, ("lowest point %.2f is the tunnel floor, not the bottom"):format(klo[2]))

-- the walls are gone: along the border nothing lies more than 1.5 voxels below
-- the ground there (faces within the tolerance of the rim remain: a strip one
-- voxel high; recipes build the terrain with a margin and crop it, as the canyon does)
local deep_wall = 0
do
  local P = kept:attr "P"
  for i = 1, #P do
    local p = P[i]
    if math.abs(math.abs(p[1]) - 20) < 0.3 or math.abs(math.abs(p[3]) - 20) < 0.3 then
      -- the ground's height at the nearest grid point (1 m cells, 41 per row)
      local bx, bz = math.floor(p[1] + 20.5), math.floor(p[3] + 20.5)
      local _, gy = ground:point(1 + bz * 41 + bx)
      if p[2] < gy - 1.5 * voxel - 0.5 then deep_wall = deep_wall + 1 end
    end
  end
end
T.check(deep_wall == 0, deep_wall .. " border points lie deep below the ground: walls left")

-- tunnel ceiling faces: in the raw mesh, faces whose centroid is inside the
-- tunnel's radius band above its axis and that face down; all must survive
local function ceiling_count(m)
  local n, P = 0, m:attr "P"
  local N = m:normals():attr "N"
  for f = 1, m:face_count() do
    local face = m:face(f)
    local cy, cz, ny = 0, 0, 0
    for _, p in ipairs(face) do cy = cy + P[p][2]; cz = cz + P[p][3]; ny = ny + N[p][2] end
    cy, cz, ny = cy / #face, cz / #face, ny / #face
    if ny < -0.5 and cy > -3 and math.abs(cz) < 1.6 then n = n + 1 end
  end
  return n
end
local before, after = ceiling_count(raw), ceiling_count(kept)
T.check(before > 50, "the raw mesh has a tunnel ceiling (" .. before .. " faces)")
T.check(after == before, ("every tunnel ceiling face kept (%d of %d)"):format(after, before))
T.done()
