-- reduce_inputs: the two inputs of bench/bench_reduce.c, canyon detail meshes
-- of about 845k and 1.5M triangles, written as binary PLY:
--   reduce_845k.ply    voxel 0.773 m, Loop 1 level (845,368)
--   reduce_1500k.ply   voxel 0.58 m, Loop 1 level (1,501,700)
-- Made the way recipes/canyon.lua makes its detail mesh (terrain, stamp,
-- extrude, volume CSG, to_mesh, keep_sourced, crop, subdivide, displace),
-- with the canyon's parameters, except that `fuse` is skipped (fuse = false):
-- when these inputs were chosen it made non-manifold edges (issue 11,
-- bench/manifold_stages.lua), which the reduction refuses, while to_mesh's
-- output is manifold; the inputs stay the same meshes since. `-p fuse=true`
-- welds as the canyon does (distance voxel / 2). Each mesh's edge report is
-- printed (one JSON object per line) and a mesh with a non-manifold edge is
-- an error. The triangle counts scale as 1 / voxel^2.
--   ./build/strata run bench/reduce_inputs.lua --out out/reduce_inputs --quiet
local S = require "strata"

local P = S.params {
  seed = 7,
  size = 200,            -- metres, square level
  cells = 200,           -- terrain grid cells per side
  small = { voxel = 0.773, levels = 1 }, -- 845,368 triangles
  large = { voxel = 0.58, levels = 1 },  -- 1,501,700 triangles
  rock = 1.8,            -- metres of rock displacement
  clear = 4,             -- metres from a path over which the rock fades in
  fuse = false,          -- weld after to_mesh as the canyon does (changes the triangle counts)
}

-- the canyon's layout (recipes/canyon.lua, stage "layout" and "stamp")
local function layout()
  local cell = P.size / P.cells
  local margin = math.ceil(4 / cell)
  local terrain = S.grid { size = { P.size + 2 * margin * cell, P.size + 2 * margin * cell },
                           cells = { P.cells + 2 * margin, P.cells + 2 * margin } }
    :displace_noise { kind = "fbm", amplitude = 30, frequency = 0.012, octaves = 5, seed = P.seed }
  local track = S.curve { {-95, 0, -70}, {-55, 0, -20}, {-10, 0, -35}, {25, 0, 5}, {15, 0, 45}, {60, 0, 70}, {95, 0, 60} }
    :set("width", S.array { 1, 1, 1.4, 1, 1, 1.2, 1 })
    :smooth { segments = 12 }:resample { spacing = 2 }
    :project(terrain, { offset = -6 })
  local n = #track
  track = track:set("P", (track:attr "P"):map(function(i, x, y, z)
    local t = (i - 1) / (n - 1)
    local s = math.max(0, 1 - math.abs(t - 0.72) / 0.1)
    s = s * s * (3 - 2 * s)
    return x, y + s * (6 + 5), z
  end))
  local track_surface = track:sweep(S.profile.u { width = 10, bank_height = 3, bank_width = 4 })
  local plateau = S.curve { {-80, 4, 40}, {-60, 4, 70}, {-30, 4, 80} }
    :smooth { segments = 12 }:resample { spacing = 2 }
    :sweep(S.profile.flat { width = 24, segments = 4 })
  local peak = math.floor(0.72 * (n - 1)) + 1
  local px, py, pz = track:point(peak)
  local qx, _, qz = track:point(peak + 1)
  local dx, dz = qx - px, qz - pz
  local len = math.sqrt(dx * dx + dz * dz)
  local sx, sz = -dz / len, dx / len
  local tunnel_points = {}
  for k, s in ipairs { -32, -16, 0, 16, 32 } do tunnel_points[k] = { px + sx * s, py - 5, pz + sz * s } end
  local tunnel = S.curve(tunnel_points):resample { spacing = 1 }
    :sweep(S.profile.circle { radius = 3.5, segments = 24 }, { caps = true })
  local arch = S.curve { {-40, 0, -5}, {-40, 0, 5} }:resample { spacing = 1 }
    :project(terrain, { offset = -3 })
    :sweep(S.profile.arch { width = 22, height = 12, thickness = 3, segments = 24 }, { caps = true })
  local ground = S.stamp(terrain, { track_surface, plateau }, { blend = 8 })
  return { ground = ground, targets = { track_surface, plateau }, tunnel = tunnel, arch = arch }
end

-- the canyon's shape and detail stages at one voxel size (fuse only with -p fuse=true)
local function detail_mesh(l, voxel, levels)
  local v = S.volume.from_mesh(l.ground:extrude { depth = 20 }, { voxel = voxel })
  v = v:subtract(S.volume.from_mesh(l.tunnel, { voxel = voxel }), { smooth = 0 })
       :union(S.volume.from_mesh(l.arch, { voxel = voxel }), { smooth = 2 })
  local surface = v:to_mesh {}
  if P.fuse then surface = surface:fuse { distance = voxel / 2 } end
  local kept = surface:keep_sourced({ { "terrain", l.ground }, { "tunnel", { l.tunnel } }, { "arch", { l.arch } } },
                                         { tolerance = voxel * 1.5 })
  local g = kept:crop { min = { -P.size / 2, -P.size / 2 }, max = { P.size / 2, P.size / 2 } }
  local m = g:distance_to(l.targets[1], { blend = P.clear, mode = "3d", name = "track_mask" })
             :distance_to(l.targets[2], { blend = P.clear, mode = "3d", name = "plateau_mask" })
  local dense = levels > 0 and m:subdivide { levels = levels, scheme = "loop" } or m
  local steep = (1 - dense:attr("N"):component(2):abs()):remap(0.15, 0.6, 0.3, 1)
  local mask = dense:attr "track_mask" * dense:attr "plateau_mask" * steep
  local rock = dense:displace { mask = mask, layers = {
    { noise = { type = "worley", feature = "f1", frequency = 0.25, seed = P.seed, fractal = "fbm", octaves = 3,
                warp = { noise = { type = "simplex", frequency = 0.1, seed = P.seed + 1 }, amplitude = 1.5 } },
      amplitude = P.rock, offset = -0.5 * P.rock },
    { noise = { type = "perlin", frequency = { 0.08, 0.9, 0.08 }, seed = P.seed + 2 }, amplitude = 0.3 * P.rock },
    { noise = { type = "veins", frequency = 0.15, seed = P.seed + 3, width = 0.06 }, amplitude = 0.4 * P.rock,
      invert = true },
  } }
  -- P and N (and uv, when there is one) are what the bench needs
  return rock:remove("source"):remove("group:terrain"):remove("group:tunnel"):remove("group:arch")
             :remove("track_mask"):remove("plateau_mask")
end

local l = layout()
for _, c in ipairs { { "reduce_845k.ply", P.small }, { "reduce_1500k.ply", P.large } } do
  local m = detail_mesh(l, c[2].voxel, c[2].levels)
  local e = m:edges()
  io.write(string.format('{"file": "%s", "voxel": %g, "levels": %d, "triangles": %d, "points": %d, ' ..
                         '"edges": %d, "open": %d, "nonmanifold": %d, "misoriented": %d}\n',
                         c[1], c[2].voxel, c[2].levels, m:face_count(), m:point_count(), e.edges, e.open,
                         e.nonmanifold, e.misoriented))
  if e.nonmanifold ~= 0 then error(("%s: %d non-manifold edges"):format(c[1], e.nonmanifold)) end
  m:save(S.out(c[1]))
end
