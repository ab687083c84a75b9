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
  plateau = {
    height = 4,         -- metres above the terrain's mean
    width = 24,         -- metres, the path's width
  },
  blend = 8,            -- metres over which the terrain eases onto the paths
  depth = 20,           -- metres of solid below the lowest terrain point
  voxel = 0.5,          -- metres per voxel of the signed distance volume
  carve = "auto",       -- volumes around the tunnel and arch only (auto, regional) or over the whole ground (whole)
  adaptivity = 0.1,     -- meshing the volumes: 0 every voxel; more merges flat cells (retopology follows anyway)
  arch_blend = 2,       -- metres of smooth blend where the arch meets the ground (0: a sharp join)
  tunnel_blend = 0,     -- metres of smooth blend at the tunnel mouths
  tunnel_radius = 3.5,  -- metres
  tunnel_floor = 1.5,   -- metres from the tunnel's centre down to its flat floor
  retopo = 35000,       -- triangles of the even surface the detail stage subdivides (0: the meshed surface as it is)
  detail = {
    levels = 2,         -- loop subdivision levels (each x4 triangles; 0: none)
    clear = 4,          -- metres from a path over which the rock fades in
    rock = 1.8,         -- metres of rock displacement
  },
  budget = 50000,       -- triangles of the game mesh (terrain.glb)
  tile = 50,            -- metres per side of the tiles under tiles/
  near_track = 12,      -- the reduction's importance weight within 10 m of the track (1 farther away)
  near_shells = 12,     -- the reduction's importance weight on the tunnel and the arch
  regularize = 0.01,    -- the reductions' edge length term: even triangles, and the weight acts on flat ground
  colour = {
    ao_rays = 64,       -- ambient occlusion rays per point of the game mesh
    ao_distance = 10,   -- metres an AO ray looks for rock
    sun = { 0.45, 0.8, 0.4 }, -- the direction towards the sun
  },
  vegetation = {
    seed = 11,
    trees = 0.012,      -- instances per m^2 where the mask is 1
    tree_radius = 7,    -- metres between trees
    shrubs = 0.08,
    shrub_radius = 2.5,
    grass = 1.2,
    grass_radius = 0.45,
    rocks = 0.6,        -- in crevices
    rock_radius = 1.2,
    ivy = 1.0,          -- on walls
    ivy_radius = 0.9,
  },
  uv = {
    scale = 0.25,       -- uv units per metre (a texture repeats every 4 m)
    conformal = true,   -- least-squares conformal uv per chart on the even (retopologised) surface
    even_steps = 500,   -- conjugate gradient steps (at most) of the conformal map on the even surface
    dense_steps = 40,   -- conjugate gradient steps of the conformal map on the dense, displaced surface
    smooth_subdivision = true, -- subdivide uv smoothly (false: linearly)
    dense_smooth = 0,   -- mean-value smoothing steps on the dense surface after the conformal map
  },
}

-- whole numbers the reductions need, checked before any stage runs
for _, k in ipairs { "budget", "retopo" } do
  local v = P[k]
  if math.type(v) ~= "integer" and not (v == math.floor(v)) or v < (k == "budget" and 1 or 0) then
    S.error(("parameter %s must be a whole number%s, got %s"):format(k, k == "budget" and " >= 1" or " >= 0", tostring(v)))
  end
end

-- the vegetation's densities and distances, checked before the long stages run
for _, k in ipairs { "trees", "tree_radius", "shrubs", "shrub_radius", "grass", "grass_radius", "rocks", "rock_radius",
                     "ivy", "ivy_radius" } do
  local v = P.vegetation[k]
  if type(v) ~= "number" or not (v >= 0) or v == math.huge then
    S.error(("parameter vegetation.%s must be a number >= 0, got %s"):format(k, tostring(v)))
  end
end

-- the parts (recipes/canyon/): other people's files, each re-running only the
-- stages that use it when it changes (the stage cache)
local layout_part = require "canyon.layout"
local rocks = require "canyon.rocks"
local vegetation = require "canyon.vegetation"

local layout = S.stage("layout", function() return layout_part.build(P) end)

local stamped = S.stage("stamp", { layout }, function(l)
  local ground, report = S.stamp(l.terrain, l.targets, { blend = P.blend })
  S.log("stamp: %d points on paths, %d blended", report.moved, report.blended)
  return ground
end)

