-- canyon: the level every stage of strata extends (see docs/guide.md).
-- Layout (report 2.1, 3.1): a noise terrain, a winding track projected 6 m
-- below it so stamping cuts a canyon, with one stretch raised above the ground
-- into an embankment; a second path stamped as a flat plateau; a tunnel tube
-- under the embankment and an arch solid. Volume (3.2 to 3.4): the stamped
-- terrain is extruded, carved by the tunnel, joined smoothly to the arch, meshed,
-- fused, and cut down to the faces that belong to a source. Detail (4): the
-- surface is subdivided and displaced into rock, masked so the paths stay clean.
-- Run: strata run recipes/canyon.lua --preview   (outputs in out/canyon/)
local S = require "strata"

local P = S.params {
  seed = 7,
  size = 200,           -- metres, square level
  cells = 200,          -- grid cells per side
  terrain = {
    amplitude = 30,     -- metres of height variation (fBm peaks reach about a third of it)
    frequency = 0.012,  -- cycles per metre of the first octave
    octaves = 5,
  },
  track = {
    width = 10,         -- metres of flat floor
    depth = 6,          -- metres below the terrain (the canyon)
    embankment = 5,     -- metres above the terrain on the raised stretch
    bank = 3,           -- height of the banks beside the floor
  },
  plateau = { height = 4, width = 24 },  -- metres above the terrain's mean, path width
  blend = 8,            -- metres over which the terrain eases onto the paths
  depth = 20,           -- metres of solid below the lowest terrain point
  voxel = 0.5,          -- metres per voxel of the signed distance volume
  arch_blend = 2,       -- metres of smooth blend where the arch meets the ground (0: a sharp join)
  tunnel_blend = 0,     -- metres of smooth blend at the tunnel mouths
  tunnel_radius = 3.5,  -- metres
  detail = {
    levels = 1,         -- loop subdivision levels (each x4 triangles; 0: none)
    clear = 4,          -- metres from a path over which the rock fades in
    rock = 1.8,         -- metres of rock displacement
  },
}

local layout = S.stage("layout", function()
  -- the terrain reaches a few metres past the level on every side and is
  -- cropped after meshing, so the level's border is plain ground, not the rim
  -- where the extrusion's walls meet the top (noise is keyed by world position:
  -- the level itself is the same as without the margin)
  local cell = P.size / P.cells
  local margin = math.ceil(4 / cell)
  local terrain = S.grid { size = { P.size + 2 * margin * cell, P.size + 2 * margin * cell },
                           cells = { P.cells + 2 * margin, P.cells + 2 * margin } }
    :displace_noise { kind = "fbm", amplitude = P.terrain.amplitude, frequency = P.terrain.frequency,
                      octaves = P.terrain.octaves, seed = P.seed }

  -- the track: a designer's few control points, smoothed, draped onto the
  -- terrain 6 m down, then one stretch lifted above the ground
  local track = S.curve { {-95, 0, -70}, {-55, 0, -20}, {-10, 0, -35}, {25, 0, 5}, {15, 0, 45}, {60, 0, 70}, {95, 0, 60} }
    :set("width", S.array { 1, 1, 1.4, 1, 1, 1.2, 1 })     -- the path widens in places (report 3.1.2)
    :smooth { segments = 12 }:resample { spacing = 2 }
    :project(terrain, { offset = -P.track.depth })
  local n = #track
  local lift = (track:attr "P"):map(function(i, x, y, z)
    -- a smooth bump over 62%..82% of the track: the embankment
    local t = (i - 1) / (n - 1)
    local s = math.max(0, 1 - math.abs(t - 0.72) / 0.1)
    s = s * s * (3 - 2 * s)
    return x, y + s * (P.track.depth + P.track.embankment), z
  end)
  track = track:set("P", lift)
  local track_surface = track:sweep(S.profile.u { width = P.track.width, bank_height = P.track.bank, bank_width = 4 })

  -- the plateau: a path at a fixed height, not projected (report 3.1.1)
  local plateau = S.curve { {-80, P.plateau.height, 40}, {-60, P.plateau.height, 70}, {-30, P.plateau.height, 80} }
    :smooth { segments = 12 }:resample { spacing = 2 }
    :sweep(S.profile.flat { width = P.plateau.width, segments = 4 })

  -- subtraction and addition solids for the volume stage (report 3.3)
  -- the tunnel runs under the embankment, across the track: at the level the
  -- ground had before the embankment raised it, so its ends open out where the
  -- terrain is back to its own height
  local peak = math.floor(0.72 * (n - 1)) + 1
  local px, py, pz = track:point(peak)
  local qx, _, qz = track:point(peak + 1)
  local dx, dz = qx - px, qz - pz
  local len = math.sqrt(dx * dx + dz * dz)
  local sx, sz = -dz / len, dx / len                -- across the track
  local ground_y = py - P.track.embankment
  local tunnel_points = {}
  for k, s in ipairs { -32, -16, 0, 16, 32 } do tunnel_points[k] = { px + sx * s, ground_y, pz + sz * s } end
  local tunnel = S.curve(tunnel_points):resample { spacing = 1 }
    :sweep(S.profile.circle { radius = P.tunnel_radius, segments = 24 }, { caps = true })
  local arch = S.curve { {-40, 0, -5}, {-40, 0, 5} }:resample { spacing = 1 }
    :project(terrain, { offset = -3 })
    :sweep(S.profile.arch { width = 22, height = 12, thickness = 3, segments = 24 }, { caps = true })
  return { terrain = terrain, targets = { track_surface, plateau }, subtract = { tunnel }, add = { arch } }
