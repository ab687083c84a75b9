-- The noise library and layered displacement (runtime/lua/l_noise.c,
-- docs/noise.md). A noise spec is plain data, so its fields are declared here
-- as data (SPEC below: type, default, range and doc of each), checked here by
-- the registry's own checkers and in its wording, and handed to C as a chain
-- of flat, complete tables: chain[1] the spec, chain[2] its warp noise, ...
-- (every field present, strings for the enums). The C side never defaults or
-- re-checks a field; strata_noise_spec_check stays the core's last word.
local R = require "strata.registry"
local core = require "strata.core"

local MAX_WARP_DEPTH = 4   -- STRATA_NOISE_MAX_WARP_DEPTH (runtime/geo/noise.h)
local MAX_OCTAVES = 16     -- STRATA_NOISE_MAX_OCTAVES
local MAX_LAYERS = 64      -- l_noise.c's MAX_LAYERS

local TYPES = { "perlin", "simplex", "worley", "veins" }

-- The fields of a noise spec, in the order help lists them. `only` names the
-- types that read the field: giving it to another type is an error rather
-- than silently ignored. `fractal` marks the fields that switch fBm on.
local SPEC = {
  { "type", "string", required = true, choices = TYPES,
    doc = "perlin (gradient noise, [-1, 1]), simplex ([-1, 1]), worley (cellular distances, from 0) or veins (cracks, [0, 1])" },
  { "frequency", "vec3", 1, min = 0, unit = "1/m",
    doc = "cells (cycles) per metre, or {fx, fy, fz} per axis; 0 makes the noise constant along that axis (flat layers: {0, 1.2, 0})" },
  { "offset", "vec3", 0, doc = "noise-space shift: q = P * frequency + offset" },
  { "seed", "integer", 0, doc = "any whole number; each seed is a different noise" },
  { "feature", "string", "f1", choices = { "f1", "f2", "f2-f1" }, only = { worley = true },
    doc = "worley: distance to the nearest feature point (f1), the second nearest (f2), or their difference (f2-f1: 0 on the cell borders, cracks)" },
  { "metric", "string", "euclidean", choices = { "euclidean", "manhattan", "chebyshev" }, only = { worley = true, veins = true },
    doc = "worley, veins: cell distance (manhattan: diamond cells; chebyshev: boxy cells)" },
  { "jitter", "number", 1, min = 0, max = 1, only = { worley = true, veins = true },
    doc = "worley, veins: 0 puts the feature points on a regular lattice, 1 anywhere in their cell" },
  { "base", "string", "cellular", choices = { "cellular", "gradient" }, only = { veins = true },
    doc = "veins: cracks along Worley cell borders (cellular) or along the zero set of perlin noise (gradient)" },
  { "width", "number", 0.1, gt = 0, max = 1, only = { veins = true },
    doc = "veins: half width of a crack, in cells of F2 - F1 (cellular) or perlin units (gradient)" },
  { "fractal", "string", "none", choices = { "none", "fbm", "turbulence" },
    doc = "none; fbm (octaves summed, the base noise's range kept); turbulence (octaves folded about the middle of the range: [0, 1], creased valleys). Default fbm when octaves, lacunarity or gain is given" },
  { "octaves", "integer", 5, min = 1, max = MAX_OCTAVES, fractal = true, doc = "fractal: how many octaves are summed" },
  { "lacunarity", "number", 2, gt = 0, max = 16, fractal = true, doc = "fractal: frequency factor from one octave to the next" },
  { "gain", "number", 0.5, gt = 0, max = 16, fractal = true, doc = "fractal: weight factor from one octave to the next" },
  { "warp", "table", doc = "domain warp {noise = spec, amplitude = m}: the position moves by up to `amplitude` metres per axis before sampling (below)" },
}
local WARP = {
  { "noise", "noise", required = true, doc = "the warping noise spec (its seeds seed, seed + 1, seed + 2 give the three axes)" },
  { "amplitude", "vec3", 1, min = 0, unit = "m", doc = "the largest move per axis, or {ax, ay, az}; an axis with 0 is not sampled" },
}
local LAYER = {
  { "noise", "noise", required = true, doc = "the layer's noise spec" },
  { "amplitude", "number", 1, unit = "m", doc = "metres per unit of noise (negative flips the layer, like invert); 0 moves nothing" },
  { "invert", "boolean", false, doc = "use -n: ridged rock pushed in, cracks cut in" },
  { "offset", "number", 0, unit = "m", doc = "metres added to this layer's displacement" },
}

