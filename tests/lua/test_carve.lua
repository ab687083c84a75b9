-- Regional carving (issue 14): S.carve voxelises only around its features and
-- stitches the regions into the ground. On a small level: the result is one
-- manifold surface whose only open edges are the level's border; away from
-- the regions its triangles are the ground's own, bit for bit; everywhere it
-- lies within one voxel of the whole-terrain path's surface (both ways); a
-- tunnel along a path keeps the path's surface as its floor within 2 cm; a
-- feature across the border, two overlapping features, a feature off the
-- ground and a region covering the whole level all work; bad input is refused.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local HALF = 30
local VOXEL = 0.5
local ground = S.grid { size = { 2 * HALF, 2 * HALF }, cells = { 2 * HALF, 2 * HALF } }
  :displace_noise { kind = "fbm", amplitude = 6, frequency = 0.03, octaves = 3, seed = 4 }

local function tube(a, b, radius)
  return S.curve { a, b }:resample { spacing = 1 }:sweep(S.profile.circle { radius = radius, segments = 20 }, { caps = true })
end

local function key3(x, y, z) return string.pack("<fff", x, y, z) end

-- open edges off the level's border, non-manifold edges, and the smallest angle
-- (degrees) of the triangles with a corner inside the box {x0, z0, x1, z1}
local function topology(m, box)
  local P = m:attr("P"):totable()
  local cnt = {}
  local min_angle = 180
  for f = 1, m:face_count() do
    local c = m:face(f)
    for k = 1, 3 do
      local a, b = c[k], c[k % 3 + 1]
      local e = a < b and a * 4294967296 + b or b * 4294967296 + a
      cnt[e] = (cnt[e] or 0) + 1
    end
    if box then
      local near = false
      for k = 1, 3 do
        local x, z = P[3 * c[k] - 2], P[3 * c[k]]
        if x >= box[1] and x <= box[3] and z >= box[2] and z <= box[4] then near = true end
      end
      if near then
        for k = 1, 3 do
          local i, j, l = c[k], c[k % 3 + 1], c[(k + 1) % 3 + 1]
          local ux, uy, uz = P[3 * j - 2] - P[3 * i - 2], P[3 * j - 1] - P[3 * i - 1], P[3 * j] - P[3 * i]
          local vx, vy, vz = P[3 * l - 2] - P[3 * i - 2], P[3 * l - 1] - P[3 * i - 1], P[3 * l] - P[3 * i]
          local d = (ux * vx + uy * vy + uz * vz) / math.sqrt((ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz))
          min_angle = math.min(min_angle, math.deg(math.acos(math.max(-1, math.min(1, d)))))
        end
      end
    end
  end
  local open, nonmanifold = 0, 0
  for e, n in pairs(cnt) do
    if n > 2 then nonmanifold = nonmanifold + 1 end
    if n == 1 then
      local a, b = e // 4294967296, e % 4294967296
      local ax, az, bx, bz = P[3 * a - 2], P[3 * a], P[3 * b - 2], P[3 * b]
      local on_border = (ax == bx and math.abs(ax) == HALF) or (az == bz and math.abs(az) == HALF)
      if not on_border then open = open + 1 end
    end
  end
  return open, nonmanifold, min_angle
end

-- the ground's triangles as sets of corner positions
local ground_tris = {}
do
  local P = ground:attr("P"):totable()
  for f = 1, ground:face_count() do
    local c = ground:face(f)
    local k = {}
    for i = 1, 3 do k[i] = key3(P[3 * c[i] - 2], P[3 * c[i] - 1], P[3 * c[i]]) end
    table.sort(k)
    ground_tris[table.concat(k)] = true
  end
end

-- faces whose centroid lies outside every region (grown by a cell): how many, how many are not the ground's
local function away(m, regions)
  local P = m:attr("P"):totable()
  local n, foreign = 0, 0
  for f = 1, m:face_count() do
    local c = m:face(f)
    local cx, cz = 0, 0
    for i = 1, 3 do cx, cz = cx + P[3 * c[i] - 2] / 3, cz + P[3 * c[i]] / 3 end
    local inside = false
    for _, r in ipairs(regions) do
      if cx > r.min[1] - 1 and cx < r.max[1] + 1 and cz > r.min[2] - 1 and cz < r.max[2] + 1 then inside = true end
    end
    if not inside then
      n = n + 1
      local k = {}
      for i = 1, 3 do k[i] = key3(P[3 * c[i] - 2], P[3 * c[i] - 1], P[3 * c[i]]) end
      table.sort(k)
      if not ground_tris[table.concat(k)] then foreign = foreign + 1 end
    end
  end
  return n, foreign
