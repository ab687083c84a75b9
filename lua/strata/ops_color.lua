-- Colour (report chapter 6; runtime/lua/l_color.c): per-point ambient
-- occlusion and a sun term, the inputs of the mask chain.
local R = require "strata.registry"

R.op {
  kind = "Mesh", name = "ambient_occlusion",
  summary = "Per-point ambient occlusion in [0, 1] (1 = open sky) from cosine-weighted hemisphere rays (Embree).",
  doc = [[Each point casts `rays` rays over the hemisphere around its normal `N`
(computed when missing), cosine-weighted, from `bias` metres off the surface;
the value is the fraction that travel `distance` metres without hitting the
mesh (or one of `occluders`). Cosine weighting makes that fraction the
cosine-weighted visibility itself: a point on an open plane gets 1, a point
inside a closed box 0, a floor gets darker towards a wall. Directions come
from the counter-based RNG keyed by `seed`, the point and the ray, so the
result is the same for any thread count. Stored as the float point attribute
`name`. The report's chain: `ao ^ 7`, smoothed, times `clamp(N.y, 0, 1)`.]],
  options = {
    { "rays", "integer", 64, min = 1, max = 65536, doc = "rays per point" },
    { "distance", "number", 10, gt = 0, max = 1e7, unit = "m", doc = "how far a ray looks for an occluder" },
    { "bias", "number", 0.01, min = 0, max = 1000, unit = "m", doc = "how far off the surface a ray starts, along the normal" },
    { "seed", "integer", 0, min = 0, doc = "the directions' random seed" },
    { "name", "string", "ao", doc = "the point attribute to write" },
    { "occluders", "Meshes", doc = "more meshes that block rays (rocks, props); the mesh itself always does" },
  },
  returns = {
    { "Mesh", "the mesh with the point attribute" },
    { "table", "report {rays}: rays cast" },
  },
  example = 'local lit = game:ambient_occlusion { rays = 64, distance = 10 }',
}

R.op {
  kind = "Mesh", name = "light",
  summary = "Per-point sun term: max(0, N . sun), 0 where the sun is blocked (the report's lighting pass).",
  doc = [[`sun` is the direction towards the sun (any length). With `shadows`, a
ray from `bias` metres off each lit point towards the sun that hits the mesh
(or one of `occluders`) within `distance` metres puts the point in shadow (0). Stored as the float
point attribute `name`. The same for any thread count.]],
  options = {
    { "sun", "vec3", required = true, no_scalar = true, doc = "the direction towards the sun {x, y, z}" },
    { "shadows", "boolean", true, doc = "cast shadow rays" },
    { "distance", "number", 1000, gt = 0, max = 1e7, unit = "m", doc = "how far a shadow ray looks for an occluder" },
    { "bias", "number", 0.01, min = 0, max = 1000, unit = "m", doc = "how far off the surface a shadow ray starts" },
    { "name", "string", "light", doc = "the point attribute to write" },
    { "occluders", "Meshes", doc = "more meshes that cast shadows; the mesh itself always does" },
  },
  returns = { { "Mesh", "the mesh with the point attribute" } },
  example = 'local m = game:light { sun = { 0.4, 1, 0.2 } }',
}

-- ---------------------------------------------------------------------------
-- range maps: S.ramp (a float curve) and S.color_ramp (colours), applied to
-- an attribute Array (runtime/lua/l_array.c, _ramp_apply) or a number
local core = require "strata.core"
local MODES = { constant = 0, linear = 1, smooth = 2 }

local function ramp_error(who, fmt, ...) core.error(who .. ": " .. string.format(fmt, ...)) end

-- "#rrggbb" as linear {r, g, b}, or nil when it is not six hex digits: hex
-- colours are sRGB, as every colour picker writes them; vertex colours are
-- linear (glTF 2.0, 3.7.2.1: COLOR_0 is linear), so the digits go through the
-- sRGB decoding of IEC 61966-2-1:1999
local function srgb_hex(v)
  local hex = type(v) == "string" and v:match "^#(%x%x%x%x%x%x)$"
  if not hex then return nil end
  local c = {}
  for k = 1, 6, 2 do
    local x = tonumber(hex:sub(k, k + 1), 16) / 255
    c[#c + 1] = x <= 0.04045 and x / 12.92 or ((x + 0.055) / 1.055) ^ 2.4
  end
  return c
end

-- "#rrggbb" / "#rrggbbaa" or {r, g, b[, a]} (0..1) into a list of numbers
local function colour(who, i, v)
  if type(v) == "string" then
    local hex = v:match "^#(%x+)$"
    if not hex or (#hex ~= 6 and #hex ~= 8) then ramp_error(who, 'key %d: colour %q is not "#rrggbb" or "#rrggbbaa"', i, v) end
    local c = srgb_hex(v:sub(1, 7)) -- alpha, when given, is linear already
    if #hex == 8 then c[4] = tonumber(hex:sub(7, 8), 16) / 255 end
    return c
  end
  if type(v) == "table" and #v >= 3 and #v <= 4 then
    local c = {}
    for k = 1, #v do
      if type(v[k]) ~= "number" or v[k] ~= v[k] then ramp_error(who, "key %d: colour component %d must be a number", i, k) end
      c[k] = v[k]
    end
    return c
  end
  ramp_error(who, 'key %d: a colour is "#rrggbb" or {r, g, b[, a]}, got %s', i, tostring(v))
end

-- keys {{x, value}, ...} sorted by x (ties keep their order); values are
-- numbers (ramp) or colours (color_ramp)
local function make_ramp(who, spec, is_colour)
  if type(spec) ~= "table" or core.typeof(spec) then ramp_error(who, "give a table of keys {{x, value}, ...}") end
  local mode = spec.interp or "linear"
  if MODES[mode] == nil then ramp_error(who, 'interp must be "smooth", "linear" or "constant", got %s', tostring(mode)) end
  for k in pairs(spec) do
    if k ~= "interp" and (math.type(k) ~= "integer" or k < 1 or k > #spec) then
      ramp_error(who, "unknown key '%s' (known: interp, and the list of {x, value} keys)", tostring(k))
    end
  end
  local keys = {}
  for i = 1, #spec do
    local e = spec[i]
    if type(e) ~= "table" or type(e[1]) ~= "number" or e[1] ~= e[1] or math.abs(e[1]) == math.huge then
      ramp_error(who, "key %d must be {x, value} with a finite number x", i)
    end
    local v = is_colour and colour(who, i, e[2]) or e[2]
    if not is_colour and (type(v) ~= "number" or v ~= v) then ramp_error(who, "key %d: the value must be a number", i) end
    keys[i] = { x = e[1], v = v, i = i }
  end
  if #keys == 0 then ramp_error(who, "give at least one key {x, value}") end
  if #keys > 4096 then ramp_error(who, "at most 4096 keys") end
  table.sort(keys, function(a, b) if a.x ~= b.x then return a.x < b.x end return a.i < b.i end)
  local comps = 1
  if is_colour then for _, k in ipairs(keys) do comps = math.max(comps, #k.v) end end
  local xs, ys = {}, {}
  for i, k in ipairs(keys) do
    xs[i] = k.x
    if is_colour then
      for c = 1, comps do ys[#ys + 1] = k.v[c] or 1 end -- a missing alpha is 1
    else ys[#ys + 1] = k.v end
  end
  local m = MODES[mode]
  -- a number through the same formula as the C side
  local function at(x)
    local hi = 1
    while hi <= #xs and xs[hi] <= x do hi = hi + 1 end
    local i0, i1, t = hi - 1, hi, 0
    if hi == 1 then i0, i1 = 1, 1 elseif hi > #xs then i0, i1 = #xs, #xs
    else
      t = (x - xs[i0]) / (xs[i1] - xs[i0])
      if m == 0 then t = 0 elseif m == 2 then t = t * t * (3 - 2 * t) end
    end
    local out = {}
    for c = 1, comps do
      local a, b = ys[(i0 - 1) * comps + c], ys[(i1 - 1) * comps + c]
      out[c] = a + t * (b - a)
    end
    return table.unpack(out)
  end
  return setmetatable({ keys = #xs, components = comps, interp = mode }, {
    __call = function(_, v)
      if core.typeof(v) == "Array" then return core._ramp_apply(v, xs, ys, comps, m) end
      if type(v) == "number" then return at(v) end
      ramp_error(who, "apply it to a strata.Array or a number, got %s", core.typeof(v) and ("a strata." .. core.typeof(v)) or type(v))
    end,
    __tostring = function() return string.format("%s: %d keys, %s", who, #xs, mode) end,
  })
end

R.op {
  kind = "S", name = "ramp", raw = true,
  summary = "A float curve over keys {x, value}: call it on an attribute Array (or a number) to remap it.",
  doc = [[`S.ramp{ {0.4, 0}, {0.6, 1}, {1, 0}, interp = "smooth" }` maps x to the
value between its neighbouring keys: `"linear"`, `"smooth"` (smoothstep, no
kink at the keys) or `"constant"` (the value of the last key at or below x).
Below the first key and above the last, the end values. Keys are sorted by x
(equal x keep their order: a step). Call the ramp on a scalar Array (one
component) for a new Array, or on a number: `local mask = r(m:attr "ao")`.]],
  args = { { "keys", "table", doc = 'the keys {{x, value}, ...} and interp = "smooth" | "linear" | "constant"' } },
  returns = { { "table", "the ramp: callable on an Array or a number" } },
  example = 'local ledge = S.ramp { { 0.4, 0 }, { 0.6, 1 }, { 1, 0 }, interp = "smooth" }(m:attr "ao")',
  lua = function(spec) return make_ramp("S.ramp", spec, false) end,
}

R.op {
  kind = "S", name = "color_ramp", raw = true,
  summary = "A colour curve over keys {x, colour}: call it on a scalar Array for an RGB(A) Array (vertex colours).",
  doc = [[Like `S.ramp`, with colours for values: `"#3b2f2f"`, `"#3b2f2fff"` or
`{r, g, b[, a]}` in 0..1. Hex colours are sRGB (as a colour picker shows them)
and are converted to linear values; a table is taken as linear already, as
vertex colours are (glTF's COLOR_0 is linear). Alpha is never converted. The
ramp interpolates in linear light. The result has 3 components, or 4 when a key gives
an alpha (keys without one take 1). `m:set("Cd", S.color_ramp{...}(mask))`
makes vertex colours.]],
  args = { { "keys", "table", doc = 'the keys {{x, colour}, ...} and interp = "smooth" | "linear" | "constant"' } },
  returns = { { "table", "the ramp: callable on an Array or a number (then it returns r, g, b[, a])" } },
  example = 'local cd = S.color_ramp { { 0, "#3b2f2f" }, { 0.5, { 0.2, 0.5, 0.1 } }, { 1, "#e8e0d0" } }(m:attr "ao")',
  lua = function(spec) return make_ramp("S.color_ramp", spec, true) end,
}

return { srgb_hex = srgb_hex }