-- field declarations in the registry's form, so the registry's checkers read them
local function fields(list)
  local out, by = {}, {}
  for i, f in ipairs(list) do
    local o = {}
    for k, v in pairs(f) do o[k] = v end
    o.name, o.type, o.default = f[1], f[2], f[3]
    o[1], o[2], o[3] = nil, nil, nil
    out[i], by[o.name] = o, o
  end
  return out, by
end
local SPEC_F, SPEC_BY = fields(SPEC)
local WARP_F, WARP_BY = fields(WARP)
local LAYER_F, LAYER_BY = fields(LAYER)

local function names_of(list)
  local n = {}
  for i, f in ipairs(list) do n[i] = f.name end
  table.sort(n)
  return n
end

local function show(v)
  local t = type(v)
  if t == "number" then
    if v ~= v then return "NaN" end
    return math.type(v) == "integer" and tostring(v) or string.format("%.14g", v)
  end
  if t == "string" then return string.format("%q", v) end
  if t == "userdata" then return core.typeof(v) and ("a strata." .. core.typeof(v)) or "a userdata" end
  if t == "table" then return "a table" end
  return tostring(v)
end

-- "where: " before a message, when there is a where
local function at(where, msg) return where == "" and msg or (where .. ": " .. msg) end

-- A plain copy of a table's keys (pairs honours a parameter view's __pairs; a
-- view's __index raises on absent keys, so nothing below reads the view itself).
local function plain(t)
  local c = {}
  for k, v in pairs(t) do c[k] = v end
  return c
end

-- The registry's wording for a value that failed its checker (registry.lua's
-- check_value): "option 'x' must be ..., got v".
local function describe(f, v, why)
  if why:sub(1, 1) == "[" then return string.format("option '%s'%s", f.name, why) end
  if not why:find(", got ", 1, true) and (type(v) ~= "table" or not f.type:match("^vec")) then
    why = why .. ", got " .. show(v)
  end
  return string.format("option '%s' %s", f.name, why)
end

