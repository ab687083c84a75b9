-- strata.registry: every Lua-visible operation, declared once.
--
-- In the spirit of OpenVDB's vdb_tool (one action table drives parsing, help
-- and docs): an operation's declaration (lua/strata/ops_*.lua) gives its kind,
-- name, summary, arguments, options (type, default, unit, range or choices,
-- doc), returns and an example. From it come:
--   * the one option parser (parse): unknown keys list the known ones, wrong
--     types and out-of-range values name the operation, the option and the
--     recipe line in one wording; an explicit 0 is a value (defaults apply only
--     to absent options);
--   * the per-kind method tables (install): Mesh, Points and Curve over a
--     shared Geometry base, Volume, Array; a name declared twice fails at start-up;
--   * `strata help`, the LuaCATS stubs (`strata stubs DIR`) and the generated
--     reference in docs/lua-api.md (`strata doc`).
-- The C function behind an operation receives a normalised, plain table (see
-- runtime/lua/lstrata.h) and never defaults or re-checks an option.
local core = require "strata.core"

local R = {}
local ops = {}          -- in declaration order
local by_key = {}       -- "Mesh.subdivide" -> op

-- kinds, in the order the reference lists them. A module kind's ops are
-- functions (S.grid); the others are methods (m:subdivide).
R.kinds = {
  { id = "S", title = "Module functions", module = true, prefix = "S." },
  { id = "S.profile", title = "Profiles", module = true, prefix = "S.profile." },
  { id = "S.volume", title = "Volume functions", module = true, prefix = "S.volume." },
  { id = "S.noise", title = "Noise functions", module = true, prefix = "S.noise." },
  { id = "S.export", title = "Export functions", module = true, prefix = "S.export." },
  { id = "Geometry", title = "Geometry (meshes, points and curves)", var = "g", lua = "strata.Geometry" },
  { id = "Mesh", title = "strata.Mesh", var = "m", base = "Geometry", lua = "strata.Mesh" },
  { id = "Points", title = "strata.Points", var = "p", base = "Geometry", lua = "strata.Points" },
  { id = "Curve", title = "strata.Curve", var = "c", base = "Geometry", lua = "strata.Curve" },
  { id = "Volume", title = "strata.Volume", var = "v", lua = "strata.Volume" },
  { id = "Array", title = "strata.Array", var = "a", lua = "strata.Array" },
}
local kind_of = {}
for _, k in ipairs(R.kinds) do kind_of[k.id] = k end

-- ---------------------------------------------------------------------------
-- value types: a checker returns the normalised value or nil, why
-- ---------------------------------------------------------------------------
local HUGE = 1e30 -- beyond this a float32 coordinate is meaningless (and 1e39 is not a float)

local function num_text(v)
  if v ~= v then return "NaN" end
  if math.type(v) == "integer" then return tostring(v) end
  return string.format("%.14g", v)
end

local function show(v)
  local t = type(v)
  if t == "number" then return num_text(v) end
  if t == "string" then return string.format("%q", v) end
  if t == "userdata" then return core.typeof(v) and ("a strata." .. core.typeof(v)) or "a userdata" end
  if t == "table" then return "a table" end
  return tostring(v)
end

local function range_text(o)
  local lo = o.gt ~= nil and ("more than " .. num_text(o.gt)) or (o.min ~= nil and num_text(o.min))
  local hi = o.lt ~= nil and ("less than " .. num_text(o.lt)) or (o.max ~= nil and num_text(o.max))
  if o.min ~= nil and o.max ~= nil then return "from " .. num_text(o.min) .. " to " .. num_text(o.max) end
  if o.gt ~= nil and o.max ~= nil then return lo .. " and at most " .. hi end
  if o.min ~= nil and o.lt ~= nil then return "at least " .. lo .. " and " .. hi end
  if o.gt ~= nil and o.lt ~= nil then return lo .. " and " .. hi end
  if o.min ~= nil then return "at least " .. lo end
  if o.max ~= nil then return "at most " .. hi end
  return lo or hi or ""
end
R.range_text = range_text

local function check_range(o, v)
  if (o.gt ~= nil and not (v > o.gt)) or (o.min ~= nil and not (v >= o.min))
      or (o.lt ~= nil and not (v < o.lt)) or (o.max ~= nil and not (v <= o.max)) then
    return false
  end
  return true
end

local function number(o, v)
  if type(v) ~= "number" then return nil, "must be a number" end
  if v ~= v or v == math.huge or v == -math.huge or math.abs(v) > (o.huge or HUGE) then
    return nil, "must be a finite number"
  end
  return v
end

local function integer(o, v)
  if type(v) ~= "number" then return nil, "must be a whole number" end
  local i = math.tointeger(v)
  if i == nil then return nil, "must be a whole number" end
  return i
end

local checkers = {}
checkers.number = function(o, v)
  local r, why = number(o, v)
  if r == nil then return nil, why end
  if not check_range(o, r) then return nil, "must be " .. range_text(o) end
  return r + 0.0
