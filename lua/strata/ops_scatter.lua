-- Scatter (report chapter 6.2; runtime/geo/scatter.c, runtime/lua/l_scatter.c):
-- rules that place assets on a surface by masks, big vegetation first, and
-- placement along curves. The result is a strata.Points of instances.
local R = require "strata.registry"
local core = require "strata.core"

local function scatter_error(who, fmt, ...) core.error(who .. ": " .. string.format(fmt, ...)) end

local NAME_PATTERN = "^[%w_%-%.]+$"
local NAME_DOC = "letters, digits, '_', '-' and '.' (1 to 57 characters)"

local function check_name(who, what, v)
  if type(v) ~= "string" or not v:match(NAME_PATTERN) or #v > 57 then
    scatter_error(who, "%s %s must be %s", what, type(v) == "string" and string.format("%q", v) or tostring(v), NAME_DOC)
  end
  return v
end

-- asset = "Pine" | {"Pine", "Fir"} | {{"Pine", 3}, {"Fir", 1}} | {Pine = 3, Fir = 1}
-- -> names, weights (a map is taken in sorted name order: never Lua's table order)
local function parse_assets(who, v)
  if type(v) == "string" then return { check_name(who, "asset", v) }, { 1 } end
  if type(v) ~= "table" or core.typeof(v) then
    scatter_error(who, 'asset must be a name, a list of names, a list of {name, weight} or {name = weight}, got %s', type(v))
  end
  local names, weights = {}, {}
  local n, keys = #v, 0
  for _ in pairs(v) do keys = keys + 1 end
  if n > 0 and keys ~= n then
    scatter_error(who, 'asset mixes a list and a map; give {"Pine", "Fir"}, {{"Pine", 3}, {"Fir", 1}} or {Pine = 3, Fir = 1}')
  end
  if #v > 0 then
    for i = 1, #v do
      local e = v[i]
      if type(e) == "string" then names[i], weights[i] = check_name(who, "asset", e), 1
      elseif type(e) == "table" and type(e[1]) == "string" and type(e[2]) == "number" then
        names[i], weights[i] = check_name(who, "asset", e[1]), e[2]
      else scatter_error(who, "asset %d must be a name or {name, weight}", i) end
    end
  else
    for k in pairs(v) do names[#names + 1] = k end
    table.sort(names)
    for i, k in ipairs(names) do
      check_name(who, "asset", k)
      weights[i] = v[k]
      if type(weights[i]) ~= "number" then scatter_error(who, "asset %s: the weight must be a number", k) end
    end
  end
  if #names == 0 then scatter_error(who, "asset: give at least one asset") end
  local seen = {}
  for i, n in ipairs(names) do
    if seen[n] then scatter_error(who, "asset %q is listed twice", n) end
    seen[n] = true
    local w = weights[i]
    if not (w > 0) or w == math.huge then scatter_error(who, "asset %q: the weight must be a finite number > 0", n) end
  end
  return names, weights
end

-- roll = "random" | degrees | function(n) -> mode, degrees, fn
local function parse_roll(who, v)
  if v == "random" then return "random", 0, nil end
  if type(v) == "number" then
    if v ~= v or math.abs(v) == math.huge then scatter_error(who, "roll must be a finite number of degrees") end
    return "fixed", v, nil
  end
  if type(v) == "function" then return "fixed", 0, v end
  scatter_error(who, 'roll must be "random", a number of degrees or a function(n) returning degrees, got %s', tostring(v))
end

local function parse_align(who, v)
  if v == "normal" then return 1 end
  if v == "world" then return 0 end
  if type(v) == "number" and v >= 0 and v <= 1 then return v end
  scatter_error(who, 'align must be "normal", "world" or a number from 0 (world) to 1 (normal), got %s', tostring(v))
end

-- a roll function's values (degrees) added to the instances' base roll, for the
-- instances of one rule (rule index r, 0-based; nil: all), then orient refreshed
local function apply_roll_fn(who, pts, fn, r)
  local roll, rule = pts:attr("roll"):totable(), pts:attr("rule"):totable()
  local k = 0
  for i = 1, #roll do
    if r == nil or rule[i] == r then
      local d = fn(k)
      if type(d) ~= "number" or d ~= d or math.abs(d) == math.huge then
        scatter_error(who, "the roll function returned %s for instance %d (a finite number of degrees is needed)", tostring(d), k)
      end
      roll[i] = (roll[i] + d) % 360
      k = k + 1
    end
  end
  return core._orient(pts:set("roll", core["S.array"](roll)))
end

local rule_op = R.op {
  kind = "S", name = "scatter_rule",
  summary = "Checks one scatter rule and returns it with its defaults (S.scatter takes plain tables too).",
  doc = [[A rule says what to place, where and how densely. Where: `mask` (a float
point attribute's name or an Array, one value per point), mapped through `ramp`
(an `S.ramp` or its keys) and clamped to [0, 1], times `density` gives the
instances per square metre at each point, interpolated over the triangles.
`radius` is the least distance between two of the rule's own instances; `avoid`
keeps it that far from instances of rules that ran before it (higher
`priority`). How: `scale` (uniform, a random value in {min, max}), `align`
(`"normal"`: the asset's +Y on the surface normal, `"world"`: upright, a number
blends from 0 = world to 1 = normal by slerp) and `roll` about the asset's up
(`"random"`, degrees, or `function(n)` of the instance's number within the rule,
from 0, returning degrees: the report's `n * 36`).]],
  options = {
    { "name", "string", required = true, pattern = NAME_PATTERN, pattern_doc = NAME_DOC, doc = "the rule's name (the instances' `rule`)" },
    { "asset", "any", doc = 'what to place: a name, a list of names, a list of {name, weight} or {name = weight} (default: the rule\'s name)' },
    { "mask", "point_mask", doc = "a float point attribute's name or an Array (one value per point): where the rule places (default 1 everywhere)" },
    { "ramp", "any", doc = "an S.ramp (or its list of keys) the mask goes through before the clamp to [0, 1]" },
    { "density", "number", required = true, min = 0, unit = "1/m^2", doc = "instances per square metre where the ramped mask is 1" },
    { "radius", "number", 0, min = 0, unit = "m", doc = "least distance between two instances of this rule" },
    { "priority", "number", 0, doc = "rules run from the highest priority down (equal: in the order given)" },
    { "avoid", "table", {}, doc = "{rule = metres}: keep this far from the instances of earlier rules" },
    { "scale", "vec2", { 1, 1 }, gt = 0, max = 1e4, doc = "uniform scale: a random value from {min, max} (or one number)" },
    { "align", "any", "normal", doc = '"normal", "world" or a blend from 0 (world) to 1 (normal)' },
    { "roll", "any", "random", doc = '"random", degrees, or function(n) -> degrees (n: the instance\'s number in its rule, from 0)' },
    { "seed", "integer", min = 0, doc = "the rule's random seed (default: the scatter's seed); the rule's name is mixed in" },
  },
  returns = { { "table", "the rule, checked, with its defaults" } },
  example = 'local trees = S.scatter_rule { name = "trees", asset = { { "Pine", 3 }, { "Fir", 1 } }, mask = "tree_mask", density = 0.02, radius = 6, priority = 3 }',
  lua = function(o) return o end,
}

R.op {
  kind = "S", name = "scatter",
  summary = "Places instances on a mesh by rules: masks through ramps give densities, a minimum distance thins them, earlier rules push later ones away.",
  doc = [[`rules` is a list of rule tables (see `S.scatter_rule` for their fields).
Rules run from the highest `priority` down; each one draws candidates on every
triangle by its area times the density (a rule's expected count is the
integral of its density over the surface), keeps them in a random priority
order unless one is nearer than its `radius` to an instance of its own or
nearer than its `avoid` distance to an instance of an earlier rule (the report:
the biggest vegetation takes the best places).

Every candidate is keyed by its triangle's corner positions and its number on
it, so the instances do not depend on the thread count, the order of the
triangles, or how many instances other rules placed, and a tile of the level
(with a margin of a few radii) gets the same instances as the whole level.

The result is a `strata.Points`: `P`, `N` (the surface normal), `up` (where the
asset's +Y goes), `roll` (degrees about it), `orient` (quaternion x, y, z, w:
asset space to world), `scale`, `asset` and `rule` (0-based indices into
`p:assets()` and `p:rules()`) and `id` (0, 1, ... in output order: the rules
in priority order). `keep` copies mesh attributes onto the instances (point
floats interpolated, face values from the triangle), e.g. `"group:tunnel"`.]],
  args = { { "mesh", "Mesh", doc = "the surface" }, { "rules", "table", doc = "the list of rules" } },
  options = {
    { "seed", "integer", 0, min = 0, doc = "the seed of rules that give none" },
    { "keep", "list", {}, doc = "names of mesh attributes copied onto the instances" },
    { "max_instances", "number", 5e7, gt = 0, doc = "refuse a rule that would draw more candidates than this" },
  },
  returns = {
    { "Points", "the instances" },
    { "table", "report {placed, order = {rule names, in the order run}, rules = {name = {placed, candidates, expected, area, removed_radius, removed_avoid}}}" },
  },
  example = 'local inst, r = S.scatter(game, { { name = "trees", density = 0.02, radius = 6, mask = "tree_mask" } })',
  lua = function(mesh, rules, o)
    local who = "S.scatter"
    if #rules == 0 then scatter_error(who, "give a list of rule tables") end
    local list, by_name = {}, {}
    for i = 1, #rules do
      local rule = rules[i]
      if type(rule) ~= "table" or core.typeof(rule) then scatter_error(who, "rule %d must be a table", i) end
      -- the messages name the rule: "S.scatter: rule 2 ('shrubs'): option 'density' ..."
      local label = type(rule.name) == "string" and (" ('" .. rule.name .. "')") or ""
      local x = R.parse(setmetatable({ display = who .. ": rule " .. i .. label }, { __index = rule_op }), rule)
      if by_name[x.name] then scatter_error(who, "two rules are named %q", x.name) end
      x.index = i
      by_name[x.name] = x
      list[i] = x
    end
    for k in pairs(rules) do
      if math.type(k) ~= "integer" then scatter_error(who, "rules must be a list; found the key '%s'", tostring(k)) end
    end
    table.sort(list, function(a, b) if a.priority ~= b.priority then return a.priority > b.priority end return a.index < b.index end)
    local order, pos = {}, {}
    for i, x in ipairs(list) do order[i], pos[x.name] = x.name, i end
    local names, asset_index, crules, roll_fns = {}, {}, {}, {}
    local np = mesh:point_count()
    for i, x in ipairs(list) do
      local rw = who .. ": rule '" .. x.name .. "'"
      if #x.name > 57 then scatter_error(who, "rule name %q is longer than 57 characters", x.name) end
      local anames, weights = parse_assets(rw, x.asset or x.name)
      local ids = {}
      for k, a in ipairs(anames) do
        if not asset_index[a] then names[#names + 1] = a; asset_index[a] = #names - 1 end
        ids[k] = asset_index[a]
      end
      -- the density per point: density * clamp(ramp(mask), 0, 1)
      local density = x.density
      if x.mask ~= nil then
        local m = x.mask
        if type(m) == "string" then
          local ok, a = pcall(mesh.attr, mesh, m)
          if not ok or core.typeof(a) ~= "Array" then scatter_error(rw, "mask: the mesh has no attribute '%s'", m) end
          m = a
        end
        if core.typeof(m) ~= "Array" then scatter_error(rw, "mask must be an attribute name or a strata.Array, got %s", type(m)) end
        if m:components() ~= 1 or #m ~= np then
          scatter_error(rw, "mask must have one value per point (%d), got %d with %d components", np, #m, m:components())
        end
        if x.ramp ~= nil then
          local r = x.ramp
          if type(r) == "table" and getmetatable(r) == nil then r = require("strata").ramp(r) end
          local ok, v = pcall(r, m)
          if not ok or core.typeof(v) ~= "Array" then scatter_error(rw, "ramp must be an S.ramp or its keys (%s)", tostring(v)) end
          if v:components() ~= 1 then scatter_error(rw, "ramp must give one value per point (an S.ramp, not an S.color_ramp)") end
          m = v
        end
        density = m:clamp(0, 1) * x.density
      elseif x.ramp ~= nil then
        scatter_error(rw, "ramp needs a mask to map")
      end
      local avoid = {}
      for k = 1, i - 1 do avoid[k] = 0 end
      for other, d in pairs(x.avoid) do
        if type(other) ~= "string" then scatter_error(rw, "avoid must be {rule = metres}") end
        if type(d) ~= "number" or not (d >= 0) or d == math.huge then scatter_error(rw, "avoid %s: give a distance in metres >= 0", other) end
        local p = pos[other]
        if not p then scatter_error(rw, "avoid: there is no rule '%s' (rules: %s)", other, table.concat(order, ", ")) end
        if p >= i then
          scatter_error(rw, "avoid '%s': that rule runs later (priority %g vs %g); give '%s' a higher priority to keep away from it",
                        other, by_name[other].priority, x.priority, other)
        end
        avoid[p] = d
      end
      local mode, deg, fn = parse_roll(rw, x.roll)
      roll_fns[i] = fn
      crules[i] = {
        name = x.name, density = density, radius = x.radius, avoid = avoid, seed = x.seed or o.seed,
        scale_min = math.min(x.scale[1], x.scale[2]), scale_max = math.max(x.scale[1], x.scale[2]),
        align = parse_align(rw, x.align), roll_mode = mode, roll_deg = deg, assets = ids, weights = weights,
      }
    end
    local kept = {}
    for i, k in ipairs(o.keep) do
      if type(k) ~= "string" then scatter_error(who, "keep %d must be an attribute name", i) end
      if kept[k] then scatter_error(who, "keep lists '%s' twice", k) end
      kept[k] = true
    end
    local pts, stats = core._scatter(mesh, crules, names, o.keep, o.max_instances)
    for i, fn in pairs(roll_fns) do pts = apply_roll_fn(who .. ": rule '" .. order[i] .. "'", pts, fn, i - 1) end
    local report = { placed = pts:point_count(), order = order, rules = {} }
    for i, s in ipairs(stats) do report.rules[order[i]] = s end
    return pts, report
  end,
}

R.op {
  kind = "Curve", name = "place",
  summary = "Instances every `spacing` metres along the curve, oriented by its frame (the report's railroad planks).",
  doc = [[The curve is resampled to even spacing (both ends kept) and each point
gets an instance: the asset's +Y on the curve's up (its rotation-minimising
frame with the `tilt` attribute, or +Y with `align = "world"`), its +Z along
the direction of travel, moved by `offset` metres in that frame (right, up,
along). `roll` turns it about its up: degrees, `"random"`, or
`function(n)` of the point number from 0 (the report's beams: `n * 36`).
The same attributes as `S.scatter`, with one rule `name`.]],
  options = {
    { "spacing", "number", required = true, gt = 0, unit = "m", doc = "distance between instances along the curve" },
    { "asset", "any", doc = "a name, a list of names, a list of {name, weight} or {name = weight} (default: `name`)" },
    { "name", "string", "place", pattern = NAME_PATTERN, pattern_doc = NAME_DOC, doc = "the rule name the instances carry" },
    { "offset", "vec3", { 0, 0, 0 }, unit = "m", doc = "{right, up, along} in the curve's frame" },
    { "align", "string", "curve", choices = { "curve", "world" }, doc = "up from the curve's frame or world +Y" },
    { "roll", "any", 0, doc = 'degrees, "random", or function(n) -> degrees' },
    { "scale", "vec2", { 1, 1 }, gt = 0, max = 1e4, doc = "uniform scale: a random value from {min, max} (or one number)" },
    { "seed", "integer", 0, min = 0, doc = "the random seed (scale, random roll, asset choice)" },
  },
  returns = { { "Points", "the instances" } },
  example = 'local beams = path:place { spacing = 1.5, asset = "Beam", roll = function(n) return n * 36 end }',
  lua = function(c, o)
    local who = "curve:place"
    local names, weights = parse_assets(who, o.asset or o.name)
    local mode, deg, fn = parse_roll(who, o.roll)
    local pts = core._place(c, {
      spacing = o.spacing, offset = o.offset, align = o.align, seed = o.seed,
      scale_min = math.min(o.scale[1], o.scale[2]), scale_max = math.max(o.scale[1], o.scale[2]),
      roll_mode = mode, roll_deg = deg, assets = names, weights = weights, name = o.name,
    })
    if fn then pts = apply_roll_fn(who, pts, fn, nil) end
    return pts
  end,
}

-- the name tables of a Points ("asset:<name>" = index) as a list in index order
local function name_list(p, prefix)
  local out = {}
  for _, a in ipairs(p:attributes()) do
    if a.class == "detail" and a.name:sub(1, #prefix + 1) == prefix .. ":" then
      out[p:attr(a.name):totable()[1] + 1] = a.name:sub(#prefix + 2)
    end
  end
  return out
end

R.op {
  kind = "Points", name = "assets",
  summary = "The asset names of a scatter's instances, in index order (`asset` 0 is the first).",
  returns = { { "table", "the list of names" } },
  example = "for i, name in ipairs(inst:assets()) do print(i - 1, name) end",
  lua = function(p) return name_list(p, "asset") end,
}

R.op {
  kind = "Points", name = "rules",
  summary = "The rule names of a scatter's instances, in index order (`rule` 0 is the first).",
  returns = { { "table", "the list of names" } },
  example = "local names = inst:rules()",
  lua = function(p) return name_list(p, "rule") end,
}

local SHAPES = { cone = 0, sphere = 1, box = 2 }
-- a few readable colours for assets without one (linear RGB)
local PALETTE = { { 0.10, 0.30, 0.08 }, { 0.30, 0.45, 0.10 }, { 0.55, 0.60, 0.20 }, { 0.35, 0.33, 0.30 },
                  { 0.20, 0.40, 0.30 }, { 0.50, 0.35, 0.15 } }

local srgb_hex = require("strata.ops_color").srgb_hex
local function style_colour(who, v)
  if type(v) == "string" then
    return srgb_hex(v) or scatter_error(who, 'colour %q is not "#rrggbb"', v)
  end
  if type(v) == "table" and #v == 3 then return { v[1], v[2], v[3] } end
  scatter_error(who, 'colour must be "#rrggbb" or linear {r, g, b}')
end

R.op {
  kind = "Points", name = "proxies",
  summary = "A mesh of small stand-in shapes, one per instance (cones, spheres, boxes), coloured per asset: what previews draw.",
  doc = [[Each instance gets its asset's shape, `size = {width, height}` metres at
scale 1 (standing on the instance's point, along its up; boxes and spheres
take a third number, their depth along z: `{2.4, 0.2, 0.3}` is a plank), placed by `orient`,
`scale` and `P`, with the point colour `Cd`. `styles` gives a style per asset
name: `{ Pine = { shape = "cone", size = { 2, 6 }, colour = "#2f5a2a" } }`;
assets without one get the default shape and size and a colour from a small
palette. `S.preview(level, instances)` draws instances this way by itself.]],
  options = {
    { "styles", "table", {}, doc = "{asset = {shape, size = {w, h}, colour}}" },
    { "shape", "string", "cone", choices = { "cone", "sphere", "box" }, doc = "the default shape" },
    { "size", "vec2", { 1, 2 }, gt = 0, unit = "m", doc = "the default {width, height}" },
  },
  returns = { { "Mesh", "the proxies, with point colours Cd" } },
  example = 'S.preview(level, inst:proxies { styles = { Pine = { shape = "cone", size = { 2, 6 } } } })',
  lua = function(p, o)
    local who = "points:proxies"
    local names = name_list(p, "asset")
    for k in pairs(o.styles) do
      local found = false
      for _, n in ipairs(names) do if n == k then found = true end end
      if not found then scatter_error(who, "styles: no asset '%s' among the instances (%s)", tostring(k), table.concat(names, ", ")) end
    end
    local styles = {}
    for i = 1, math.max(1, #names) do
      local st = o.styles[names[i] or ""] or {}
      if type(st) ~= "table" then scatter_error(who, "styles.%s must be a table", names[i]) end
      for k in pairs(st) do
        if k ~= "shape" and k ~= "size" and k ~= "colour" and k ~= "color" then
          scatter_error(who, "styles.%s: unknown key '%s' (known: shape, size, colour)", names[i], tostring(k))
        end
      end
      local col = st.colour or st.color
      local shape = st.shape or o.shape
      if SHAPES[shape] == nil then scatter_error(who, 'styles.%s: shape must be "cone", "sphere" or "box"', names[i]) end
      local size = st.size or o.size
      if type(size) == "number" then size = { size, size } end
      if type(size) ~= "table" or type(size[1]) ~= "number" or type(size[2]) ~= "number" or not (size[1] > 0 and size[2] > 0) then
        scatter_error(who, "styles.%s: size must be {width, height} > 0", names[i])
      end
      if size[3] ~= nil and not (type(size[3]) == "number" and size[3] > 0) then
        scatter_error(who, "styles.%s: the size's depth must be > 0", names[i])
      end
      styles[i] = { shape = SHAPES[shape], width = size[1], height = size[2], depth = size[3] or 0,
                    colour = col and style_colour(who, col) or PALETTE[(i - 1) % #PALETTE + 1] }
    end
    return core._proxies(p, styles)
  end,
}

R.op {
  kind = "S", name = "merge_instances",
  summary = "One instance cloud from several (a scatter and a curve placement, or two scatters): name tables merged, ids renumbered.",
  doc = [[Keeps the point attributes every input has; `asset` and `rule` are
remapped onto the union of the inputs' names (in order of first appearance),
so `p:assets()` and `p:rules()` list them all, and `id` becomes 0, 1, ... in
the order given. Rules of the same name in two inputs become one rule.]],
  args = { { "list", "table", doc = "the strata.Points to merge, in order" } },
  returns = { { "Points", "the merged instances" } },
  example = "local all = S.merge_instances { vegetation, beams }",
  lua = function(list)
    if #list == 0 then scatter_error("S.merge_instances", "give a list of strata.Points") end
    for i = 1, #list do
      if core.typeof(list[i]) ~= "Points" then scatter_error("S.merge_instances", "item %d must be a strata.Points", i) end
    end
    return core._merge_instances(list)
  end,
}

R.op {
  kind = "Points", name = "keep",
  summary = "The instances of some rules, or where a mask is not 0 (ids and name tables kept).",
  options = {
    { "rules", "list", doc = "rule names to keep (all when absent)" },
    { "mask", "point_mask", doc = "an Array or attribute name, one value per instance: 0 drops it" },
  },
  returns = { { "Points", "the kept instances" } },
  example = 'local trees = inst:keep { rules = { "trees" } }',
  lua = function(p, o)
    local who = "points:keep"
    local n = p:point_count()
    local keep = {}
    for i = 1, n do keep[i] = 1 end
    if o.rules then
      local index = {}
      for i, name in ipairs(p:rules()) do index[name] = i - 1 end
      local want = {}
      for _, name in ipairs(o.rules) do
        if index[name] == nil then scatter_error(who, "there is no rule '%s' (rules: %s)", tostring(name), table.concat(p:rules(), ", ")) end
        want[index[name]] = true
      end
      local rule = p:attr("rule"):totable()
      for i = 1, n do if not want[rule[i]] then keep[i] = 0 end end
    end
    if o.mask ~= nil then
      local m = o.mask
      if type(m) == "string" then
        if not p:has(m) then scatter_error(who, "mask: the instances have no attribute '%s'", m) end
        m = p:attr(m)
      end
      if #m ~= n or m:components() ~= 1 then scatter_error(who, "mask must have one value per instance (%d)", n) end
      local v = m:totable()
      for i = 1, n do if v[i] == 0 then keep[i] = 0 end end
    end
    return core._keep_instances(p, core["S.array"](keep))
  end,
}