-- Checks the table t (already a plain copy) against the field list: unknown
-- keys list the known ones, values go through the registry's checkers. Returns
-- the table with defaults filled, or nil, why. A field of type "noise" is only
-- checked to be a table here: the caller checks it with its own place.
local function check_fields(list, by, t, where)
  local unknown = {}
  for k in pairs(t) do
    if type(k) ~= "string" then unknown[#unknown + 1] = "[" .. tostring(k) .. "]"
    elseif not by[k] then unknown[#unknown + 1] = k end
  end
  if #unknown > 0 then
    table.sort(unknown)
    local names = names_of(list)
    local hint = R.suggest(unknown[1], names)
    return nil, at(where, string.format("unknown option '%s'%s (known: %s)", unknown[1],
      hint and (" (did you mean '" .. hint .. "'?)") or "", table.concat(names, ", ")))
  end
  local out = {}
  for _, f in ipairs(list) do
    local v = t[f.name]
    if v == nil then
      if f.required then return nil, at(where, string.format("option '%s' is required (%s)", f.name, f.doc)) end
      if f.default ~= nil then v = R.types[f.type](f, f.default) end
    else
      local r, why = R.types[f.type](f, v)
      if r == nil then return nil, at(where, describe(f, v, why)) end
      v = r
    end
    out[f.name] = v
  end
  return out
end

-- A spec (a table or a parameter view) -> the chain of flat specs, or nil, why.
-- where: the spec's place in messages ("spec", "spec.warp.noise",
-- "[2].noise", ...).
local function check_spec(v, where, depth)
  if type(v) ~= "table" or core.typeof(v) then
    return nil, at(where, "must be a noise spec {type = \"perlin\" | \"simplex\" | \"worley\" | \"veins\", ...}, got " .. show(v))
  end
  local t = plain(v)
  local s, why = check_fields(SPEC_F, SPEC_BY, t, where)
  if not s then return nil, why end
  -- fields the type does not read: an error rather than silently ignored
  for _, f in ipairs(SPEC_F) do
    if f.only and t[f.name] ~= nil and not f.only[s.type] then
      local who = {}
      for _, ty in ipairs(TYPES) do if f.only[ty] then who[#who + 1] = "'" .. ty .. "'" end end
      return nil, at(where, string.format("option '%s' applies to type%s %s only (this is '%s')", f.name,
        #who > 1 and "s" or "", table.concat(who, " and "), s.type))
    end
  end
  local fractal_given = false
  for _, f in ipairs(SPEC_F) do if f.fractal and t[f.name] ~= nil then fractal_given = true end end
  if t.fractal == nil and fractal_given then s.fractal = "fbm" end
  if s.fractal == "none" and fractal_given then
    return nil, at(where, "options 'octaves', 'lacunarity' and 'gain' need fractal = 'fbm' or 'turbulence' (fractal is 'none')")
  end
  local chain = { s }
  if s.warp ~= nil then
    local ww = where .. ".warp"
    if depth >= MAX_WARP_DEPTH then return nil, at(ww, string.format("warps nest more than %d deep", MAX_WARP_DEPTH)) end
    local w, wwhy = check_fields(WARP_F, WARP_BY, plain(s.warp), ww)
    if not w then return nil, wwhy end
    local sub, swhy = check_spec(w.noise, ww .. ".noise", depth + 1)
    if not sub then return nil, swhy end
    s.warp_amplitude = w.amplitude
    for i, c in ipairs(sub) do chain[1 + i] = c end
  end
  s.warp = nil
  return chain
end

-- Checks a spec argument of an S.noise function: the chain, or the error.
local function spec_arg(display, v)
  local chain, why = check_spec(v, "spec", 0)
  if not chain then core.error(display .. ": " .. why) end
  return chain
end

-- the value types this family adds (registry.lua: R.types). "noise" checks
-- that a spec is a table; its fields are checked by the op (check_spec), which
-- names where in the spec a field is wrong.
R.types.noise = function(_, v)
  if type(v) ~= "table" or core.typeof(v) then return nil, "must be a noise spec (a table {type = ..., ...})" end
  return v
end
R.type_doc.noise = "noise spec"
R.lua_type.noise = "table"

-- a list of 1..64 {noise = spec, amplitude, invert, offset} -> plain layers,
-- each noise a chain; messages start with the layer: "[2].noise: ..."
R.types.noise_layers = function(_, v)
  if type(v) ~= "table" or core.typeof(v) then return nil, "must be a list of layers {noise = spec, amplitude = m}" end
  local n = #v
  if n < 1 or n > MAX_LAYERS then return nil, string.format("must list 1 to %d layers, got %d", MAX_LAYERS, n) end
  local out = {}
  for i = 1, n do
    local l, where = v[i], "[" .. i .. "]"
    if type(l) ~= "table" or core.typeof(l) then
      return nil, string.format("%s must be a table {noise = spec, amplitude = m}, got %s", where, show(l))
    end
    local r, why = check_fields(LAYER_F, LAYER_BY, plain(l), where)
    if not r then return nil, why end
    local chain, cwhy = check_spec(r.noise, where .. ".noise", 0)
    if not chain then return nil, cwhy end
    r.noise = chain
    out[i] = r
  end
  return out
end
R.type_doc.noise_layers = "{{noise = spec, amplitude = m, invert = false, offset = 0}...}"
R.lua_type.noise_layers = "table[]"

-- "N" (the point normals) or a direction {x, y, z}, not the zero vector
R.types.displace_along = function(_, v)
  if v == "N" then return "N" end
  if type(v) == "table" and not core.typeof(v) then
    local d, why = R.types.vec3({ no_scalar = true }, v)
    if not d then
      if why:sub(1, 1) == "[" then return nil, why end
      return nil, string.format('must be "N" or a direction {x, y, z}, got a list of %d values', #v)
    end
    if d[1] == 0 and d[2] == 0 and d[3] == 0 then return nil, "must not be the zero vector, got {0, 0, 0}" end
    return d
  end
  return nil, 'must be "N" or a direction {x, y, z}'
end
R.type_doc.displace_along = '"N"|{x, y, z}'
R.lua_type.displace_along = "string|number[]"

-- one float per point: an Array or the name of a point attribute

-- where to sample: a geometry (its P) or a vec3 Array as they are; a list of
-- {x, y, z} flattened to {x1, y1, z1, x2, ...} (the C side reads 3n numbers)
R.types.positions = function(_, v)
  local k = core.typeof(v)
  if k == "Mesh" or k == "Points" or k == "Curve" or k == "Array" then return v end
  if type(v) ~= "table" or k then return nil, "must be a geometry, a vec3 Array or a list of {x, y, z}" end
  local pts, why = R.types.points({}, v)
  if not pts then
    local i, rest = why:match("^point (%d+) (.*)$")
    return nil, i and ("[" .. i .. "] " .. rest) or why
  end
  local flat = {}
  for i, p in ipairs(pts) do flat[3 * i - 2], flat[3 * i - 1], flat[3 * i] = p[1], p[2], p[3] end
  return flat
end
R.type_doc.positions = "Geometry|Array|{{x, y, z}...}"
R.lua_type.positions = "strata.Geometry|strata.Array|number[][]"

-- ---------------------------------------------------------------------------
-- the reference text of a spec, made from the data above
-- ---------------------------------------------------------------------------
-- one paragraph per field (a loose markdown list: `strata help` reflows
-- paragraphs, so a table would not survive it)
local function field_table(list)
  local rows = {}
  for _, f in ipairs(list) do
    local meta = { R.type_doc[f.type] or f.type }
    local d = f.default
    if f.required then meta[#meta + 1] = "required"
    elseif type(d) == "string" then meta[#meta + 1] = 'default "' .. d .. '"'
    elseif type(d) ~= "nil" then meta[#meta + 1] = "default " .. tostring(d)
    end
    if f.choices then meta[#meta + 1] = "one of " .. table.concat(f.choices, ", ")
    elseif R.range_text(f) ~= "" then meta[#meta + 1] = R.range_text(f) end
    if f.unit then meta[#meta + 1] = f.unit end
    rows[#rows + 1] = string.format("- `%s` (%s): %s", f.name, table.concat(meta, "; "), f.doc)
  end
  return table.concat(rows, "\n\n")
end

local SPEC_DOC = [[A noise spec is a table (a parameter view from `S.params` works too):

]] .. field_table(SPEC_F) .. [[


`warp = {noise = w, amplitude = a}` (a domain warp, "perturbed" noise) moves the
position before sampling: `P' = P + a * (w1(P), w2(P), w3(P))`, the three
components being `w` with seeds `seed`, `seed + 1`, `seed + 2`, each remapped from
w's range to [-1, 1]. Warps nest up to ]] .. MAX_WARP_DEPTH .. [[ deep; the range of a warped noise is
that of the noise itself.

]] .. field_table(WARP_F) .. [[


Unknown fields list the known ones; a field the type does not read (`feature`
on perlin, say) is an error. Ranges: perlin and simplex [-1, 1]; worley from 0
to √3 (f1, euclidean; f2 and f2-f1 √4.25; manhattan 3 and 3.5; chebyshev 1 and
1.5), typically much less (f1 mostly below 1: remap with `a:remap(0, 1)`);
veins [0, 1]; turbulence [0, 1]. Every noise is a pure function of the seed and
the world position: the same bits for any thread count (docs/noise.md).]]

R.op {
  kind = "S.noise", name = "sample",
  summary = "Samples a noise spec at many points: a strata.Array with one float per point.",
  doc = SPEC_DOC .. [[


`points` is any geometry (its `P`), a vec3 `strata.Array` or a list of `{x, y, z}`.
Every value lies in `S.noise.range(spec)`.]],
  args = {
    { "spec", "noise", doc = "the noise spec (fields below)" },
    { "points", "positions", doc = "where to sample: a geometry, a vec3 Array or a list of {x, y, z}" },
  },
  returns = { { "Array", "one float per point" } },
  example = 'local n = S.noise.sample({ type = "worley", feature = "f2-f1", frequency = 0.2 }, mesh)',
  lua = function(spec, points) return core._noise_sample(spec_arg("S.noise.sample", spec), points) end,
}

R.op {
  kind = "S.noise", name = "value",
  summary = "One value of a noise spec at (x, y, z), equal to what S.noise.sample gives there.",
  doc = "The spec's fields are those of `S.noise.sample`. Coordinates are taken as 32-bit floats, as geometry positions are.",
  args = {
    { "spec", "noise", doc = "the noise spec (see S.noise.sample)" },
    { "x", "number", unit = "m", doc = "x" },
    { "y", "number", unit = "m", doc = "y" },
    { "z", "number", unit = "m", doc = "z" },
  },
  returns = { { "number", "the noise value" } },
  example = 'local h = S.noise.value({ type = "perlin", frequency = 0.1 }, 3, 0, 5)',
  lua = function(spec, x, y, z) return core._noise_value(spec_arg("S.noise.value", spec), x, y, z) end,
}

R.op {
  kind = "S.noise", name = "range",
  summary = "The documented output range of a noise spec: every value it gives lies in [lo, hi].",
  doc = [[Perlin and simplex [-1, 1]; worley [0, max] with max from its feature and
metric (f1 euclidean √3, f2 and f2-f1 √4.25; manhattan 3 and 3.5; chebyshev 1
and 1.5); veins [0, 1]; turbulence [0, 1]; fbm keeps the base range and a warp
keeps the noise's own. Handy for `a:remap(lo, hi)`.]],
  args = { { "spec", "noise", doc = "the noise spec (see S.noise.sample)" } },
  returns = { { "number", "lo" }, { "number", "hi" } },
  example = 'local lo, hi = S.noise.range { type = "worley", feature = "f2-f1" }',
  lua = function(spec) return core._noise_range(spec_arg("S.noise.range", spec)) end,
}

R.op {
  kind = "Geometry", name = "displace",
  summary = "Moves points along their normals (or one direction) by layers of noise, times a mask.",
  doc = [[Per point: `d = mask * sum over layers of (amplitude * (invert and -n or n) + offset)`
metres along the unit normal (or the unit `along` direction). Every layer
samples the original position, so their order does not matter. A point whose
mask is exactly 0 stays where it is, bit for bit (its noises are not even
evaluated). Point normals `N` are computed first when missing (a geometry
without faces needs `along`), and recomputed on the result when it has faces
and a point moved. The input is unchanged; the result does not depend on the
thread count. Errors: a mask of the wrong length, a missing mask attribute, NaN
in the mask, layers that could move a point past float range.

Each layer is a table:

]] .. field_table(LAYER_F) .. [[


and `noise` is a spec as for `S.noise.sample`. Rock: Worley f1 as is gives
scalloped dimples; `invert = true, offset = amplitude` gives blobby lumps;
`f2-f1` inverted gives ridges; inverted veins cut cracks. A mask from
`geo:distance_to(path, {blend = m, name = "mask"})` keeps paths clean.]],
  options = {
    { "layers", "noise_layers", required = true, doc = "1 to " .. MAX_LAYERS .. " layers {noise = spec, amplitude = m, invert = false, offset = 0}" },
    { "along", "displace_along", "N", doc = 'the point normals ("N", computed when missing) or one direction {x, y, z} for every point' },
    { "mask", "point_mask", doc = "one float per point scaling the displacement: a strata.Array or the name of a point attribute (default 1 everywhere)" },
  },
  returns = {
    { "Geometry", "the displaced copy (a mesh stays a mesh, points stay points)" },
    { "table", "stats {min, max, moved}: the signed displacement's range in metres and how many points moved" },
  },
  example = 'local rock, st = mesh:displace { mask = "rock_mask", layers = { { noise = { type = "worley", frequency = 0.3 }, amplitude = 0.8, invert = true } } }',
  lua = function(g, o)
    -- flat arguments for C: one chain per layer and the layer numbers side by side
    local chains, amplitude, invert, offset = {}, {}, {}, {}
    for i, l in ipairs(o.layers) do
      chains[i], amplitude[i], invert[i], offset[i] = l.noise, l.amplitude, l.invert, l.offset
    end
    return core._displace(g, chains, amplitude, invert, offset, o.along ~= "N" and o.along or nil, o.mask)
  end,
}

-- the spec's fields as data, for tools that list them
return { spec = SPEC_F, warp = WARP_F, layer = LAYER_F, types = TYPES }