end
checkers.integer = function(o, v)
  local r, why = integer(o, v)
  if r == nil then return nil, why end
  if not check_range(o, r) then return nil, "must be a whole number " .. range_text(o) end
  return r
end
checkers.boolean = function(_, v)
  if type(v) ~= "boolean" then return nil, "must be true or false" end
  return v
end
checkers.string = function(o, v)
  if type(v) ~= "string" then return nil, "must be a string" end
  if o.choices then
    for _, c in ipairs(o.choices) do if c == v then return v end end
    return nil, "must be one of " .. table.concat(o.choices, ", ")
  end
  if o.pattern and not v:match(o.pattern) then return nil, "must match " .. (o.pattern_doc or o.pattern) end
  return v
end
-- a file to read: relative paths are the recipe's folder's (as Houdini's are $HIP's)
checkers.path = function(o, v)
  if type(v) ~= "string" or v == "" then return nil, "must be a file path (a string)" end
  return R.resolve(v)
end
-- a file to write: a relative path is a file in the run's output folder
-- (staged with the other outputs, as S.out(path) gives); absolute paths as given
checkers.outpath = function(_, v)
  if type(v) ~= "string" or v == "" then return nil, "must be a file path (a string)" end
  if v:sub(1, 1) ~= "/" and R.output_path then return R.output_path(v) end
  return v
end
local function vec(n)
  return function(o, v)
    local comps = {}
    if type(v) == "number" and not o.no_scalar then
      local r, why = number(o, v)
      if r == nil then return nil, why end
      if o.integer and math.tointeger(r) == nil then return nil, "must be a whole number" end
      if not check_range(o, r) then return nil, "must be " .. (o.integer and "a whole number " or "") .. range_text(o) end
      for k = 1, n do comps[k] = v end
    elseif type(v) == "table" then
      local len = #v
      if len ~= n then return nil, string.format("must be %sa list of %d numbers (got %d)", o.no_scalar and "" or "a number or ", n, len) end
      for k = 1, n do comps[k] = v[k] end
    else
      return nil, string.format("must be %sa list of %d numbers", o.no_scalar and "" or "a number or ", n)
    end
    for k = 1, n do
      local r, why = number(o, comps[k])
      if r == nil then return nil, string.format("[%d] %s, got %s", k, why, show(comps[k])) end
      if o.integer and math.tointeger(r) == nil then return nil, string.format("[%d] must be a whole number, got %s", k, show(r)) end
      if not check_range(o, r) then
        return nil, string.format("[%d] must be %s%s, got %s", k, o.integer and "a whole number " or "", range_text(o), show(r))
      end
      comps[k] = o.integer and math.tointeger(r) or r + 0.0
    end
    return comps
  end