-- volume and surface (report 3.2 to 3.4): only around the tunnel and the arch
-- does the ground become a signed distance volume (S.carve): there it is
-- carved by the tunnel, joined smoothly to the arch, meshed, fused and sorted
-- into its sources, and stitched back into the ground's own triangles, which
-- stay as they are everywhere else. The tunnel keeps a walkable floor.
local surface = S.stage("shape", { layout, stamped }, function(l, ground)
  local carved, report = S.carve(ground, {
    voxel = P.voxel, depth = P.depth, mode = P.carve, adaptivity = P.adaptivity,
    subtract = { { mesh = l.subtract[1], name = "tunnel", smooth = P.tunnel_blend, floor = l.floor } },
    add = { { mesh = l.add[1], name = "arch", smooth = P.arch_blend } },
  })
  S.log("carve: %s, %d region(s) covering %.1f%% of the ground, %d voxels", report.mode, #report.regions,
        100 * (report.coverage or 1), report.voxels)
  return carved:crop { min = { -P.size / 2, -P.size / 2 }, max = { P.size / 2, P.size / 2 } }
end)

-- retopology (report 5.1): the meshed surface, reduced to a few tens of
-- thousands of even triangles, is what detail subdivides; sources, tunnel
-- mouths and the level's border stay put (keep_groups, keep_boundary)
local even = S.stage("retopo", { surface }, function(g)
  if P.retopo <= 0 then return g end
  local m, r = g:reduce { target = P.retopo, measure = false, regularize = P.regularize, keep_boundary = false }
  S.log("retopo: %d -> %d triangles (largest error %.3f m)", r.faces_before, r.faces_after, r.max_error)
  return m
end)

-- detail (report chapter 4): the rough surface becomes rock while the paths
-- stay clean. The masks are made on the rough surface and subdivision carries
-- them to the dense one (float point attributes are interpolated); face
-- sources and groups are inherited by every child face.
local detailed = S.stage("detail", { layout, stamped, even }, function(l, ground, g)
  return rocks.detail(P, l, ground, g)
end)