end)

local stamped = S.stage("stamp", { layout }, function(l)
  local ground, report = S.stamp(l.terrain, l.targets, { blend = P.blend })
  S.log("stamp: %d points on paths, %d blended", report.moved, report.blended)
  return ground
end)

-- volume and surface (report 3.2 to 3.4): extrude the stamped ground into a
-- solid, carve the tunnel and add the arch in the volume, mesh, fuse, and keep
-- only faces that belong to a source (the extrusion's walls and bottom go,
-- tunnel ceilings and the arch's underside stay)
local surface = S.stage("shape", { layout, stamped }, function(l, ground)
  local solid = ground:extrude { depth = P.depth }
  local v = S.volume.from_mesh(solid, { voxel = P.voxel })
  local tunnel = S.volume.from_mesh(l.subtract[1], { voxel = P.voxel })
  local arch = S.volume.from_mesh(l.add[1], { voxel = P.voxel })
  v = v:subtract(tunnel, { smooth = P.tunnel_blend }):union(arch, { smooth = P.arch_blend })
  S.log("volume: %s", tostring(v))
  local mesh = v:to_mesh {}:fuse { distance = P.voxel / 2 }
  local kept, report = mesh:keep_sourced({ { "terrain", ground }, { "tunnel", l.subtract }, { "arch", l.add } },
                                         { tolerance = P.voxel * 1.5 })
  S.log("keep_sourced: %d faces kept, %d deleted", report.kept, report.deleted)
  return kept:crop { min = { -P.size / 2, -P.size / 2 }, max = { P.size / 2, P.size / 2 } }
end)


-- detail (report chapter 4): the rough surface becomes rock while the paths
-- stay clean. The masks are made on the rough surface and subdivision carries
-- them to the dense one (float point attributes are interpolated); face
-- sources and groups are inherited by every child face.
local detailed = S.stage("detail", { layout, surface }, function(l, g)
  -- 0 on a path, easing to 1 over P.detail.clear metres from it (3D distance,
  -- so the tunnel under the embankment is rock, not path)
  local m = g:distance_to(l.targets[1], { blend = P.detail.clear, mode = "3d", name = "track_mask" })
             :distance_to(l.targets[2], { blend = P.detail.clear, mode = "3d", name = "plateau_mask" })
  local dense = P.detail.levels > 0 and m:subdivide { levels = P.detail.levels, scheme = "loop" } or m
  -- more rock where the ground is steep: 0.3 of it on flat ground, all of it
  -- on walls, ceilings and the arch's underside
  local steep = (1 - dense:attr("N"):component(2):abs()):remap(0.15, 0.6, 0.3, 1)
  local mask = dense:attr "track_mask" * dense:attr "plateau_mask" * steep
  local rock, d = dense:displace { mask = mask, layers = {
    -- blobby rock: warped cellular lumps pushed out (report 4.3 "perturbed Worley")
    { noise = { type = "worley", feature = "f1", frequency = 0.25, seed = P.seed, fractal = "fbm", octaves = 3,
                warp = { noise = { type = "simplex", frequency = 0.1, seed = P.seed + 1 }, amplitude = 1.5 } },
      amplitude = P.detail.rock, offset = -0.5 * P.detail.rock },
    -- sediment layers: a higher frequency in Y gives horizontal bands
    { noise = { type = "perlin", frequency = { 0.08, 0.9, 0.08 }, seed = P.seed + 2 }, amplitude = 0.3 * P.detail.rock },
    -- cracks: ridged cellular veins pushed in
    { noise = { type = "veins", frequency = 0.15, seed = P.seed + 3, width = 0.06 }, amplitude = 0.4 * P.detail.rock,
      invert = true },
  } }
  S.log("detail: %s, displacement %.2f to %.2f m", tostring(rock), d.min, d.max)
  return rock
end)
S.stage("export", { layout, detailed }, function(l, g)
  -- face sources and groups drive the later stages (UVs per source); the
  -- interchange formats here do not hold them
  local out = g:remove("source"):remove("group:terrain"):remove("group:tunnel"):remove("group:arch")
               :remove("track_mask"):remove("plateau_mask")
  out:save(S.out "terrain.glb")
  out:save(S.out "terrain.obj")
  -- the layout's own geometry, as OBJ (keeps UVs and face groups) for the next stages and for DCC tools
  for i, t in ipairs(l.targets) do t:save(S.out(("inputs/path_%d.obj"):format(i))) end
  l.subtract[1]:save(S.out "inputs/tunnel.obj")
  l.add[1]:save(S.out "inputs/arch.obj")
  S.preview(g)
  -- with --preview, close-ups of the rock: the arch and the plateau's edge, and
  -- the canyon where it passes the tunnel under the embankment
  if S.previewing then
    S.view("closeup_arch", g:crop { min = { -75, -40 }, max = { -5, 30 } }, { azimuth = 210, elevation = 28 })
    S.view("closeup_canyon", g:crop { min = { -30, -50 }, max = { 40, 20 } }, { azimuth = 40, elevation = 32 })
  end
  S.log("terrain: %s", tostring(g))
end)
