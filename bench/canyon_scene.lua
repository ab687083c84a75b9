-- canyon_scene: BENCH.md's bench scene canyon-N, built from its closed-form
-- definition with the public Lua API, and the whole pipeline timed stage by
-- stage, printed as one JSON object on stdout with BENCH.md's Blender 3.4
-- figures beside each stage (reference: null where the table has none).
--
--   ./build/strata run bench/canyon_scene.lua --out /tmp/cs -p size=200 --quiet
--   ./build/strata run bench/canyon_scene.lua --out /tmp/cs -p size=1000 --quiet
--   ... -p carve=whole       today's whole-terrain volume path
--   ... -p carve=regional    S.carve (an error when this build has none);
--                            -p carve_margin=M passes S.carve's margin
--   (default carve=auto: S.carve when the build has it, else the whole path)
--
-- One size per process: the peak memory (VmHWM) never goes down. The scene:
--   terrain  N x N m grid, 1 m cells, centred on the origin, y = h(x, b) with
--            b = -z (BENCH.md's sines and hill)
--   path     control points every ~2 m along BENCH.md's parametric curve,
--            resampled to 1 m, projected onto the terrain + 0.3 m, swept flat
--            10 m wide (10 segments); the sweep's cross-sections are levelled
--            with the curve's tilt (a rotation-minimising frame alone rolls
--            them: up to ~80 degrees on canyon-200)
--   tunnel   centreline every 1 m for s in [-N/4, N/4] at h_sines + 1 m, a
--            capped 5 m circle of 32 segments
-- Pipeline: stamp (blend 0: BENCH.md gives none), carve (extrude 40 m, 0.5 m
-- voxels, band 3, the tunnel subtracted with a 1 m smooth blend; the exact
-- subtract is timed once beside it, outside the totals), mesh, reduce to
-- 35 000, UVs (canyon.lua's projection and conformal map on the even mesh,
-- before subdividing, as canyon.lua does), subdivide 2 levels (Catmull-Clark,
-- as the reference: 35 k -> 840 k triangles), displace along N (worley F1 at
-- 0.15 cycles/m, weight 0.7, plus perlin fBm at 0.4 cycles/m, 4 octaves,
-- weight 0.3, up to 1.2 m), reduce to 50 000, AO (10 m rays), scatter (2 m,
-- up to 1 candidate per m^2 weighted by clamp(N.y, 0, 1)), export glb and obj.
-- Heights are a Lua map over the points (-p heights=hybrid: the sines in a
-- map, the hill in Array math; slower: 0.65 s against 0.47 s at N = 1000,
-- and Arrays have no sin).
-- Timing uses strata.core's clock (wall) and os.clock (CPU, every thread);
-- peak memory is the process's VmHWM from /proc/self/status. Each stage's
-- started_s is that clock (CLOCK_MONOTONIC) at its start, to cut a profile
-- into stages: perf record -k CLOCK_MONOTONIC -g ..., then perf report
-- --time START,END with a stage's started_s and started_s + wall_s.
local S = require "strata"
local core = require "strata.core" -- the wall clock only

local P = S.params {
  size = 200,          -- N: metres per side of the level (canyon-N)
  carve = "auto",      -- auto (S.carve when the build has it) | regional | whole
  heights = "map",     -- map (one Lua call per point) | hybrid (hill in Array math)
  voxel = 0.5,         -- metres
  band = 3,            -- voxels, the narrow band's half width
  depth = 40,          -- metres of solid below the lowest terrain point
  tunnel_blend = 1,    -- metres of smooth blend where the tunnel is subtracted
  carve_margin = 0,    -- S.carve's margin in metres around each region (0: S.carve's default)
  adaptivity = 0.1,    -- S.carve's to_mesh adaptivity (0: every voxel meshed; the whole path always uses 0)
  exact = true,        -- also time the exact subtract once (whole path only)
  retopo = 35000,      -- triangles of the even mesh
  levels = 2,          -- subdivision levels
  scheme = "catmark",  -- catmark (as the reference) | loop
  rock = 1.2,          -- metres: the displacement's largest value
  budget = 50000,      -- triangles of the game mesh
  ao_rays = 16,        -- rays per point (the reference: Cycles, 16 samples)
  ao_distance = 10,    -- metres
  scatter_radius = 2,  -- metres
  scatter_density = 1, -- candidates per m^2 where N.y = 1
  seed = 7,
}
local N = P.size
if not (N >= 20) then S.error("parameter size must be at least 20 m, got " .. tostring(N)) end
if math.floor(N) ~= N then S.error("parameter size must be a whole number of metres, got " .. tostring(N)) end