end

-- the largest distance from a's points (inside the level, 3 m from its border) to b's surface
local function farthest(a, b)
  local inner = a:crop { min = { -HALF + 3, -HALF + 3 }, max = { HALF - 3, HALF - 3 } }
  local d = inner:distance_to(b, { blend = 10, mode = "3d", name = "d" }):attr("d"):totable()
  local worst = 0
  for i = 1, #d do worst = math.max(worst, 10 * d[i]) end
  return worst
end

-- 1. a tunnel and an arch, by regions and by the whole-terrain path
local tunnel = tube({ -12, -1, 0 }, { 12, -1, -8 }, 3)
local arch = S.curve { { -16, 0, 18 }, { -16, 0, 24 } }:resample { spacing = 1 }:project(ground, { offset = -2 })
  :sweep(S.profile.arch { width = 10, height = 6, thickness = 1.5, segments = 16 }, { caps = true })
local opts = { voxel = VOXEL, subtract = { { mesh = tunnel, name = "tunnel", smooth = 0.5 } },
               add = { { mesh = arch, name = "arch", smooth = 1 } } }
local regional, rr = S.carve(ground, opts)
T.check(rr.mode == "regional" and #rr.regions == 2, "two regions, carved by regions (" .. tostring(rr.mode) .. ")")
T.check(rr.coverage > 0 and rr.coverage < 0.5, "the regions cover part of the level")
local w = {}
for k, v in pairs(opts) do w[k] = v end
w.mode = "whole"
local whole, wr = S.carve(ground, w)
T.check(wr.mode == "whole", "mode whole")
local open, nm, angle = topology(regional, nil)
T.check(open == 0, "no open edge but the level's border (" .. open .. ")")
T.check(nm == 0, "no non-manifold edge (" .. nm .. ")")
local e = regional:edges()
T.check(e.misoriented == 0, "consistently oriented (" .. e.misoriented .. " misoriented)")
local n, foreign = away(regional, rr.regions)
T.check(n > 0.4 * ground:face_count() and foreign == 0,
  string.format("away from the regions the ground's own triangles (%d faces, %d not the ground's)", n, foreign))
local d1, d2 = farthest(regional, whole), farthest(whole, regional)
print(string.format("regional vs whole: %.3f m and %.3f m (voxel %g m)", d1, d2, VOXEL))
T.check(d1 <= VOXEL and d2 <= VOXEL, string.format("within one voxel of the whole-terrain path both ways (%.3f, %.3f m)", d1, d2))
-- the seams: no sliver along the region's sides
for _, r in ipairs(rr.regions) do
  local _, _, a1 = topology(regional, { r.min[1] - 0.01, r.min[2] - 0.01, r.min[1] + 0.01, r.max[2] + 0.01 })
  local _, _, a2 = topology(regional, { r.max[1] - 0.01, r.min[2] - 0.01, r.max[1] + 0.01, r.max[2] + 0.01 })
  local _, _, a3 = topology(regional, { r.min[1] - 0.01, r.min[2] - 0.01, r.max[1] + 0.01, r.min[2] + 0.01 })
  local _, _, a4 = topology(regional, { r.min[1] - 0.01, r.max[2] - 0.01, r.max[1] + 0.01, r.max[2] + 0.01 })
  local worst = math.min(a1, a2, a3, a4)
  T.check(worst > 2, string.format("no sliver on the seam of region %s (smallest angle %.2f degrees)", table.concat(r.features, "+"), worst))
  T.check(r.seam_points > 0 and r.max_seam_dy < VOXEL, "seam points moved less than a voxel onto the ground")
end
-- adaptive meshing in the regions: fewer triangles, still one manifold surface
-- within a voxel of the (non-adaptive) whole-terrain path, the seams still clean
do
  local a = {}
  for k, v in pairs(opts) do a[k] = v end
  a.adaptivity = 0.1
  local adaptive, ar = S.carve(ground, a)
  local o2, nm2 = topology(adaptive, nil)
  T.check(o2 == 0 and nm2 == 0 and adaptive:edges().misoriented == 0,
    string.format("adaptivity 0.1: manifold, no open edge but the border (%d open, %d non-manifold)", o2, nm2))
  T.check(adaptive:face_count() < 0.7 * regional:face_count(),
    string.format("adaptivity 0.1: fewer triangles (%d against %d)", adaptive:face_count(), regional:face_count()))
  local a1, a2 = farthest(adaptive, whole), farthest(whole, adaptive)
  print(string.format("adaptivity 0.1 vs whole: %.3f m and %.3f m", a1, a2))
  T.check(a1 <= VOXEL and a2 <= VOXEL, string.format("adaptivity 0.1: within one voxel of the whole path (%.3f, %.3f m)", a1, a2))
  for _, r in ipairs(ar.regions) do
    T.check(r.max_seam_dy < VOXEL, "adaptivity 0.1: seam points moved less than a voxel")
  end
end
-- sources and groups
local src = regional:attr("source", "face"):totable()
local seen = {}
for _, s in ipairs(src) do seen[s] = true end
T.check(seen[1] and seen[2] and seen[3], "terrain, tunnel and arch faces")
T.check(regional:has("group:tunnel", "face") and regional:has("group:arch", "face") and regional:has("group:terrain", "face"),
  "face groups per source")
T.check(regional:has("N", "point"), "normals")

-- 2. a walkable tunnel: a path's surface through a hill is the tunnel's floor
local hill = S.grid { size = { 2 * HALF, 2 * HALF }, cells = { 2 * HALF, 2 * HALF } }
local hp = hill:attr("P"):map(function(_, x, y, z) return x, 8 * math.exp(-(x * x + z * z) / 200), z end)
hill = hill:set("P", hp)
local path = S.curve { { -26, 0.6, -3 }, { 0, 1.4, 0 }, { 26, 0.8, 3 } }:smooth { segments = 8 }:resample { spacing = 1 }
local floor = path:sweep(S.profile.flat { width = 8, segments = 4 })
local bore = path:slice { by = "length", from = 4, to = path:length() - 4 }
local ox = bore:attr("P"):map(function(_, x, y, z) return x, y + 1.5, z end)
local tube2 = bore:set("P", ox):sweep(S.profile.circle { radius = 3, segments = 24 }, { caps = true })
local walk, wrep = S.carve(hill, { voxel = VOXEL, subtract = { { mesh = tube2, name = "tunnel", floor = floor, smooth = 0.5 } } })
T.check(wrep.mode == "regional", "the walkable tunnel is carved by regions")
local o2, nm2 = topology(walk, nil)
T.check(o2 == 0 and nm2 == 0, string.format("walkable tunnel: manifold (%d open, %d non-manifold)", o2, nm2))
-- along the path inside the tunnel (a metre in from its ends): the floor
local inside = path:slice { by = "length", from = 6, to = path:length() - 6 }
local probe = inside:attr("P"):map(function(_, x, y, z) return x, y + 0.3, z end)
local landed = inside:set("P", probe):project(walk)
local want, got = inside:attr("P"):totable(), landed:attr("P"):totable()
-- where the tunnel has a roof: the hill more than the mouths' blend (0.5 m) above
-- the path; at the mouths the blend rounds the ground onto the floor
local worst, samples = 0, 0
for i = 2, #want, 3 do
  local x, z = want[i - 1], want[i + 1]
  if 8 * math.exp(-(x * x + z * z) / 200) - want[i] > 0.6 then
    worst = math.max(worst, math.abs(got[i] - want[i]))
    samples = samples + 1
  end
end
T.check(samples > 30, "samples along the tunnel (" .. samples .. ")")
print(string.format("tunnel floor: %.4f m from the path at worst over %d samples", worst, samples))
T.check(worst <= 0.02, string.format("the floor is within 2 cm of the path over the tunnel's length (%.4f m)", worst))
-- the floor's faces belong to the ground's source (a path), the walls to the tunnel
local wsrc = walk:attr("source", "face"):totable()
local floor_faces = 0
for f = 1, walk:face_count() do
  local c = walk:face(f)
  local x, y, z = walk:point(c[1])
  if math.abs(x) < 10 and math.abs(z) < 4 and y < 2 and wsrc[f] == 1 then floor_faces = floor_faces + 1 end
end
T.check(floor_faces > 50, "the tunnel's floor faces are terrain (" .. floor_faces .. ")")

-- 3. a feature across the level's border, two overlapping features, one off the ground
local edge_tube = tube({ 20, 0, -10 }, { 40, 0, -10 }, 3)
local a_tube, b_tube = tube({ -20, -1, -18 }, { -6, -1, -18 }, 2.5), tube({ -8, -1, -22 }, { -8, -1, -10 }, 2.5)
local far_arch = S.curve { { 60, 0, 0 }, { 60, 0, 6 } }:resample { spacing = 1 }
  :sweep(S.profile.arch { width = 8, height = 5, thickness = 1.5, segments = 12 }, { caps = true })
local mixed, mr = S.carve(ground, { voxel = VOXEL, subtract = { edge_tube, a_tube, { mesh = b_tube, name = "cross" } },
                                     add = { { mesh = far_arch, name = "arch" } } })
T.check(mr.mode == "regional" and #mr.regions == 2, "the overlapping tubes share one region (" .. #mr.regions .. " regions)")
local merged = false
for _, r in ipairs(mr.regions) do if #r.features == 2 then merged = true end end
T.check(merged, "one region holds both overlapping features")
T.check(#mr.off_ground == 1, "the arch off the ground is reported")
local o3, nm3 = topology(mixed, nil)
T.check(nm3 == 0, "mixed: no non-manifold edge (" .. nm3 .. ")")
-- the off-ground arch is a closed piece of its own, so every open edge is on the border
T.check(o3 == 0, "mixed: open edges only on the level's border (" .. o3 .. ")")
local lo, hi = mixed:bounds()
T.check(hi[1] > 55, "the arch off the ground is in the result")
T.check(lo[1] >= -HALF and hi[1] <= 64, "the border stays where the ground's is")

-- 4. a region covering the whole level: auto takes the whole-terrain path; forcing regions still works
local big = tube({ -40, -1, 0 }, { 40, -1, 0 }, 26)
local _, br = S.carve(ground, { voxel = 1, subtract = { big } })
T.check(br.mode == "whole" and br.reason:find("cover", 1, true), "a region covering the level: the whole path")
local forced, fr = S.carve(ground, { voxel = 1, subtract = { big }, mode = "regional" })
local o4, nm4 = topology(forced, nil)
T.check(fr.mode == "regional" and o4 == 0 and nm4 == 0,
  string.format("forced regional over the whole level: manifold (%d open, %d non-manifold)", o4, nm4))

-- 5. the whole path is exactly today's: extrude, from_mesh, CSG, to_mesh, fuse, keep_sourced
do
  local v = S.volume.from_mesh(ground:extrude { depth = 20 }, { voxel = VOXEL })
  v = v:subtract(S.volume.from_mesh(tunnel, { voxel = VOXEL }), { smooth = 0.5 })
  v = v:union(S.volume.from_mesh(arch, { voxel = VOXEL }), { smooth = 1 })
  local today = v:to_mesh {}:fuse { distance = VOXEL / 2 }
    :keep_sourced({ { "terrain", ground }, { "tunnel", { tunnel } }, { "arch", { arch } } }, { tolerance = 1.5 * VOXEL })
  T.check(today:hash() == whole:hash(), "mode whole gives today's result, bit for bit")
end

-- the same bytes for any thread count (tests/recipes/test_lua_threads.sh compares this line)
print("carve hash", regional:hash(), walk:hash(), mixed:hash(), forced:hash())

-- 6. bad input
local bumpy = ground:transform { rotate = { 0, 10, 0 } }
T.raises(function() S.carve(bumpy, { voxel = VOXEL, subtract = { tunnel }, mode = "regional" }) end,
  "regional carving needs a grid ground", "not a grid, forced regional")
local _, fb = S.carve(bumpy, { voxel = 1, subtract = { tunnel } })
T.check(fb.mode == "whole" and fb.reason:find("grid", 1, true), "not a grid: auto falls back to the whole path")
T.raises(function() S.carve(ground, { voxel = VOXEL }) end, "at least one feature", "no features")
T.raises(function() S.carve(ground, { voxel = VOXEL, add = { { mesh = arch, floor = floor } } }) end,
  "'floor' applies to subtracted features only", "floor on an added feature")
T.raises(function() S.carve(ground, { voxel = VOXEL, subtract = { 5 } }) end, "subtract 1 must be a strata.Mesh", "a number as a feature")
T.raises(function() S.carve(ground, { voxel = VOXEL, subtract = { { mesh = tunnel, smooth = -1 } } }) end, "smooth", "negative blend")
T.raises(function() S.carve(ground, { subtract = { tunnel } }) end, "option 'voxel' is required", "voxel required")
T.done()
