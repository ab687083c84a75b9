-- Regional carving (issue 14; runtime/geo/carve.c, runtime/lua/l_carve.c):
-- S.carve builds a signed distance volume only around the features that need
-- one (tunnels, arches, overhangs) and stitches each region's surface into the
-- ground's own triangles. The volume work itself is the volume ops'
-- (S.volume.from_mesh / from_heightfield, subtract, union, to_mesh), fuse and
-- keep_sourced, run on each region instead of the whole level.
local R = require "strata.registry"
local core = require "strata.core"

local function carve_error(fmt, ...) core.error("S.carve: " .. string.format(fmt, ...)) end

-- the volume ops, through the registry (they are installed after this file loads)
local S = { volume = setmetatable({}, { __index = function(_, name)
  local found = R.find("S.volume." .. name)
  return found[1] and found[1].fn
end }) }

local NAME_PATTERN = "^[%w_%-%.]+$"

local feature_op = R.op {
  kind = "S", name = "carve_feature",
  summary = "Checks one feature of `S.carve` (a solid to subtract or add) and returns it with its defaults; S.carve takes plain tables and bare meshes too.",
  doc = [[`mesh` is the feature's closed solid (a swept tube with caps, an arch). Its
faces in the result get the source `name`. `smooth` blends it with the ground
(a rounded rim on subtract, a fillet on add; default: S.carve's `smooth`).
`noise` is `Volume:noise`'s options, applied to the feature's own volume before
the CSG: rough tunnel walls or a rocky arch, confined to the feature's region.

`floor` (subtract only) makes the tunnel walkable: a path's surface that runs
through the tunnel. The subtraction stops at it: the tunnel's solid is
intersected with the space above the floor (the floor extruded upward past
the tunnel's top), with its own blend `floor_blend`, so the carved tunnel's
bottom is the path's surface itself, flat and clean, and its faces belong to
the source `floor_name`. The floor should be at least as wide as the tunnel
and run its whole length; only its part within the tunnel's bounds is used.]],
  options = {
    { "mesh", "Mesh", required = true, doc = "the feature's closed solid" },
    { "name", "string", pattern = NAME_PATTERN, pattern_doc = "letters, digits, _ - .", doc = "the source of its faces (default: `subtract` or `add`)" },
    { "smooth", "number", min = 0, unit = "m", doc = "blend radius with the ground (default: S.carve's smooth)" },
    { "fill", "string", "closed", choices = { "closed", "winding" }, doc = "how the solid's inside is found (S.volume.from_mesh)" },
    { "noise", "table", doc = "Volume:noise options {amplitude, frequency, octaves, lacunarity, gain, seed} on the feature's own volume" },
    { "floor", "Mesh", doc = "subtract only: a path surface the tunnel keeps as its floor" },
    { "floor_blend", "number", 0.25, min = 0, unit = "m", doc = "the blend where the floor meets the tunnel's walls" },
    { "floor_name", "string", pattern = NAME_PATTERN, pattern_doc = "letters, digits, _ - .", doc = "the source of the floor's faces (default: the ground's, `terrain`)" },
  },
  returns = { { "table", "the feature, checked, with its defaults" } },
  example = 'local tunnel = S.carve_feature { mesh = tube, name = "tunnel", smooth = 1, floor = track }',
  lua = function(o) return o end,
}

-- a feature as given (a Mesh or a table) -> the checked table
local function feature(list_name, i, f, o)
  local label = "S.carve: " .. list_name .. " " .. i
  if core.typeof(f) == "Mesh" then f = { mesh = f } end
  if type(f) ~= "table" or core.typeof(f) then carve_error("%s must be a strata.Mesh or a feature table", list_name .. " " .. i) end
  local x = R.parse(setmetatable({ display = label }, { __index = feature_op }), f)
  x.op = list_name
  x.name = x.name or list_name
  if x.smooth == nil then x.smooth = o.smooth end
  if x.floor and list_name ~= "subtract" then carve_error("%s: 'floor' applies to subtracted features only", list_name .. " " .. i) end
  if x.mesh:face_count() == 0 then carve_error("%s: the feature's mesh has no faces", list_name .. " " .. i) end
  x.floor_name = x.floor_name or o.terrain
  x.amp = 0
  if x.noise then
    local a = x.noise.amplitude
    if type(a) ~= "number" or a ~= a or math.abs(a) == math.huge then
      carve_error("%s: noise needs a finite 'amplitude' in metres", list_name .. " " .. i)
    end
    x.amp = math.abs(a)
  end
  return x
end

-- the feature's own volume: its solid, its noise, and above its floor
local function feature_volume(f, o)
  local v = S.volume.from_mesh(f.mesh, { voxel = o.voxel, band = o.band, fill = f.fill })
  if f.noise then v = v:noise(f.noise) end
  if f.floor then
    local lo, hi = f.mesh:bounds()
    local pad = o.voxel * (o.band + 2) + f.floor_blend
    local floor = f.floor:crop { min = { lo[1] - pad, lo[3] - pad }, max = { hi[1] + pad, hi[3] + pad } }
    if floor:face_count() == 0 then carve_error("feature '%s': its floor does not reach under the tunnel", f.name) end
    local _, fhi = floor:bounds()
    local slab = floor:extrude { direction = "up", depth = math.max(hi[2] - fhi[2], 0) + pad + f.amp }
    v = v:intersect(S.volume.from_mesh(slab, { voxel = o.voxel, band = o.band }), { smooth = f.floor_blend })
  end
  return v
end

-- the sources keep_sourced sorts faces into, the same list in every region:
-- the ground's first (source 1), then each feature name in order of first use
local function sources_of(features, o, terrain_meshes)
  local list, at = { { o.terrain, terrain_meshes } }, { [o.terrain] = 1 }
  for _, f in ipairs(features) do
    for _, pair in ipairs { { f.name, f.mesh }, f.floor and { f.floor_name, f.floor } or false } do
      if pair then
        local k = at[pair[1]]
        if not k then
          list[#list + 1] = { pair[1], {} }
          k = #list
          at[pair[1]] = k
        end
        if k ~= 1 then table.insert(list[k][2], pair[2]) end
      end
    end
  end
  -- floors named after the ground are part of its source
  for _, f in ipairs(features) do
    if f.floor and f.floor_name == o.terrain then table.insert(terrain_meshes, f.floor) end
  end
  return list
end

-- seconds per step, summed over the regions, into report.seconds
local function timed(report, name, fn, ...)
  local t0 = core.now()
  local a, b = fn(...)
  report.seconds[name] = (report.seconds[name] or 0) + (core.now() - t0)
  return a, b
end

-- meshes one volume the way the whole-terrain path does; with adaptivity, every
-- voxel near the features (their blend, noise and two voxels) is still meshed
local function finish(v, sources, o, report, detail)
  local mo = { adaptivity = o.adaptivity }
  if o.adaptivity > 0 and detail and #detail.volumes > 0 then
    mo.detail, mo.detail_distance = detail.volumes, detail.reach
  end
  local m = timed(report, "to_mesh", v.to_mesh, v, mo)
  if o.fuse then m = timed(report, "fuse", m.fuse, m, { distance = o.voxel / 2 }) end
  return (timed(report, "keep_sourced", m.keep_sourced, m, sources, { tolerance = o.tolerance }))
end

-- returns the carved volume and the features' volumes with how far their
-- influence reaches from their surfaces (for finish's detail)
local function csg(v, features, o, report)
  -- every subtraction, then every addition, each in the order given
  local detail = { volumes = {}, reach = 0 }
  for _, step in ipairs { { "subtract", v.subtract }, { "add", v.union } } do
    for _, f in ipairs(features) do
      if f.op == step[1] then
        local fv = timed(report, "features", feature_volume, f, o)
        v = timed(report, "csg", step[2], v, fv, { smooth = f.smooth })
        if o.adaptivity > 0 then
          detail.volumes[#detail.volumes + 1] = fv
          detail.reach = math.max(detail.reach, f.smooth + f.amp + 2 * o.voxel)
        end
      end
    end
  end
  return v, detail
end

-- the first index i with L[i] >= v (#L + 1 when none), L increasing
local function lower_bound(L, v)
  local lo, hi = 1, #L + 1
  while lo < hi do
    local mid = (lo + hi) // 2
    if L[mid] < v then lo = mid + 1 else hi = mid end
  end
  return lo
end

-- today's path: the whole ground extruded, voxelised, carved, meshed
local function whole(ground, features, o, report, use_heightfield)
  local t0 = core.now()
  local v
  if use_heightfield then
    v = S.volume.from_heightfield(ground, { voxel = o.voxel, band = o.band, depth = o.depth })
  else
    v = S.volume.from_mesh(ground:extrude { depth = o.depth }, { voxel = o.voxel, band = o.band })
  end
  report.seconds.ground = core.now() - t0
  report.voxels = v:voxel_count()
  local detail
  v, detail = csg(v, features, o, report)
  local terrain = { ground }
  local m = finish(v, sources_of(features, o, terrain), o, report, detail)
  report.faces = m:face_count()
  return m
end

R.op {
  kind = "S", name = "carve",
  summary = "Carves tunnels and adds arches to a ground with signed distance volumes only where the features are, stitched into the ground's own triangles.",
  doc = [[The report's volume stage (3.2 to 3.4) without voxelising the whole level.
Each feature's region is its bounds grown by its blend (`smooth`), the band,
its noise amplitude and `margin`; regions that overlap merge, and each is
widened to the ground's own grid lines. Inside a region the ground's
triangles (with a skirt past the level's border) become a solid `depth`
metres deep; its volume is carved by the region's features in order (every
`subtract`, then every `add`), meshed, fused at half a voxel and sorted into
sources by `keep_sourced` (tolerance 1.5 voxels), exactly as the whole-terrain
path does. The region's surface is clipped exactly to the region's rectangle
and stitched into the ground, which keeps every triangle outside the regions
bit for bit: the seam points are shared by both sides (no crack, no T-joint),
the result is one manifold surface whose only open edges are the ground's
border, and faces carry `source` and `group:<name>`: the ground's faces are
`terrain` (option `terrain`), a feature's its `name`. Point attributes other
than `P` and the normals `N` (area-weighted, as after `Volume:to_mesh`) are
not kept.

`mode = "auto"` carves by regions unless they cover more than `coverage` of
the ground's area or the ground is not a grid (S.grid, moved only in Y by
noise and S.stamp); then it takes the whole-terrain path, whose result is
exactly today's `extrude`, `from_mesh`, CSG, `to_mesh`, `fuse` and
`keep_sourced`. `"regional"` and `"whole"` force one. `sdf` chooses how a
region's ground becomes a volume: `"heightfield"` (straight from the grid's
heights, `S.volume.from_heightfield`) or `"mesh"` (`S.volume.from_mesh` of the
extruded patch); `"auto"` is the heightfield in regions and the mesh for the
whole path (today's result). A feature entirely off the ground is meshed on
its own and added (subtracting it changes nothing, and the report says so).

Features are `S.carve_feature` tables or bare meshes; a subtracted one may
have a `floor`: the tunnel keeps that path surface as its floor. The result
does not depend on the thread count.]],
  args = { { "ground", "Mesh", doc = "the (stamped) ground surface: a grid of heights" } },
  options = {
    { "voxel", "number", required = true, gt = 0, unit = "m", doc = "the volumes' voxel size" },
    { "band", "number", 3, min = 1, max = 100, unit = "voxels", doc = "the narrow band's half-width" },
    { "subtract", "list", {}, doc = "features to carve out (tunnels): meshes or S.carve_feature tables" },
    { "add", "list", {}, doc = "features to add (arches): meshes or S.carve_feature tables" },
    { "smooth", "number", 0, min = 0, unit = "m", doc = "the default blend radius of a feature with the ground" },
    { "depth", "number", 20, gt = 0, unit = "m", doc = "the solid reaches this far below the lowest ground and feature point" },
    { "margin", "number", 2, min = 0, unit = "m", doc = "extra ground around each feature's region" },
    { "mode", "string", "auto", choices = { "auto", "regional", "whole" }, doc = "regions, the whole ground, or regions unless they cover more than `coverage`" },
    { "coverage", "number", 0.5, gt = 0, max = 1, doc = "mode auto: the share of the ground's area above which the whole-terrain path is taken" },
    { "sdf", "string", "auto", choices = { "auto", "heightfield", "mesh" }, doc = "how the ground becomes a volume: from its heights or from its extruded triangles" },
    { "adaptivity", "number", 0, min = 0, max = 1, doc = "Volume:to_mesh's adaptivity away from the features: 0 meshes every voxel; more merges flat ground into larger polygons (fewer triangles, a little less fidelity); within the features' blend, noise and two voxels every voxel is meshed" },
    { "fuse", "boolean", true, doc = "fuse the meshed surface at half a voxel (as after Volume:to_mesh)" },
    { "tolerance", "number", gt = 0, unit = "m", doc = "keep_sourced's tolerance (default 1.5 voxels)" },
    { "terrain", "string", "terrain", pattern = NAME_PATTERN, pattern_doc = "letters, digits, _ - .", doc = "the source name of the ground's faces" },
  },
  returns = {
    { "Mesh", "the carved surface" },
    { "table", "report {mode, reason, coverage, voxels, faces, seconds = {ground, features, csg, to_mesh, fuse, keep_sourced, stitch}, regions = {{min = {x, z}, max = {x, z}, features, voxels, faces, removed_faces, region_faces, seam_points, merged_points, split_faces, max_seam_dy}}, off_ground}" },
  },
  example = 'local surface = S.carve(ground, { voxel = 0.5, subtract = { { mesh = tunnel, name = "tunnel", smooth = 1 } }, add = { { mesh = arch, name = "arch", smooth = 2 } } })',
  lua = function(ground, o)
      o.tolerance = o.tolerance or 1.5 * o.voxel
    local features = {}
    for _, list_name in ipairs { "subtract", "add" } do
      for i, f in ipairs(o[list_name]) do features[#features + 1] = feature(list_name, i, f, o) end
    end
    local report = { regions = {}, off_ground = {}, voxels = 0, seconds = {} }
    local have_hf = S.volume.from_heightfield ~= nil
    if #features == 0 then carve_error("give at least one feature in 'subtract' or 'add'") end
    local grid, X, Z = core._carve_grid(ground)
    local mode = o.mode
    if not grid then
      if mode == "regional" then carve_error("regional carving needs a grid ground: %s", (X:gsub("^carve: ", ""))) end
      report.reason = (X:gsub("^carve: ", ""))
      mode = "whole"
    end
    if mode == "whole" then
      report.mode = "whole"
      return whole(ground, features, o, report, o.sdf == "heightfield" and have_hf), report
    end
    local gx0, gx1, gz0, gz1 = X[1], X[#X], Z[1], Z[#Z]
    -- each feature's rectangle on the ground's lines
    local rects = {}
    for _, f in ipairs(features) do
      local lo, hi = f.mesh:bounds()
      local pad = f.smooth + o.band * o.voxel + f.amp + o.margin + 2 * o.voxel
      local r = { x0 = lo[1] - pad, z0 = lo[3] - pad, x1 = hi[1] + pad, z1 = hi[3] + pad, features = { f } }
      if r.x1 <= gx0 or r.x0 >= gx1 or r.z1 <= gz0 or r.z0 >= gz1 then
        report.off_ground[#report.off_ground + 1] = f
      else
        rects[#rects + 1] = r
      end
    end
    local function snap(r)
      local i0 = math.max(lower_bound(X, r.x0 + 0) - 1, 1)
      if X[i0 + 1] and X[i0 + 1] <= r.x0 then i0 = i0 + 1 end
      local i1 = math.min(lower_bound(X, r.x1), #X)
      local k0 = math.max(lower_bound(Z, r.z0) - 1, 1)
      if Z[k0 + 1] and Z[k0 + 1] <= r.z0 then k0 = k0 + 1 end
      local k1 = math.min(lower_bound(Z, r.z1), #Z)
      r.i0, r.i1, r.k0, r.k1 = i0, i1, k0, k1
    end
    -- merge rectangles that overlap or touch once on the lines, until none do
    local merged = true
    while merged do
      merged = false
      for _, r in ipairs(rects) do snap(r) end
      for a = 1, #rects do
        for b = a + 1, #rects do
          local p, q = rects[a], rects[b]
          if p.i0 <= q.i1 and q.i0 <= p.i1 and p.k0 <= q.k1 and q.k0 <= p.k1 then
            p.x0, p.z0 = math.min(p.x0, q.x0), math.min(p.z0, q.z0)
            p.x1, p.z1 = math.max(p.x1, q.x1), math.max(p.z1, q.z1)
            for _, f in ipairs(q.features) do p.features[#p.features + 1] = f end
            table.remove(rects, b)
            merged = true
            break
          end
        end
        if merged then break end
      end
    end
    local area = 0
    for _, r in ipairs(rects) do area = area + (X[r.i1] - X[r.i0]) * (Z[r.k1] - Z[r.k0]) end
    report.coverage = area / ((gx1 - gx0) * (gz1 - gz0))
    if mode == "auto" and report.coverage > o.coverage then
      report.mode = "whole"
      report.reason = string.format("the regions cover %.0f%% of the ground (more than coverage = %g)", 100 * report.coverage, o.coverage)
      return whole(ground, features, o, report, o.sdf == "heightfield" and have_hf), report
    end
    report.mode = "regional"
    local use_hf = o.sdf ~= "mesh" and have_hf
    -- regions in a fixed order (by their corner), whatever the features' order
    table.sort(rects, function(p, q) if p.k0 ~= q.k0 then return p.k0 < q.k0 end return p.i0 < q.i0 end)
    local out = ground
    local min_cell = math.huge
    for i = 2, #X do min_cell = math.min(min_cell, X[i] - X[i - 1]) end
    for k = 2, #Z do min_cell = math.min(min_cell, Z[k] - Z[k - 1]) end
    local snap_m = 0.25 * math.min(o.voxel, min_cell)
    for _, r in ipairs(rects) do
      -- the patch reaches past the rectangle so its walls and rim stay outside
      local reach = (o.band + 3) * o.voxel
      local ex = math.max(1, math.ceil(reach / min_cell))
      local patch = core._carve_patch(grid, ground, r.i0 - 1 - ex, r.i1 - 1 + ex, r.k0 - 1 - ex, r.k1 - 1 + ex)
      local plo = patch:bounds()
      local low = plo[2]
      for _, f in ipairs(r.features) do
        local flo = f.mesh:bounds()
        low = math.min(low, flo[2] - f.amp)
      end
      local t0 = core.now()
      local v
      if use_hf then
        v = S.volume.from_heightfield(patch, { voxel = o.voxel, band = o.band, bottom = low - o.depth })
      else
        v = S.volume.from_mesh(patch:extrude { depth = plo[2] - (low - o.depth) }, { voxel = o.voxel, band = o.band })
      end
      report.seconds.ground = (report.seconds.ground or 0) + (core.now() - t0)
      local voxels = v:voxel_count()
      local detail
      v, detail = csg(v, r.features, o, report)
      local terrain = { patch }
      local m = finish(v, sources_of(features, o, terrain), o, report, detail)
      local rect = { X[r.i0], Z[r.k0], X[r.i1], Z[r.k1] }
      local stitch = { r.i0 > 1, r.i1 < #X, r.k0 > 1, r.k1 < #Z }
      local rep
      out, rep = timed(report, "stitch", core._carve_stitch, out, m, { rect = rect, stitch = stitch, snap = snap_m, terrain = o.terrain })
      local names = {}
      for _, f in ipairs(r.features) do names[#names + 1] = f.name end
      rep.min, rep.max, rep.features, rep.voxels, rep.faces = { rect[1], rect[2] }, { rect[3], rect[4] }, names, voxels,
        m:face_count()
      report.regions[#report.regions + 1] = rep
      report.voxels = report.voxels + voxels
    end
    -- features off the ground: an added one is meshed on its own and joined (nothing to stitch)
    for _, f in ipairs(report.off_ground) do
      if f.op == "add" then
        local m = finish(feature_volume(f, o), sources_of(features, o, { ground }), o, report)
        local lo, hi = m:bounds()
        out = core._carve_stitch(out, m, { rect = { lo[1] - 1, lo[3] - 1, hi[1] + 1, hi[3] + 1 }, stitch = { false, false, false, false },
                                           snap = 0, terrain = o.terrain })
      else
        core.warn(string.format("S.carve: subtracted feature '%s' lies off the ground: it changes nothing", f.name))
      end
    end
    report.faces = out:face_count()
    return out, report
  end,
}