-- ---------------------------------------------------------------------------
-- measuring
-- ---------------------------------------------------------------------------
local NULL = setmetatable({}, { __tostring = function() return "null" end })

local function vm(field)
  local f = io.open("/proc/self/status", "r")
  if not f then return nil end
  local s = f:read "a"
  f:close()
  local kb = s:match(field .. ":%s*(%d+) kB")
  return kb and tonumber(kb) / 1024 or nil
end
local function peak_mb() return vm "VmHWM" or core.peak_memory() / 1048576 end
local function loadavg()
  local f = io.open("/proc/loadavg", "r")
  if not f then return NULL end
  local a, b, c = f:read("a"):match("^(%S+) (%S+) (%S+)")
  f:close()
  return { tonumber(a), tonumber(b), tonumber(c) }
end
local function cores()
  local f = io.open("/proc/cpuinfo", "r")
  if not f then return NULL end
  local n = 0
  for line in f:lines() do if line:match "^processor%s*:" then n = n + 1 end end
  f:close()
  return n
end

-- BENCH.md's table (Blender 3.4.1 Geometry Nodes, 2 vCPUs, median of 3):
-- wall seconds and CPU seconds per stage, for canyon-200 and canyon-1000
local REF = {
  [200] = {
    from_mesh = { wall_s = 2.68, cpu_s = 5.1, voxels = 3.19e6, stage = "mesh -> volume, 3-voxel narrow band" },
    subtract_exact = { wall_s = 1.05, cpu_s = 1.3, stage = "mesh boolean (exact)" },
    to_mesh = { wall_s = 1.29, cpu_s = 2.0, triangles = 1.48e6, stage = "volume -> mesh" },
    reduce_35k = { wall_s = 18.9, cpu_s = 19.0, stage = "decimate 1.48 M -> 35 k (single thread)" },
    subdivide = { wall_s = 1.09, cpu_s = 1.3, triangles = 840000, stage = "subdivide 2 levels (Catmull-Clark)" },
    displace = { wall_s = 0.73, cpu_s = 1.2, stage = "displace (cellular + fBm along N)" },
    reduce_50k = { wall_s = 8.59, cpu_s = 8.7, stage = "decimate 840 k -> 50 k" },
    ao = { wall_s = 1.20, cpu_s = 2.25, points = 25000, stage = "AO bake (Cycles, 16 samples, 25 k vertices)" },
    scatter = { wall_s = 0.09, cpu_s = 0.10, instances = 5900, stage = "scatter (Poisson, 2 m)" },
    export_glb = { wall_s = 0.23, cpu_s = NULL, stage = "export glb (50 k triangles)" },
    export_obj = { wall_s = 0.06, cpu_s = NULL, stage = "export obj (50 k triangles)" },
    total = { wall_s = 48.5, cpu_s = NULL, peak_mb = 1.3 * 1024, stage = "whole chain" },
    filled = { wall_s = 15.1, cpu_s = 29.8, voxels = 12.8e6, stage = "mesh -> volume, interior filled" },
  },
  [1000] = {
    from_mesh = { wall_s = 62.7, cpu_s = 122, voxels = 62.8e6, stage = "mesh -> volume, 3-voxel narrow band" },
    subtract_exact = { wall_s = 43.4, cpu_s = 56.4, stage = "mesh boolean (exact)" },
    to_mesh = { wall_s = 30.0, cpu_s = 49.0, triangles = 31e6, stage = "volume -> mesh" },
    reduce_35k = { wall_s = NULL, cpu_s = NULL, stage = "decimate -> 35 k: not run (> 6 min)" },
    total = { wall_s = NULL, cpu_s = NULL, more_than_s = 600, peak_mb = 10.1 * 1024,
              stage = "whole chain: > 10 min; 10.1 GiB by the volume -> mesh stage" },
    filled = { wall_s = 361, cpu_s = 704, voxels = 322e6, stage = "mesh -> volume, interior filled" },
  },
}
local ref = REF[N] or {}
-- the regional carve does what the three volume rows do together
local function ref_carve()
  local a, b, c = ref.from_mesh, ref.subtract_exact, ref.to_mesh
  if not (a and b and c) then return NULL end
  return { wall_s = a.wall_s + b.wall_s + c.wall_s, cpu_s = a.cpu_s + b.cpu_s + c.cpu_s,
           stage = "sum of mesh -> volume (band), mesh boolean (exact) and volume -> mesh" }