-- the game mesh (report chapter 5): the dense UVs smoothed over the rock,
-- a reduction to the budget that keeps more triangles near the track, and
-- the dense UVs carried over source by source (the report's double projection)
-- triangles per square metre of a mesh's faces nearer than 10 m to the
-- track (point attribute near_track below 1) and farther away
local function densities(m)
  local near, P = m:attr("near_track"):totable(), m:attr("P"):totable()
  local n, a = { 0, 0 }, { 0, 0 }
  for f = 1, m:face_count() do
    local c = m:face(f)
    local i, j, k = 3 * c[1] - 2, 3 * c[2] - 2, 3 * c[3] - 2
    local ux, uy, uz = P[j] - P[i], P[j + 1] - P[i + 1], P[j + 2] - P[i + 2]
    local vx, vy, vz = P[k] - P[i], P[k + 1] - P[i + 1], P[k + 2] - P[i + 2]
    local cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    local side = (near[c[1]] + near[c[2]] + near[c[3]]) / 3 < 1 and 1 or 2
    n[side], a[side] = n[side] + 1, a[side] + 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
  end
  return n[1] / a[1], n[2] / a[2]
end

-- the game mesh (report chapter 5): the dense UVs relaxed to a conformal map
-- over the rock, a reduction to the budget that keeps more triangles near the
-- track (and keeps each corner's uv, so no reduced triangle straddles a seam),
-- and the dense UVs carried to it source by source (the report's double projection)
local game = S.stage("game", { detailed }, function(dense)
  local uv, relax = dense:smooth_uvs { iterations = P.uv.dense_smooth, conformal = P.uv.dense_steps > 0,
                                       conformal_iterations = math.max(1, P.uv.dense_steps) }
  -- more triangles near the track, and on the tunnel and the arch (small,
  -- curved, and seen up close)
  local weight = (1 - uv:attr "near_track") * (P.near_track - 1) + 1
  local shells = (uv:group_mask "tunnel" + uv:group_mask "arch"):clamp(0, 1)
  weight = weight + shells * (P.near_shells - 1)
  -- the level's border slides along itself (it is straight; its corners stay)
  -- rather than keeping every one of the dense mesh's 10 k border points
  local lo, r = uv:reduce { target = P.budget, weight = weight, regularize = P.regularize, keep_boundary = false }
  local out, t = lo:transfer_uvs(uv)
  local q
  out, q = out:uv_quality()
  S.log("uv: dense conformal map in %d steps; %d corners farther than 1 m from the dense faces", relax.cg_iterations, t.far)
  S.log("game mesh: %d -> %d triangles, Hausdorff %.3f m (%.5f of the diagonal), largest error %.3f m",
        r.faces_before, r.faces_after, r.hausdorff, r.hausdorff_relative, r.max_error)
  local dn, df = densities(out)
  S.log("game mesh: %.2f triangles per m^2 within 10 m of the track, %.2f farther away (%.1fx)", dn, df, dn / df)
  for _, name in ipairs { "terrain", "tunnel", "arch" } do
    local s = q.sources[name]
    if s then S.log("uv %-8s stretch median %.3f, p95 %.3f, %d flipped (%d faces)", name, s.stretch_median,
                    s.stretch_p95, s.flipped, s.faces) end
  end
  return { mesh = out, dense = uv, report = r, uv = q, transfer = t }
end)

-- colour (report chapter 6): ambient occlusion, a sun and an open-sky term,
-- the report's mask chain, vertex colours and the material mask channels an
-- engine blends textures by
local coloured = S.stage("colour", { game }, function(gm)
  local g, ao = gm.mesh:normals():ambient_occlusion { rays = P.colour.ao_rays, distance = P.colour.ao_distance, seed = P.seed }
  g = g:light { sun = P.colour.sun, name = "sun" }
       -- straight up, 200 m: 0 under the arch and in the tunnel, where AO's 10 m rays may still see sky
       :light { sun = { 0, 1, 0 }, name = "sky", distance = 200 }
       :curvature { name = "curvature", smooth = 3 }
  local ny = g:attr("N"):component(2)
  local up = ny:clamp(0, 1)
  local wall = (1 - ny):remap(0.3, 0.6)                        -- 1 on walls and ceilings, 0 on ground flatter than 45 degrees
  local clear = g:attr "track_mask" * g:attr "plateau_mask"     -- 0 on the paths, 1 four metres away
  local shells = (g:group_mask "tunnel" + g:group_mask "arch"):clamp(0, 1)
  -- the report's chain: AO to the power 7, smoothed, times clamp(N.y, 0, 1), minus the walls
  g = g:smooth_attr(g:attr "ao" ^ 7, { out = "open", iterations = 4 })
  local open = g:attr "open"
  local sky = g:attr "sky"
  local crease = (g:attr "curvature" * -1):remap(0.04, 0.25)     -- concave: crevices and wall feet
  local masks = {
    tree = ((open * up:remap(0.88, 0.96) - wall):clamp(0, 1) * sky * clear * (1 - shells)),
    shrub = ((open:remap(0, 0.6) * up:remap(0.75, 0.9) - wall):clamp(0, 1) * clear * (1 - shells)),
    grass = ((up:remap(0.7, 0.88) - wall):clamp(0, 1) * clear:remap(0.3, 1) * (1 - shells) * g:attr("sun"):remap(0.1, 0.5)
             * sky),
    -- rocks rest in crevices on the ground: not on ceilings, in the tunnel or on the arch
    rock = (crease * (1 - g:attr "ao"):remap(0.15, 0.6) * clear * (1 - shells) * up:remap(0.3, 0.6)),
    ivy = ((1 - ny):remap(0.45, 0.7) * (1 - shells) * sky * clear:remap(0.5, 1)),
    -- material channels: sand on sunny tops, moss away from the sun, rock on walls, wetness in crevices
    sand = (up:remap(0.85, 0.97) * g:attr("sun"):remap(0.5, 0.9) * clear),
    moss = (up:remap(0.5, 0.8) * (1 - g:attr "sun"):remap(0.3, 0.8) * g:attr "ao"),
    rock_material = wall:max(1 - clear):clamp(0, 1),
    wet = (crease:max((1 - g:attr "ao"):remap(0.3, 0.8))):clamp(0, 1),
  }
  for name, m in pairs(masks) do g = g:set(name .. "_mask", m) end
  -- vertex colours: rock, then grass on flat ground, sand, moss and the dirt of the paths, darkened by AO
  local function mix(a, colour, t) return a * (1 - t) + t * colour end
  local lin = function(hex) return S.color_ramp { { 0, hex } }(0) end
  local rock = S.color_ramp { { -1, "#6f6458" }, { 1, "#9a8a76" } }(g:attr "curvature" * 8)
  local albedo = mix(rock, { lin "#56703a" }, (up:remap(0.75, 0.9) * clear))
  albedo = mix(albedo, { lin "#c2ad84" }, masks.sand * 0.7)
  albedo = mix(albedo, { lin "#465326" }, masks.moss * 0.6)
  albedo = mix(albedo, { lin "#7d6650" }, 1 - clear)
  g = g:set("Cd", albedo * (g:attr "ao" * 0.6 + 0.4))
  S.log("colour: %d ambient occlusion rays", ao.rays)
  return g
end)

-- the asset table and the vegetation's rules: recipes/canyon/vegetation.lua
local ASSETS = vegetation.ASSETS

local scattered = S.stage("scatter", { coloured }, function(g) return vegetation.scatter(P, g) end)

S.stage("export", { layout, game, coloured, scattered }, function(l, gm, g, inst)
  if not (P.tile > 0) then S.error("parameter tile must be a number of metres > 0, got " .. tostring(P.tile)) end
  -- face sources and groups drive the later stages; the interchange formats
  -- here do not hold them. The vertex colours Cd go to COLOR_0, the four
  -- material masks to COLOR_1 (sand, moss, rock, wet) and AO to _AO.
  local out = g:pack_masks { r = "sand_mask", g = "moss_mask", b = "rock_material_mask", a = "wet_mask",
                             labels = { r = "sand", g = "moss", b = "rock", a = "wet" } }
               :set("_ao", g:attr "ao")
  local keep = { P = true, N = true, uv = true, Cd = true, mask = true, _ao = true }
  for _, a in ipairs(out:attributes()) do
    if not keep[a.name] and not a.name:match "^mask:" then out = out:remove(a.name) end
  end
  -- the engine formats (report chapter 7): glTF with the instances on
  -- GPU-instanced nodes, the instance list, Unreal T3D for UDK and UE5, USD,
  -- and the level cut into tiles with their instances
  local assets = S.assets(ASSETS)
  S.export.gltf(S.out "terrain.glb", { mesh = out, instances = inst, assets = assets })
  S.export.instances(S.out "scatter.json", inst, assets)
  S.export.t3d(S.out "scatter_udk.t3d", inst, assets, { flavour = "udk" })
  S.export.t3d(S.out "scatter_ue5.t3d", inst, assets, { flavour = "ue5" })
  S.export.usda(S.out "level.usda", { mesh = out, instances = inst, assets = assets })
  -- lines half a tile off the centre: the level's border (a triangle wide, not straight) stays inside the outer tiles
  local tiles = out:tiles { size = P.tile, origin = { -P.tile / 2, -P.tile / 2 } }
  S.export.tiles("tiles", tiles, { points = inst })
  -- OBJ holds positions, normals, uv (and, as the export issue adds, colours); the masks live in the glTF
  local obj = out:remove("mask"):remove("_ao")
  for _, a in ipairs(obj:attributes()) do if a.name:match "^mask:" then obj = obj:remove(a.name) end end
  obj:save(S.out "terrain.obj")
  inst:save(S.out "instances.ply")
  -- the layout's own geometry, as OBJ (keeps UVs and face groups) for the next stages and for DCC tools
  for i, t in ipairs(l.targets) do t:save(S.out(("inputs/path_%d.obj"):format(i))) end
  l.subtract[1]:save(S.out "inputs/tunnel.obj")
  l.add[1]:save(S.out "inputs/arch.obj")
  l.floor:save(S.out "inputs/tunnel_floor.obj")
  local styles = {}
  for name, a in pairs(ASSETS) do styles[name] = a.proxy end
  local proxies = inst:proxies { styles = styles }
  S.preview(g, proxies)
  -- with --preview, close-ups of the rock on the dense mesh: the arch and the
  -- plateau's edge, and the canyon where it passes the tunnel under the embankment
  if S.previewing then
    S.view("closeup_arch", gm.dense:crop { min = { -75, -40 }, max = { -5, 30 } }, { azimuth = 210, elevation = 28 })
    S.view("closeup_canyon", gm.dense:crop { min = { -30, -50 }, max = { 40, 20 } }, { azimuth = 40, elevation = 32 })
    -- the arch and the plateau with their vegetation (the proxies are a mesh: cropped by their faces' centres)
    local lo, hi = { -75, -30 }, { -5, 40 }
    S.view("vegetation", g:crop { min = lo, max = hi }, proxies:crop { min = lo, max = hi }, { azimuth = 200, elevation = 30 })
    -- the level from above, as a map
    S.view("map", g, proxies, { view = "map", width = 1024, height = 1024 })
  end
  S.log("terrain: %s; %d instances", tostring(g), inst:point_count())
end)