end
checkers.vec2, checkers.vec3, checkers.vec4 = vec(2), vec(3), vec(4)
checkers.numbers = function(o, v)
  if type(v) ~= "table" then return nil, "must be a list of numbers" end
  local out = {}
  for k = 1, #v do
    local r, why = number(o, v[k])
    if r == nil then return nil, string.format("[%d] %s", k, why) end
    if not check_range(o, r) then return nil, string.format("[%d] must be %s", k, range_text(o)) end
    out[k] = r
  end
  if o.min_count and #out < o.min_count then
    return nil, string.format("needs at least %d numbers (got %d)", o.min_count, #out)
  end
  return out
end
-- a list of {x, y, z}: copied into plain tables (a parameter view works too)
checkers.points = function(o, v)
  if type(v) ~= "table" then return nil, "must be a list of {x, y, z}" end
  local out = {}
  for i = 1, #v do
    local p = v[i]
    if type(p) ~= "table" or #p ~= 3 then return nil, string.format("point %d must be {x, y, z}", i) end
    local q = {}
    for k = 1, 3 do
      local r = number(o, p[k])
      if r == nil then return nil, string.format("point %d coordinate %d must be a finite number", i, k) end
      q[k] = r
    end
    out[i] = q
  end
  if o.min_count and #out < o.min_count then
    return nil, string.format("needs at least %d points (got %d)", o.min_count, #out)
  end
  return out
end
checkers.list = function(_, v)
  if type(v) ~= "table" then return nil, "must be a list" end
  local out = {}
  for i = 1, #v do out[i] = v[i] end
  return out
end
checkers.table = function(_, v)
  if type(v) ~= "table" then return nil, "must be a table" end
  return v
end
checkers["function"] = function(_, v)
  if type(v) ~= "function" then return nil, "must be a function" end
  return v
end
checkers.any = function(_, v) return v end
local function userdata(...)
  local accept = {}
  for _, k in ipairs { ... } do accept[k] = true end
  local names = table.concat({ ... }, " or strata.")
  return function(_, v)
    local k = core.typeof(v)
    if not accept[k] then return nil, "must be a strata." .. names .. ", got " .. show(v) end
    return v
  end
end
checkers.Mesh = userdata("Mesh")
checkers.Curve = userdata("Curve")
checkers.Points = userdata("Points")
checkers.Geometry = userdata("Mesh", "Points", "Curve")
checkers.Volume = userdata("Volume")
checkers.Array = userdata("Array")
-- one value per point: a point attribute's name or a strata.Array (masks,
-- weights, channels; the C side reads it with strata_lua_point_floats)
checkers.point_mask = function(_, v)
  if core.typeof(v) == "Array" or type(v) == "string" then return v end
  return nil, "must be a strata.Array or a point attribute name"
end
-- a mesh or a list of meshes (copied into a plain list)
checkers.Meshes = function(_, v)
  if core.typeof(v) == "Mesh" then return { v } end
  if type(v) ~= "table" then return nil, "must be a strata.Mesh or a list of them" end
  local out = {}
  for i = 1, #v do
    if core.typeof(v[i]) ~= "Mesh" then return nil, string.format("[%d] must be a strata.Mesh, got %s", i, show(v[i])) end
    out[i] = v[i]
  end
  return out
end
-- families add types from their ops files (R.types.faces = ...); a name
-- taken twice would make one family's options check with the other's rule
R.types = setmetatable({}, {
  __index = checkers,
  __newindex = function(_, k, v)
    if checkers[k] then error("registry: type '" .. tostring(k) .. "' is defined twice", 2) end
    checkers[k] = v
  end,
})

-- how a type reads in help, the reference and the stubs
local type_doc = {
  number = "number", integer = "integer", boolean = "boolean", string = "string", path = "path",
  outpath = "path", vec2 = "number|{x, y}", vec3 = "number|{x, y, z}", vec4 = "number|{4 numbers}",
  numbers = "{numbers}", points = "{{x, y, z}...}", list = "list", table = "table",
  ["function"] = "function", any = "any", Mesh = "Mesh", Curve = "Curve", Points = "Points",
  Geometry = "Geometry", Volume = "Volume", Array = "Array", Meshes = "Mesh|{Mesh...}", point_mask = "Array|string",
}
local lua_type = {
  number = "number", integer = "integer", boolean = "boolean", string = "string", path = "string",
  outpath = "string", vec2 = "number|number[]", vec3 = "number|number[]", vec4 = "number|number[]",
  numbers = "number[]", points = "number[][]", list = "any[]", table = "table",
  ["function"] = "function", any = "any", Mesh = "strata.Mesh", Curve = "strata.Curve",
  Points = "strata.Points", Geometry = "strata.Geometry", Volume = "strata.Volume",
  Array = "strata.Array", Meshes = "strata.Mesh|strata.Mesh[]", table_list = "table[]", point_mask = "strata.Array|string",
}
R.type_doc, R.lua_type = type_doc, lua_type

-- ---------------------------------------------------------------------------
-- declaring
-- ---------------------------------------------------------------------------
local function norm_field(f, what)
  -- {"levels", "integer", 1, min = 1, doc = "..."} or {name =, type =, default =}
  local o = {}
  for k, v in pairs(f) do o[k] = v end
  o.name = o.name or f[1]
  o.type = o.type or f[2]
  if o.default == nil then o.default = f[3] end
  o[1], o[2], o[3] = nil, nil, nil
  if type(o.name) ~= "string" then error(what .. ": a field without a name", 3) end
  if not checkers[o.type] then error(what .. ": '" .. o.name .. "' has unknown type " .. tostring(o.type), 3) end
  if type(o.doc) ~= "string" or o.doc == "" then error(what .. ": '" .. o.name .. "' has no doc", 3) end
  if o.default ~= nil then
    local ok, why = checkers[o.type](o, o.default)
    if ok == nil then error(what .. ": the default of '" .. o.name .. "' " .. why, 3) end
    o.normal_default = ok -- checked once here, not on every call
  end
  return o
end

-- R.op{kind, name, summary, doc, args, options, returns, example, impl, raw, ...}
function R.op(spec)
  local kind = kind_of[spec.kind]
  if not kind then error("R.op: unknown kind " .. tostring(spec.kind), 2) end
  local key = spec.kind .. "." .. spec.name
  local display = kind.module and (kind.prefix .. spec.name) or (spec.kind:lower() .. ":" .. spec.name)
  if by_key[key] then error("registry: " .. display .. " is declared twice", 2) end
  -- a method of a kind with a base may not shadow the base's (Mesh.set over Geometry.set)
  if kind.base and by_key[kind.base .. "." .. spec.name] then
    error("registry: " .. display .. " would hide " .. kind.base .. "." .. spec.name, 2)
  end
  if spec.kind == "Geometry" then
    for _, k in ipairs { "Mesh", "Points", "Curve" } do
      if by_key[k .. "." .. spec.name] then error("registry: Geometry." .. spec.name .. " clashes with " .. k .. "." .. spec.name, 2) end
    end
  end
  if type(spec.summary) ~= "string" or spec.summary == "" then error("registry: " .. display .. " has no summary", 2) end
  local op = {
    kind = spec.kind, name = spec.name, key = key, display = display, method = not kind.module,
    summary = spec.summary, doc = spec.doc, example = spec.example, raw = spec.raw,
    returns = spec.returns or {}, impl_name = spec.impl or key, array_part = spec.array_part,
    shorthand = spec.shorthand, signature = spec.signature, check = spec.check, lua = spec.lua,
    options_doc = spec.options_doc, self = spec.self, stub = spec.stub,
  }
  op.args = {}
  for i, a in ipairs(spec.args or {}) do op.args[i] = norm_field(a, display) end
  if spec.options then
    op.options = {}
    op.option_by_name = {}
    for i, f in ipairs(spec.options) do
      local o = norm_field(f, display)
      if op.option_by_name[o.name] then error("registry: " .. display .. ": option '" .. o.name .. "' twice", 2) end
      op.options[i] = o
      op.option_by_name[o.name] = o
    end
  end
  for _, r in ipairs(op.returns) do
    if type(r[1]) ~= "string" or type(r[2]) ~= "string" then error("registry: " .. display .. ": returns need {type, doc}", 2) end
  end
  ops[#ops + 1] = op
  by_key[key] = op
  return op
end

function R.list() return ops end

-- finds an op by what a user types: "mesh:displace", "Mesh.displace", "S.grid",
-- "grid", "volume.from_mesh", "displace" (when only one kind has it)
function R.find(name)
  if by_key[name] then return { by_key[name] } end
  local found = {}
  for _, op in ipairs(ops) do
    local k = kind_of[op.kind]
    local a = op.display:lower()
    if a == name:lower() or (k.module and (k.prefix .. op.name):sub(3) == name)
        or (op.method and (op.kind:lower() .. ":" .. op.name) == name:lower())
        or (op.method and (op.kind:lower() .. "." .. op.name) == name:lower()) then
      return { op }
    end
    if op.name == name then found[#found + 1] = op end
  end
  -- "mesh:displace" names a Geometry method too (meshes have every Geometry method)
  local kind, opname = name:match("^(%a+)[:.]([%w_]+)$")
  if kind and #found == 0 then
    for _, k in ipairs { "mesh", "points", "curve" } do
      if kind:lower() == k and by_key["Geometry." .. opname] then return { by_key["Geometry." .. opname] } end
    end
  end
  return found
end

-- ---------------------------------------------------------------------------
-- parsing
-- ---------------------------------------------------------------------------
local function fail(op, fmt, ...)
  core.error(op.display .. ": " .. string.format(fmt, ...))
end

local function distance(a, b) -- Levenshtein, for "did you mean"
  local prev = {}
  for j = 0, #b do prev[j] = j end
  for i = 1, #a do
    local cur = { [0] = i }
    for j = 1, #b do
      local cost = a:byte(i) == b:byte(j) and 0 or 1
      cur[j] = math.min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
    end
    prev = cur
  end
  return prev[#b]
end

local function suggest(word, names)
  local best, bd = nil, 3
  for _, n in ipairs(names) do
    local d = distance(word, n)
    if d < bd then best, bd = n, d end
  end
  return best
end
R.suggest = suggest

local function option_names(op)
  local names = {}
  for _, o in ipairs(op.options) do names[#names + 1] = o.name end
  table.sort(names)
  return names
end

local function check_value(op, f, v, label)
  local r, why = checkers[f.type](f, v)
  if r == nil then
    -- the value given, unless the reason already shows it (or it is a table)
    if v ~= nil and type(v) ~= "table" and not why:find(", got ", 1, true) and not why:find("%(got ") then
      why = why .. ", got " .. show(v)
    end
    if why:sub(1, 1) == "[" then fail(op, "%s%s", label, why) end
    fail(op, "%s %s", label, why)
  end
  return r
end

-- Returns the normalised options table of op from the recipe's value t.
function R.parse(op, t)
  local out = {}
  if t == nil then t = {} end
  if op.shorthand and type(t) ~= "table" then t = { [op.shorthand] = t } end
  if type(t) ~= "table" then
    fail(op, "expected a table of options {%s}, got %s", table.concat(option_names(op), ", "), show(t))
  end
  if core.typeof(t) then fail(op, "expected a table of options, got %s", show(t)) end
  -- a parameter view (or any table with a metatable): read through pairs
  -- into a plain copy, so absent options read as nil, not as an error
  if getmetatable(t) ~= nil then
    local plain = {}
    for k, v in pairs(t) do plain[k] = v end
    t = plain
  end
  -- one pass over the keys (pairs honours a parameter view's __pairs)
  local unknown, array_n = {}, 0
  for k in pairs(t) do
    if math.type(k) == "integer" and op.array_part then
      array_n = array_n + 1
    elseif type(k) ~= "string" then
      unknown[#unknown + 1] = "[" .. tostring(k) .. "]"
    elseif not op.option_by_name[k] then
      unknown[#unknown + 1] = k
    end
  end
  if #unknown > 0 then
    table.sort(unknown)
    local names = option_names(op)
    local hint = suggest(unknown[1], names)
    fail(op, "unknown option '%s'%s (known: %s)", unknown[1], hint and (" (did you mean '" .. hint .. "'?)") or "",
      #names > 0 and table.concat(names, ", ") or "none")
  end
  for _, f in ipairs(op.options) do
    local v
    if f.name == op.array_part then
      v = {}
      for i = 1, #t do v[i] = t[i] end
    else
      v = t[f.name]
    end
    if v == nil then
      if f.required then fail(op, "option '%s' is required (%s)", f.name, f.doc) end
      v = f.normal_default
      if type(v) == "table" then -- a fresh copy: a binding may keep or change it
        local c = {}
        for k, x in pairs(v) do c[k] = x end
        v = c
      end
    else
      v = check_value(op, f, v, "option '" .. f.name .. "'")
    end
    out[f.name] = v
  end
  if op.check then
    local why = op.check(out)
    if why then fail(op, "%s", why) end
  end
  return out
end

-- the Lua function a recipe calls
local function wrap(op, impl)
  if op.raw then return impl end
  local nargs, has_opts = #op.args, op.options ~= nil
  local kind = op.method and op.kind
  local self_check = op.method and checkers[op.self or op.kind]
  return function(...)
    local n = select("#", ...)
    local a = { ... }
    local first = 1
    if kind then
      local self = a[1]
      if self_check(nil, self) == nil then
        fail(op, "expected a %s to call it on (x:%s{...}), got %s", kind_of[op.self or kind].lua or kind, op.name, show(self))
      end
      first = 2
    end
    for i = 1, nargs do
      local f, v = op.args[i], a[first + i - 1]
      if v == nil and f.default ~= nil then v = f.default end
      if v == nil and not f.optional then fail(op, "argument %d (%s) is missing: %s", i, f.name, f.doc) end
      if v ~= nil then a[first + i - 1] = check_value(op, f, v, "argument " .. i .. " (" .. f.name .. ")") end
    end
    local last = first + nargs
    if has_opts then
      if n > last then fail(op, "takes %d argument%s and an options table; got %d", nargs, nargs == 1 and "" or "s", n - first + 1) end
      a[last] = R.parse(op, a[last])
      return impl(table.unpack(a, 1, last))
    end
    if n > last - 1 then fail(op, "takes %d argument%s; got %d", nargs, nargs == 1 and "" or "s", n - first + 1) end
    return impl(table.unpack(a, 1, last - 1))
  end
end

-- ---------------------------------------------------------------------------
-- installing: per-kind method tables and the S module
-- ---------------------------------------------------------------------------
function R.resolve(path)
  if path:sub(1, 1) == "/" then return path end
  local dir = R.recipe_dir
  if dir == nil or dir == "" or dir == "." then return path end
  return dir .. "/" .. path
end

local installed = false
function R.install(S)
  if installed then return end
  installed = true
  local claimed = {}
  local methods = {}
  for _, k in ipairs(R.kinds) do if not k.module then methods[k.id] = {} end end
  for _, op in ipairs(ops) do
    local impl
    if op.lua then
      impl = op.lua
    else
      impl = core[op.impl_name]
      if type(impl) ~= "function" then error("registry: " .. op.display .. ": no C function '" .. op.impl_name .. "'") end
      claimed[op.impl_name] = true
    end
    local fn = wrap(op, impl)
    op.fn = fn
    if op.method then
      local targets = op.kind == "Geometry" and { "Mesh", "Points", "Curve" } or { op.kind }
      for _, k in ipairs(targets) do methods[k][op.name] = fn end
      methods[op.kind][op.name] = fn
    else
      local t = S
      for part in (op.kind .. "."):gmatch("([^.]+)%.") do
        if part ~= "S" then
          t[part] = t[part] or {}
          t = t[part]
        end
      end
      t[op.name] = fn
    end
  end
  -- every C operation belongs to a declaration (so none goes undocumented)
  local missing = {}
  for name in pairs(core) do
    if name:find(".", 1, true) and not claimed[name] then missing[#missing + 1] = name end
  end
  table.sort(missing)
  if #missing > 0 then error("registry: C functions without a declaration: " .. table.concat(missing, ", ")) end
  -- a missing method names the kinds that have it
  for id, t in pairs(methods) do
    setmetatable(t, { __index = function(_, name)
      if type(name) ~= "string" or name:match("^__") then return nil end
      local has = {}
      for _, k in ipairs(R.kinds) do
        if methods[k.id] and rawget(methods[k.id], name) and k.id ~= "Geometry" then has[#has + 1] = k.lua end
      end
      local names = {}
      for n in pairs(t) do names[#names + 1] = n end
      table.sort(names)
      local hint = suggest(name, names)
      core.error(string.format("strata.%s has no method '%s'%s", id, name,
        #has > 0 and (" (it is a method of " .. table.concat(has, " and ") .. ")")
        or hint and (" (did you mean '" .. hint .. "'?)") or ""))
    end })
    if id ~= "Geometry" then core.set_methods(id, t) end
  end
  R.methods = methods
end

-- ---------------------------------------------------------------------------
-- help, reference and stubs: all made from the declarations
-- ---------------------------------------------------------------------------
local function lua_literal(v)
  if type(v) == "string" then return string.format("%q", v) end
  if type(v) == "table" then
    local parts = {}
    for i = 1, #v do parts[i] = lua_literal(v[i]) end
    return "{" .. table.concat(parts, ", ") .. "}"
  end
  if type(v) == "number" then return num_text(v) end
  return tostring(v)
end
R.literal = lua_literal

local function default_text(o)
  if o.default ~= nil then return lua_literal(o.default) end
  if o.required then return "required" end
  return o.default_doc or "none"
end

local function type_text(o)
  local t = type_doc[o.type] or o.type
  if o.type:match("^vec") then
    local n = tonumber(o.type:sub(4))
    t = string.format("{%d %s}", n, o.integer and "integers" or "numbers")
    if not o.no_scalar then t = (o.integer and "integer" or "number") .. "|" .. t end
  end
  return t
end
R.type_text = type_text

local function limits_text(o)
  if o.choices then return table.concat(o.choices, " \\| ") end
  local r = range_text(o)
  if o.min_count then r = (r ~= "" and r .. "; " or "") .. "at least " .. o.min_count end
  return r
end

-- the call as a recipe writes it
function R.signature(op)
  if op.signature then return op.signature end
  local head = op.display
  local args = {}
  for _, a in ipairs(op.args) do
    args[#args + 1] = (a.optional or a.default ~= nil) and ("[" .. a.name .. "]") or a.name
  end
  local opts
  if op.options then
    local parts = {}
    for _, o in ipairs(op.options) do
      if o.name ~= op.array_part then
        parts[#parts + 1] = o.name .. " = " .. (o.default ~= nil and lua_literal(o.default)
          or o.default_doc or (o.required and "required" or "nil"))
      end
    end
    if op.array_part then table.insert(parts, 1, op.array_part .. "...") end
    opts = "{" .. table.concat(parts, ", ") .. "}"
  end
  if #args == 0 and opts then return head .. opts end
  if opts then args[#args + 1] = "[" .. opts .. "]" end
  return head .. "(" .. table.concat(args, ", ") .. ")"
end

local function returns_text(op)
  local r = {}
  for _, x in ipairs(op.returns) do r[#r + 1] = x[1] end
  return #r > 0 and table.concat(r, ", ") or "nothing"
end

local function by_kind()
  local groups = {}
  for _, op in ipairs(ops) do
    groups[op.kind] = groups[op.kind] or {}
    table.insert(groups[op.kind], op)
  end
  for _, list in pairs(groups) do table.sort(list, function(a, b) return a.name < b.name end) end
  return groups
end

local function wrap_text(text, width, indent)
  local out, line = {}, indent
  for word in text:gmatch("%S+") do
    if #line + #word + 1 > width and line ~= indent then out[#out + 1] = line; line = indent end
    line = line == indent and (line .. word) or (line .. " " .. word)
  end
  if line ~= indent then out[#out + 1] = line end
  return table.concat(out, "\n")
end

-- paragraphs wrapped; list items ("- ", "* ", "1. ") and table rows keep their own lines
local function paragraphs(text, width, indent)
  local out = {}
  for para in (text .. "\n\n"):gmatch("(.-)\n%s*\n") do
    if para:match("%S") then
      local items, cur = {}, nil
      for line in (para .. "\n"):gmatch("(.-)\n") do
        if line:match("^%s*[-*] ") or line:match("^%s*%d+%. ") or line:match("^%s*|") or not cur then
          cur = { line }
          items[#items + 1] = cur
        else
          cur[#cur + 1] = line
        end
      end
      local wrapped = {}
      for _, item in ipairs(items) do
        local first = table.concat(item, " ")
        local bullet = first:match("^(%s*[-*] )") or first:match("^(%s*%d+%. )")
        if first:match("^%s*|") then wrapped[#wrapped + 1] = indent .. first
        elseif bullet then
          local body = wrap_text(first:sub(#bullet + 1), width, indent .. string.rep(" ", #bullet))
          wrapped[#wrapped + 1] = indent .. bullet .. body:sub(#indent + #bullet + 1)
        else wrapped[#wrapped + 1] = wrap_text(first, width, indent) end
      end
      out[#out + 1] = table.concat(wrapped, "\n")
    end
  end
  return table.concat(out, "\n\n")
end

-- `strata help`: every operation by kind, one line each
function R.help_index()
  local lines = { "strata " .. core.version .. ": operations by kind (strata help NAME for one, e.g. strata help mesh:displace)", "" }
  local groups = by_kind()
  for _, k in ipairs(R.kinds) do
    local list = groups[k.id]
    if list then
      lines[#lines + 1] = k.title .. (k.base and (" (also every " .. k.base .. " method)") or "")
      for _, op in ipairs(list) do
        local sum = op.summary:gsub("`", "")
        local body = wrap_text(sum, 100, string.rep(" ", 29))
        lines[#lines + 1] = string.format("  %-26s %s", op.display, body:sub(30))
      end
      lines[#lines + 1] = ""
    end
  end
  return table.concat(lines, "\n")
end

-- `strata help NAME`
function R.help(name)
  local found = R.find(name)
  if #found == 0 then
    local names = {}
    for _, op in ipairs(ops) do names[#names + 1] = op.display; names[#names + 1] = op.name end
    local hint = suggest(name, names)
    return nil, "no operation '" .. name .. "'" .. (hint and (" (did you mean '" .. hint .. "'?)") or "")
      .. "; `strata help` lists them"
  end
  if #found > 1 then
    local d = {}
    for _, op in ipairs(found) do d[#d + 1] = op.display end
    return nil, "'" .. name .. "' is " .. table.concat(d, ", ") .. ": name one"
  end
  local op = found[1]
  local L = {}
  L[#L + 1] = R.signature(op) .. "  ->  " .. returns_text(op)
  L[#L + 1] = ""
  L[#L + 1] = wrap_text(op.summary:gsub("`", ""), 78, "  ")
  if op.doc then L[#L + 1] = ""; L[#L + 1] = paragraphs((op.doc:gsub("`", ""):gsub("%*%*", "")), 78, "  ") end
  local function fields(title, list)
    if #list == 0 then return end
    L[#L + 1] = ""
    L[#L + 1] = title
    for _, o in ipairs(list) do
      local meta = { type_text(o) }
      meta[#meta + 1] = "default " .. default_text(o)
      if o.unit then meta[#meta + 1] = o.unit end
      local lim = limits_text(o):gsub("\\|", "|")
      if lim ~= "" then meta[#meta + 1] = lim end
      L[#L + 1] = string.format("  %-14s %s", o.name, table.concat(meta, "; "))
      L[#L + 1] = wrap_text(o.doc:gsub("`", ""), 78, "                 ")
    end
  end
  fields("arguments:", op.args)
  fields("options:", op.options or {})
  if #op.returns > 0 then
    L[#L + 1] = ""
    L[#L + 1] = "returns:"
    for _, r in ipairs(op.returns) do L[#L + 1] = string.format("  %-14s %s", r[1], (r[2]:gsub("`", ""))) end
  end
  if op.example then
    L[#L + 1] = ""
    L[#L + 1] = "example:"
    for line in (op.example .. "\n"):gmatch("(.-)\n") do L[#L + 1] = "  " .. line end
  end
  return table.concat(L, "\n") .. "\n"
end

local function md_escape(t) return (t:gsub("|", "\\|"):gsub("\n", " ")) end

-- the generated part of docs/lua-api.md
function R.reference()
  local out = {}
  local groups = by_kind()
  for _, k in ipairs(R.kinds) do
    local list = groups[k.id]
    if list then
      out[#out + 1] = "### " .. k.title
      out[#out + 1] = ""
      if k.base then
        out[#out + 1] = "Every " .. k.base .. " method works here too."
        out[#out + 1] = ""
      end
      for _, op in ipairs(list) do
        out[#out + 1] = "#### `" .. R.signature(op) .. "`"
        out[#out + 1] = ""
        out[#out + 1] = op.summary
        if op.doc then out[#out + 1] = ""; out[#out + 1] = op.doc end
        out[#out + 1] = ""
        local rows = {}
        for _, a in ipairs(op.args) do rows[#rows + 1] = { a, "argument" } end
        for _, o in ipairs(op.options or {}) do rows[#rows + 1] = { o, "option" } end
        if #rows > 0 then
          out[#out + 1] = "| name | type | default | unit | range | meaning |"
          out[#out + 1] = "|---|---|---|---|---|---|"
          for _, r in ipairs(rows) do
            local o = r[1]
            out[#out + 1] = string.format("| `%s`%s | %s | %s | %s | %s | %s |", o.name,
              r[2] == "argument" and " (argument)" or "", md_escape(type_text(o)),
              md_escape(default_text(o)), o.unit or "", limits_text(o), md_escape(o.doc))
          end
          out[#out + 1] = ""
        end
        if #op.returns > 0 then
          local r = {}
          for _, x in ipairs(op.returns) do r[#r + 1] = x[1] .. ": " .. x[2] end
          out[#out + 1] = "Returns " .. table.concat(r, "; ") .. "."
          out[#out + 1] = ""
        end
        if op.example then
          out[#out + 1] = "```lua"
          out[#out + 1] = op.example
          out[#out + 1] = "```"
          out[#out + 1] = ""
        end
      end
    end
  end
  return table.concat(out, "\n")
end

-- LuaCATS annotations for lua-language-server (`strata stubs DIR`)
function R.stubs()
  local out = {
    "---@meta strata",
    "-- strata " .. core.version .. ": type annotations for lua-language-server, generated by `strata stubs`",
    "-- from the operation registry. Do not edit: regenerate. See docs/lua-api.md.",
    "",
  }
  local function fieldtype(o)
    if o.type:match("^vec") then
      local e = o.integer and "integer" or "number"
      return o.no_scalar and (e .. "[]") or (e .. "|" .. e .. "[]")
    end
    return lua_type[o.type] or "any"
  end
  local function ret_type(op, r)
    local t = lua_type[r[1]] or (r[1]:match("^strata%.") and r[1]) or r[1]
    -- a Geometry method returning geometry returns the kind it was called on
    if op.kind == "Geometry" and r[1] == "Geometry" then t = "T" end
    if r[2]:find("or nil", 1, true) then t = t .. "?" end
    return t
  end
  local function comment(text)
    for line in (text .. "\n"):gmatch("(.-)\n") do out[#out + 1] = "---" .. line end
  end
  local groups = by_kind()
  local ops_of = {
    "---@operator add(strata.Array|number|number[]): strata.Array",
    "---@operator sub(strata.Array|number|number[]): strata.Array",
    "---@operator mul(strata.Array|number|number[]): strata.Array",
    "---@operator div(strata.Array|number|number[]): strata.Array",
    "---@operator pow(strata.Array|number|number[]): strata.Array",
    "---@operator unm: strata.Array",
    "---@operator len: integer",
  }
  local classes = {
    { "Geometry", "strata.Geometry", nil, { "---@operator len: integer" } },
    { "Mesh", "strata.Mesh", "strata.Geometry" },
    { "Points", "strata.Points", "strata.Geometry" }, { "Curve", "strata.Curve", "strata.Geometry" },
    { "Volume", "strata.Volume" }, { "Array", "strata.Array", nil, ops_of },
  }
  out[#out + 1] = "---@class strata"
  out[#out + 1] = "---@field version string the runtime version"
  out[#out + 1] = "---@field output_dir string the final output folder"
  out[#out + 1] = "---@field sandboxed boolean true under --sandbox"
  out[#out + 1] = "---@field previewing boolean true when the run renders previews (--preview)"
  out[#out + 1] = "local S = {}"
  for _, k in ipairs(R.kinds) do
    if k.module and k.id ~= "S" then out[#out + 1] = k.id .. " = {}" end
  end
  out[#out + 1] = ""
  for _, c in ipairs(classes) do
    out[#out + 1] = "---@class " .. c[2] .. (c[3] and (" : " .. c[3]) or "")
    for _, line in ipairs(c[4] or {}) do out[#out + 1] = line end
    out[#out + 1] = "local " .. c[1] .. " = {}"
    out[#out + 1] = ""
  end
  for _, k in ipairs(R.kinds) do
    for _, op in ipairs(groups[k.id] or {}) do
      local cls = (k.module and k.id or ("strata." .. k.id)) .. "." .. op.name .. ".opts"
      cls = cls:gsub("^S%.", "strata.")
      local required = false
      if op.options and #op.options > 0 then
        out[#out + 1] = "---@class " .. cls
        for _, o in ipairs(op.options) do
          if o.name ~= op.array_part then
            required = required or o.required
            local dflt = (o.required or o.doc:find("(default", 1, true)) and ""
              or (" (default " .. default_text(o) .. (o.unit and (", " .. o.unit) or "") .. ")")
            out[#out + 1] = string.format("---@field %s%s %s %s%s", o.name, o.required and "" or "?",
              fieldtype(o), md_escape(o.doc), dflt)
          end
        end
        if op.array_part then out[#out + 1] = "---@field [integer] " .. fieldtype(op.option_by_name[op.array_part]):gsub("%[%]$", "") end
      end
      comment(op.summary)
      local generic = false
      for _, r in ipairs(op.returns) do
        if op.kind == "Geometry" and r[1] == "Geometry" then generic = true end
      end
      if generic then
        out[#out + 1] = "---@generic T: strata.Geometry"
        out[#out + 1] = "---@param self T"
      end
      local params = {}
      if op.stub then
        for _, a in ipairs(op.stub) do
          out[#out + 1] = string.format("---@param %s %s %s", a[1], a[2], a[3])
          params[#params + 1] = a[1]:gsub("%?$", "")
        end
      else
        for _, a in ipairs(op.args) do
          out[#out + 1] = string.format("---@param %s%s %s %s", a.name, (a.optional or a.default ~= nil) and "?" or "",
            fieldtype(a), md_escape(a.doc))
          params[#params + 1] = a.name
        end
        if op.options then
          local t = #op.options > 0 and cls or "table"
          if op.shorthand then t = t .. "|" .. fieldtype(op.option_by_name[op.shorthand]) end
          out[#out + 1] = "---@param opts" .. (required and " " or "? ") .. t
          params[#params + 1] = "opts"
        end
      end
      for _, r in ipairs(op.returns) do
        out[#out + 1] = "---@return " .. ret_type(op, r) .. " # " .. md_escape(r[2])
      end
      local sep = k.module and "." or ":"
      out[#out + 1] = "function " .. k.id .. sep .. op.name .. "(" .. table.concat(params, ", ") .. ") end"
      out[#out + 1] = ""
    end
  end
  out[#out + 1] = "return S"
  return table.concat(out, "\n") .. "\n"
end

return R