end

local stages = {}       -- in order: {name, wall_s, cpu_s, ...}
local extra_wall, extra_cpu = 0, 0  -- stages outside the pipeline (the exact subtract)
-- runs fn as one stage; fn returns its results and a table
-- {input = {...}, output = {...}, items = n, unit = "...", extra fields}
local function stage(name, fn, opts)
  opts = opts or {}
  collectgarbage "collect"
  local w0, c0 = core.now(), os.clock()
  local r = table.pack(S.stage(name, fn))
  local wall, cpu = core.now() - w0, os.clock() - c0
  local info = r[r.n] or {}
  local row = { name = name, wall_s = wall, cpu_s = cpu, started_s = w0, input = info.input or NULL, output = info.output or NULL }
  if info.items then
    row.throughput = { [info.unit .. "_per_s"] = math.floor(info.items / math.max(wall, 1e-9) + 0.5) }
  end
  for k, v in pairs(info) do
    if k ~= "input" and k ~= "output" and k ~= "items" and k ~= "unit" then row[k] = v end
  end
  row.peak_mb = peak_mb()
  row.rss_mb = vm "VmRSS" or NULL
  local rk = opts.ref or name
  row.reference = (type(rk) == "function" and rk()) or ref[rk] or NULL
  if opts.extra then
    row.extra = true
    extra_wall, extra_cpu = extra_wall + wall, extra_cpu + cpu
  end
  stages[#stages + 1] = row
  return table.unpack(r, 1, r.n - 1)
end

-- ---------------------------------------------------------------------------
-- the scene (BENCH.md, "Geometry"): +Y up, b = -z
-- ---------------------------------------------------------------------------
local sin, cos, exp, pi = math.sin, math.cos, math.exp, math.pi
local hill_x, hill_b, hill_2s2 = 0.12 * N, -0.08 * N, 2 * (0.1 * N) ^ 2
local function h_sines(x, b)
  return 15 * (0.5 * sin(2 * pi * x / 97 + 0.4) * sin(2 * pi * b / 131 + 1.3)
               + 0.3 * sin(2 * pi * (x + 0.6 * b) / 53 + 2.1) + 0.2 * sin(2 * pi * (0.3 * x - b) / 29 + 0.7))
end
local function h(x, b)
  return h_sines(x, b) + 20 * exp(-((x - hill_x) ^ 2 + (b - hill_b) ^ 2) / hill_2s2)
end

local wall0, cpu0 = core.now(), os.clock()
local load_start = loadavg()

local terrain = stage("terrain", function()
  local grid = S.grid { size = N, cells = N }
  local Pa = grid:attr "P"
  local pos
  if P.heights == "hybrid" then
    local y = Pa:map(function(_, x, _, z) return x, h_sines(x, -z), z end):component(2)
    local x, b = Pa:component(1), Pa:component(3) * -1
    local e = S.array(#x, 1, exp(1)) ^ (((x - hill_x) ^ 2 + (b - hill_b) ^ 2) * (-1 / hill_2s2))
    y = y + e * 20
    pos = Pa:map(function(i, x, _, z) return x, 0, z end) + y * { 0, 1, 0 }
  elseif P.heights == "map" then
    pos = Pa:map(function(_, x, _, z) return x, h(x, -z), z end)
  else
    S.error("parameter heights must be map or hybrid, got " .. P.heights)
  end
  local t = grid:set("P", pos):normals()
  local lo, hi = t:attr("P"):component(2):range()
  return t, { output = { points = t:point_count(), triangles = t:face_count() }, items = t:point_count(),
              unit = "points", heights = P.heights, height_range_m = { lo, hi } }
end)

-- the path: x = -0.45N + 0.9N t, b = 0.22N sin(2pi 1.25 t + 0.3) + 0.04N sin(2pi 3.1 t)
local function path_xb(t)
  return -0.45 * N + 0.9 * N * t, 0.22 * N * sin(2 * pi * 1.25 * t + 0.3) + 0.04 * N * sin(2 * pi * 3.1 * t)
end

-- per ring of a flat sweep: the angle (degrees) its cross-section rises to
-- the right of the horizontal, about the curve's tangent
local function ring_roll(curve, mesh, ring_points)
  local n = curve:point_count()
  local C = curve:attr("P"):totable()
  local M = mesh:attr("P"):totable()
  local roll, worst = {}, 0
  for i = 1, n do
    local a, b = math.max(i - 1, 1), math.min(i + 1, n)
    -- the tangent: the bisector of the unit segment directions (as the sweep's frames)
    local tx, ty, tz = 0, 0, 0
    for _, s in ipairs { { a, i }, { i, b } } do
      if s[1] ~= s[2] then
        local dx, dy, dz = C[3 * s[2] - 2] - C[3 * s[1] - 2], C[3 * s[2] - 1] - C[3 * s[1] - 1], C[3 * s[2]] - C[3 * s[1]]
        local l = math.sqrt(dx * dx + dy * dy + dz * dz)
        tx, ty, tz = tx + dx / l, ty + dy / l, tz + dz / l
      end
    end
    local l = math.sqrt(tx * tx + ty * ty + tz * tz)
    tx, ty, tz = tx / l, ty / l, tz / l
    -- horizontal right: t x Y; its up: right x t
    local hx, hz = -tz, tx
    local hl = math.sqrt(hx * hx + hz * hz)
    hx, hz = hx / hl, hz / hl
    local ux, uy, uz = -hz * ty, hz * tx - hx * tz, hx * ty
    local L, R = (i - 1) * ring_points + 1, i * ring_points
    local vx, vy, vz = M[3 * R - 2] - M[3 * L - 2], M[3 * R - 1] - M[3 * L - 1], M[3 * R] - M[3 * L]
    roll[i] = math.deg(math.atan(vx * ux + vy * uy + vz * uz, vx * hx + vz * hz))
    worst = math.max(worst, math.abs(vy))
  end
  return roll, worst
end

local path, path_curve = stage("path", function()
  -- control points every ~2 m: the count from the curve's length, measured finely
  local len, px, pb = 0, path_xb(0)
  for k = 1, 20000 do
    local x, b = path_xb(k / 20000)
    len, px, pb = len + math.sqrt((x - px) ^ 2 + (b - pb) ^ 2), x, b
  end
  local n = math.max(2, math.floor(len / 2 + 0.5))
  local pts = {}
  for k = 0, n do
    local x, b = path_xb(k / n)
    pts[k + 1] = { x, 0, -b }
  end
  local curve = S.curve(pts):resample { spacing = 1 }:project(terrain, { offset = 0.3 })
  local profile = S.profile.flat { width = 10, segments = 10 }
  -- the rotation-minimising frames roll the cross-sections on a winding,
  -- climbing path; a tilt per point turns each back to level
  local roll, before = ring_roll(curve, curve:sweep(profile), 11)
  local surface = curve:set("tilt", S.array(roll)):sweep(profile)
  local _, after = ring_roll(curve, surface, 11)
  return surface, curve, { input = { control_points = n + 1 }, output = { curve_points = curve:point_count(),
           triangles = surface:face_count() }, length_m = curve:length(), level_error_m = { before = before, after = after } }
end)

local tunnel = stage("tunnel", function()
  local a = math.rad(35)
  local dx, db = cos(a), sin(a)      -- heading 35 degrees from +x towards +b
  local nx, nb = -db, dx             -- perpendicular
  local pts = {}
  local half = 0.25 * N
  local n = math.floor(2 * half + 0.5)
  for k = 0, n do
    local s = -half + 2 * half * k / n
    local w = 0.04 * N * sin(pi * s / half)
    local x, b = hill_x + s * dx + w * nx, hill_b + s * db + w * nb
    pts[k + 1] = { x, h_sines(x, b) + 1, -b }
  end
  local tube = S.curve(pts):sweep(S.profile.circle { radius = 5, segments = 32 }, { caps = true })
  return tube, { output = { centreline_points = #pts, triangles = tube:face_count() }, closed = tube:edges().closed }
end)

local ground = stage("stamp", function()
  local g, r = S.stamp(terrain, { path })
  return g, { input = { points = terrain:point_count(), target_triangles = path:face_count() },
              output = { moved = r.moved, blended = r.blended }, items = terrain:point_count(), unit = "points" }
end)
terrain = nil

-- ---------------------------------------------------------------------------
-- carve: regional (S.carve) or the whole terrain
-- ---------------------------------------------------------------------------
local sources = { { "terrain", ground }, { "tunnel", { tunnel } } }
local mode = P.carve
if mode == "auto" then mode = S.carve and "regional" or "whole" end
if mode == "regional" and not S.carve then
  S.error "parameter carve=regional: this build has no S.carve (use carve=whole or auto)"
end
if mode ~= "regional" and mode ~= "whole" then
  S.error("parameter carve must be auto, regional or whole, got " .. P.carve)
end

local function carve_regional(g)
  return stage("carve", function()
    local o = { voxel = P.voxel, band = P.band, depth = P.depth,
                subtract = { { mesh = tunnel, smooth = P.tunnel_blend, name = "tunnel" } },
                adaptivity = P.adaptivity }
    if P.carve_margin > 0 then o.margin = P.carve_margin end
    local m, report = S.carve(g, o)
    return m, { input = { points = g:point_count(), triangles = g:face_count() },
                output = { triangles = m:face_count(), points = m:point_count(), voxels = report.voxels },
                items = m:face_count(), unit = "triangles", report = report, margin_m = o.margin or NULL,
                adaptivity = P.adaptivity }
  end, { ref = ref_carve })
end

local function carve_whole(g)
  local solid = stage("extrude", function()
    local s = g:extrude { depth = P.depth }
    return s, { input = { triangles = g:face_count() }, output = { triangles = s:face_count() } }
  end)
  local vol = stage("from_mesh", function()
    local v = S.volume.from_mesh(solid, { voxel = P.voxel, band = P.band })
    return v, { input = { triangles = solid:face_count() }, output = { voxels = v:voxel_count() },
                items = v:voxel_count(), unit = "voxels" }
  end)
  solid = nil
  local tvol = stage("from_mesh_tunnel", function()
    local v = S.volume.from_mesh(tunnel, { voxel = P.voxel, band = P.band })
    return v, { input = { triangles = tunnel:face_count() }, output = { voxels = v:voxel_count() },
                items = v:voxel_count(), unit = "voxels" }
  end, { ref = "none" })
  if P.exact then
    stage("subtract_exact", function()
      local r <close> = vol:subtract(tvol)
      local n = vol:voxel_count() + tvol:voxel_count()
      return { input = { voxels = n }, output = { voxels = r:voxel_count() }, items = n, unit = "voxels" }
    end, { extra = true })
  end
  local carved = stage("subtract_smooth", function()
    local r = vol:subtract(tvol, { smooth = P.tunnel_blend })
    local n = vol:voxel_count() + tvol:voxel_count()
    return r, { input = { voxels = n }, output = { voxels = r:voxel_count() }, items = n, unit = "voxels",
                smooth_m = P.tunnel_blend }
  end, { ref = "none" })
  vol, tvol = nil, nil
  local mesh = stage("to_mesh", function()
    local m = carved:to_mesh {}
    return m, { input = { voxels = carved:voxel_count() }, output = { triangles = m:face_count(), points = m:point_count() },
                items = m:face_count(), unit = "triangles" }
  end)
  carved = nil
  local fused = stage("fuse", function()
    local m, r = mesh:fuse { distance = P.voxel / 2 }
    return m, { input = { triangles = mesh:face_count() }, output = { triangles = m:face_count(), merged = r.merged },
                items = mesh:face_count(), unit = "triangles" }
  end)
  mesh = nil
  return stage("keep_sourced", function()
    local m, r = fused:keep_sourced(sources, { tolerance = 0.75 })
    return m, { input = { triangles = fused:face_count() }, output = { triangles = m:face_count(), deleted = r.deleted },
                items = fused:face_count(), unit = "triangles", counts = r.counts }
  end)
end

local surface = (mode == "regional" and carve_regional or carve_whole)(ground)

-- ---------------------------------------------------------------------------
-- the rest of the chain
-- ---------------------------------------------------------------------------
local even = stage("reduce_35k", function()
  local m, r = surface:reduce { target = P.retopo, measure = false, regularize = 0.01, keep_boundary = false }
  return m, { input = { triangles = r.faces_before }, output = { triangles = r.faces_after }, items = r.faces_before,
              unit = "triangles_in", max_error_m = r.max_error }
end)
surface = nil

local with_uv = stage("uv", function()
  local m = even:project_uvs({ { "terrain", ground, mode = "top" }, { "tunnel", { tunnel }, mode = "shell" } },
                             { scale = 0.25 })
  local relax
  m, relax = m:smooth_uvs { conformal = true, conformal_iterations = 500, iterations = 0 }
  return m, { input = { triangles = even:face_count() }, output = { corners = m:corner_count(), charts = relax.charts },
              items = even:face_count(), unit = "triangles", cg_iterations = relax.cg_iterations }
end, { ref = "none" })
even = nil

local dense = stage("subdivide", function()
  local m = with_uv:subdivide { levels = P.levels, scheme = P.scheme, smooth_uv = true }
  local tris = m:face_count()
  if P.scheme ~= "loop" then tris = 2 * tris end -- quads, as triangles
  return m, { input = { triangles = with_uv:face_count() }, output = { faces = m:face_count(), triangles = tris,
              points = m:point_count() }, items = tris, unit = "triangles_out", scheme = P.scheme }
end)
with_uv = nil

local rock = stage("displace", function()
  local w = P.rock
  local m, d = dense:displace { layers = {
    -- cellular F1 (mostly below 1) at 0.15 cycles/m: 0.7 of the displacement
    { noise = { type = "worley", feature = "f1", frequency = 0.15, seed = P.seed }, amplitude = 0.7 * w },
    -- perlin fBm at 0.4 cycles/m, 4 octaves, [-1, 1] to [0, 1]: 0.3 of it
    { noise = { type = "perlin", frequency = 0.4, fractal = "fbm", octaves = 4, seed = P.seed + 1 },
      amplitude = 0.15 * w, offset = 0.15 * w },
  } }
  return m, { input = { points = dense:point_count() }, output = { points = m:point_count(), moved = d.moved },
              items = dense:point_count(), unit = "points", displacement_m = { d.min, d.max } }
end)
dense = nil

local game = stage("reduce_50k", function()
  local m, r = rock:reduce { target = P.budget, measure = false, regularize = 0.01, keep_boundary = false }
  return m, { input = { triangles = r.faces_before }, output = { triangles = r.faces_after, points = m:point_count() },
              items = r.faces_before, unit = "triangles_in" }
end)
rock = nil

local lit = stage("ao", function()
  local m, r = game:normals():ambient_occlusion { rays = P.ao_rays, distance = P.ao_distance, seed = P.seed }
  return m, { input = { points = game:point_count(), triangles = game:face_count() }, output = { rays = r.rays },
              items = r.rays, unit = "rays", rays_per_point = P.ao_rays }
end)
game = nil

local instances = stage("scatter", function()
  local up = lit:attr("N"):component(2):clamp(0, 1)
  local inst, r = S.scatter(lit, { { name = "scatter", density = P.scatter_density, radius = P.scatter_radius,
                                     mask = up } }, { seed = P.seed })
  local s = r.rules.scatter
  return inst, { input = { triangles = lit:face_count(), candidates = s.candidates },
                 output = { instances = inst:point_count() }, items = s.candidates, unit = "candidates" }
end)

local out = lit
for _, a in ipairs(lit:attributes()) do
  if not ({ P = true, N = true, uv = true, ao = true })[a.name] then out = out:remove(a.name) end
end
local function file_mb(path)
  local f = io.open(path, "rb")
  if not f then return NULL end
  local n = f:seek "end"
  f:close()
  return n / 1048576
end
stage("export_glb", function()
  local path = S.out "canyon.glb"
  S.export.gltf(path, { mesh = out })
  return { input = { triangles = out:face_count() }, output = { mb = file_mb(path) }, items = out:face_count(),
           unit = "triangles" }
end)
stage("export_obj", function()
  local path = S.out "canyon.obj"
  out:remove("ao"):save(path) -- OBJ holds P, N and uv; AO lives in the glb
  return { input = { triangles = out:face_count() }, output = { mb = file_mb(path) }, items = out:face_count(),
           unit = "triangles" }
end)

local wall, cpu = core.now() - wall0, os.clock() - cpu0
local peak = peak_mb()

-- ---------------------------------------------------------------------------
-- JSON
-- ---------------------------------------------------------------------------
local ORDER = { "name", "extra", "wall_s", "cpu_s", "started_s", "input", "output", "throughput", "peak_mb", "rss_mb", "reference" }
local RANK = {}
for i, k in ipairs(ORDER) do RANK[k] = i end
local function json(v)
  local t = type(v)
  if v == NULL or v == nil then return "null" end
  if t == "boolean" then return tostring(v) end
  if t == "number" then
    if v ~= v or v == math.huge or v == -math.huge then return "null" end
    if math.type(v) == "integer" then return tostring(v) end
    if v == math.floor(v) and math.abs(v) < 2 ^ 53 then return string.format("%d", v) end
    if math.abs(v) >= 1e4 then return string.format("%.3f", v) end -- clock readings: milliseconds
    return string.format("%.6g", v)
  end
  if t == "string" then
    return '"' .. v:gsub('[%c"\\]', function(c) return string.format("\\u%04x", c:byte()) end) .. '"'
  end
  if t == "table" then
    if #v > 0 or next(v) == nil then
      local parts = {}
      for i = 1, #v do parts[i] = json(v[i]) end
      return "[" .. table.concat(parts, ", ") .. "]"
    end
    local keys = {}
    for k in pairs(v) do keys[#keys + 1] = tostring(k) end
    table.sort(keys, function(a, b)
      local ra, rb = RANK[a] or 100, RANK[b] or 100
      if ra ~= rb then return ra < rb end
      return a < b
    end)
    local parts = {}
    for i, k in ipairs(keys) do parts[i] = json(k) .. ": " .. json(v[k] == nil and v[tonumber(k)] or v[k]) end
    return "{" .. table.concat(parts, ", ") .. "}"
  end
  return json(tostring(v))
end

local aim = N <= 200 and { wall_s = 5 } or (N >= 1000 and { wall_s = 15, peak_mb = 2048 } or NULL)
if aim ~= NULL then
  aim.met = wall - extra_wall < aim.wall_s and (not aim.peak_mb or peak < aim.peak_mb)
end
local result = {
  bench = "canyon_scene", N = N, carve = mode, threads = S.threads(), cores = cores(),
  stages = stages,
  total = { wall_s = wall - extra_wall, cpu_s = cpu - extra_cpu, wall_s_with_extra = wall, cpu_s_with_extra = cpu,
            peak_mb = peak, reference = ref.total or NULL,
            note = "cold: one process, the pipeline once; extra stages (the exact subtract) are outside wall_s / cpu_s" },
  aim = aim,
  loadavg = { start = load_start, ["end"] = loadavg() },
  reference_other = ref.filled and { filled = ref.filled } or NULL,
}
io.write(json(result), "\n")
