-- strata: the Lua standard library over the raw C module strata.core.
-- Recipes do `local S = require "strata"`. See docs/lua-api.md.
local core = require "strata.core"

local S = {}
S.version = core.version

local run = core.run()
local quiet = run.quiet

-- ---------------------------------------------------------------------------
-- messages
-- ---------------------------------------------------------------------------
function S.log(fmt, ...)
  if not quiet then io.stderr:write("[", run.name or "recipe", "] ", string.format(fmt, ...), "\n") end
end
S.warn = core.warn
S.error = core.error

-- ---------------------------------------------------------------------------
-- parameters: S.params{...} declares them with defaults; -p key.path=value and
-- --params files override them, checked against the default's type.
-- ---------------------------------------------------------------------------
local declared = nil
local R = require "strata.registry"
local function R_literal(v) return R.literal(v) end

local function sorted_keys(t)
  local keys = {}
  for k in pairs(t) do keys[#keys + 1] = k end
  table.sort(keys, function(a, b) return tostring(a) < tostring(b) end)
  return keys
end

local function leaves(t, prefix, out)
  for _, k in ipairs(sorted_keys(t)) do
    local v, name = t[k], prefix .. tostring(k)
    if type(v) == "table" then leaves(v, name .. ".", out) else out[#out + 1] = name end
  end
  return out
end

local function copy(t)
  local r = {}
  for k, v in pairs(t) do r[k] = type(v) == "table" and copy(v) or v end
  return r
end

-- a mistake on the command line (-p, --params): exit status 2 and no
-- traceback, as for any other bad command line (the host reads the flag)
local function usage_error(msg)
  run.usage_error = true
  core.error(msg)
end

local function did_you_mean(word, names)
  local hint = R.suggest(word, names)
  return hint and (" (did you mean '" .. hint .. "'?)") or ""
end

-- how a typed value (from a .lua or .json params file) reads in a message
local function shown(v)
  return type(v) == "string" and string.format("the string %q", v) or string.format("the %s %s", type(v), tostring(v))
end

-- A value from a .lua or .json file has its own type: it must be the
-- default's (a string "3" for a number is a mistake to point out, not to guess).
local function typed_value(default, v, key, origin)
  local kind = type(default)
  if kind == "table" or kind == "function" or kind == "userdata" or kind == "thread" then
    usage_error(string.format("parameter '%s' (%s) cannot be set from a parameters file (its default is a %s)", key, origin, kind))
  end
  if type(v) ~= kind then
    usage_error(string.format("parameter '%s' (%s): expected a %s, got %s", key, origin, kind, shown(v)))
  end
  if kind == "number" then
    if math.type(default) == "integer" and math.tointeger(v) then return math.tointeger(v) end
    return v + 0.0
  end
  return v
end

local function parse_value(default, text, key, origin, typed)
  if typed then return typed_value(default, text, key, origin) end
  local kind = type(default)
  if kind == "number" then
    -- any number, whatever the default's literal: `voxel = 1` still takes
    -- -p voxel=0.5 (an operation that needs a whole number says so itself)
    local v = tonumber(text)
    if v == nil or v ~= v or v == math.huge or v == -math.huge then
      usage_error(string.format("parameter '%s' (%s): expected a number, got '%s'", key, origin, text))
    end
    if math.type(default) == "integer" and math.tointeger(v) then return math.tointeger(v) end
    return v + 0.0
  elseif kind == "boolean" then
    if text == "true" or text == "1" or text == "yes" then return true end
    if text == "false" or text == "0" or text == "no" then return false end
    usage_error(string.format("parameter '%s' (%s): expected true or false (or yes/no, 1/0), got '%s'", key, origin, text))
  elseif kind == "string" then
    -- a value typed on the command line that names a file there is the
    -- shell's path: made absolute, so it does not resolve against the recipe's folder
    if origin:match("^%-p") or origin:match("^%-%-params") then
      local abs = core.abspath(text)
      if abs then return abs end
    end
    return text
  end
  usage_error(string.format("parameter '%s' cannot be set from the command line (its default is a %s)", key, kind))
end

local cache = require "strata.cache"

-- Outside the sandbox a recipe may open files with io.open: a stage's reads
-- and writes through it are tracked like strata's own (the stage cache keys
-- on what it read and replays what it wrote)
if io and io.open and not run.sandboxed then
  local open, reg = io.open, debug and debug.getregistry()
  io.open = function(path, mode, ...)
    if reg and cache.tracking() and type(path) == "string" then
      local list = reg[(mode and mode:find("[wa+]")) and "strata.writes" or "strata.reads"]
      if list then list[#list + 1] = core.abspath(path) or path end
    end
    return open(path, mode, ...)
  end
end

-- A read-only view that names unknown keys instead of returning nil. While a
-- stage runs, every value read through it is told to the stage cache (the
-- stage's key then holds the parameters it read, and only those).
local function freeze(t, prefix)
  local view = {}
  for k, v in pairs(t) do
    if type(v) == "table" then t[k] = freeze(v, prefix .. k .. ".") end
  end
  cache.param_view(view, prefix)
  local function told(k, v)
    if type(v) ~= "table" and cache.tracking() then cache.param_read(prefix .. tostring(k), v) end
    return v
  end
  return setmetatable(view, {
    __index = function(_, k)
      local v = t[k]
      if v == nil then
        local known = leaves(t, prefix, {})
        core.error(string.format("unknown parameter '%s%s'%s (known: %s)", prefix, tostring(k),
          did_you_mean(prefix .. tostring(k), known), table.concat(known, ", ")))
      end
      return told(k, v)
    end,
    __newindex = function(_, k)
      core.error(string.format("parameter '%s%s' is read-only: change it with -p", prefix, tostring(k)))
    end,
    __pairs = function()
      -- the table's keys are read too: a key added to the defaults re-runs the stage
      if cache.tracking() then cache.param_read(prefix .. "#keys", cache.key_list(t)) end
      return function(_, k)
        local nk, nv = next(t, k)
        if nk ~= nil then told(nk, nv) end
        return nk, nv
      end, t, nil
    end,
    __len = function()
      if cache.tracking() then
        cache.param_read(prefix .. "#len", #t)
        for i = 1, #t do told(i, t[i]) end
      end
      return #t
    end,
  })
end

function S.params(defaults)
  if type(defaults) ~= "table" then core.error("S.params expects a table of defaults") end
  if declared then core.error("S.params was already called; declare every parameter in one table") end
  local values = copy(defaults)
  local overrides = run.overrides or {}
  local origins = {} -- key -> where its value came from, for `strata params`
  for _, key in ipairs(sorted_keys(overrides)) do
    local ov = overrides[key]
    local node, parts = values, {}
    -- "list.2" addresses list[2]: a part that is a whole number is an index
    for part in string.gmatch(key, "[^.]+") do parts[#parts + 1] = math.tointeger(tonumber(part)) or part end
    for i = 1, #parts - 1 do
      if type(node) == "table" then node = node[parts[i]] else node = nil end
    end
    local leaf = nil -- (not `a and b or c`: a false default must survive)
    if type(node) == "table" then leaf = node[parts[#parts]] end
    if leaf == nil or type(leaf) == "table" then
      local known = leaves(values, "", {})
      usage_error(string.format("unknown parameter '%s' (from %s)%s; known parameters: %s", key, ov.origin,
        did_you_mean(key, known), table.concat(known, ", ")))
    end
    node[parts[#parts]] = parse_value(leaf, ov.value, key, ov.origin, ov.typed)
    -- "-p seed=3" is shown as -p: the value is in its own column
    origins[table.concat(parts, ".")] = ov.origin:match("^%-p ") and "-p" or ov.origin
  end
  declared = values
  if run.params_only then S._list_params(defaults, values, origins) end
  return freeze(values, "")
end

-- `strata params RECIPE`: every parameter, its default, type and the comment
-- beside it in the recipe, then stop before any stage runs.
local function param_comments(file, first_line)
  local comments = {}
  local f = file and io and io.open(file, "r")
  if not f then return comments end
  local n, depth, stack = 0, 0, {}
  for line in f:lines() do
    n = n + 1
    if n >= first_line then
      local code, comment = line:match("^(.-)%s*%-%-%s*(.-)%s*$")
      code = code or line
      for key, rest in code:gmatch("([%a_][%w_]*)%s*=%s*([^,]*)") do
        local path = table.concat(stack, ".") .. (#stack > 0 and "." or "") .. key
        if comment and comment ~= "" then comments[path] = comment end
        if rest:match("^{") and not rest:match("}") then stack[#stack + 1] = key end
      end
      for c in code:gmatch("[{}]") do
        if c == "{" then depth = depth + 1 else
          depth = depth - 1
          if depth >= 1 and #stack >= depth then stack[#stack] = nil end
        end
      end
      if depth <= 0 and n > first_line then break end
      if depth <= 0 and code:match("}") then break end
    end
  end
  f:close()
  return comments
end

function S._list_params(defaults, values, origins)
  origins = origins or {}
  local where = core.where()
  local file, line = where:match("^(.*):(%d+)$")
  local comments = param_comments(file, tonumber(line) or 1)
  local names = leaves(values, "", {})
  local rows = {}
  for _, name in ipairs(names) do
    local v, d = values, defaults
    for part in name:gmatch("[^.]+") do
      local k = math.tointeger(tonumber(part)) or part
      v, d = v[k], d[k]
    end
    local parent = name:match("^(.*)%.[^.]+$")
    local from = origins[name] or ""
    -- a value set to what the default is still shows, with where it was set
    rows[#rows + 1] = { name, type(d), R_literal(d), (v ~= d or from ~= "") and R_literal(v) or "", from,
      comments[name] or (parent and comments[parent]) or "" }
  end
  local out = { string.format("%s declares %d parameters (set them with -p NAME=VALUE or --params FILE):",
    run.recipe or "recipe", #rows) }
  -- columns as wide as their widest cell; VALUE and FROM only when something is set
  local heads = { "NAME", "TYPE", "DEFAULT", "VALUE", "FROM" }
  local w = { 4, 4, 7, 0, 0 }
  for _, r in ipairs(rows) do for k = 1, 5 do w[k] = math.max(w[k], #r[k]) end end
  local cols = {}
  for k = 1, 5 do
    if w[k] > 0 then cols[#cols + 1] = k; w[k] = math.max(w[k], #heads[k]) end
  end
  local function line(r)
    local cells = {}
    for _, k in ipairs(cols) do cells[#cells + 1] = string.format("%-" .. w[k] .. "s", r[k]) end
    cells[#cells + 1] = r[6]
    return (("  " .. table.concat(cells, "  ")):gsub("%s+$", ""))
  end
  out[#out + 1] = line { heads[1], heads[2], heads[3], heads[4], heads[5], "COMMENT" }
  for _, r in ipairs(rows) do out[#out + 1] = line(r) end
  io.stdout:write(table.concat(out, "\n"), "\n")
  error(run.params_sentinel, 0) -- the host's sentinel: stop here, successfully
end

-- ---------------------------------------------------------------------------
-- stages: a named step of the recipe, run through the stage cache
-- (lua/strata/cache.lua) unless the run has none (--no-cache)
-- ---------------------------------------------------------------------------
-- a parameter's current value by its path ("detail.rock", "list.2")
local function param_value(path)
  local v = declared
  local shape = path:match("#(%a+)$")
  if shape then path = path:sub(1, -#shape - 2) end
  for part in path:gmatch("[^.]+") do
    if type(v) ~= "table" then return nil end
    v = v[math.tointeger(tonumber(part)) or part]
  end
  if shape == "keys" then return type(v) == "table" and cache.key_list(v) or nil end
  if shape == "len" then return type(v) == "table" and #v or nil end
  return v
end

local replay_effect -- set with the previews below

local stage_names = {}
local stage_depth = 0
function S.stage(name, inputs, fn)
  if run.params_only then -- `strata params`: the recipe declared none before its first stage
    io.stdout:write(string.format("%s declares no parameters (S.params) before its first stage\n", run.recipe))
    error(run.params_sentinel, 0)
  end
  if type(name) ~= "string" or name == "" then core.error("S.stage: the first argument is the stage name") end
  if fn == nil then fn, inputs = inputs, {} end
  if type(fn) ~= "function" then core.error("S.stage '" .. name .. "': the last argument must be a function") end
  if stage_names[name] then core.error("S.stage: a stage named '" .. name .. "' already exists") end
  stage_names[name] = true
  if type(inputs) ~= "table" then core.error("S.stage '" .. name .. "': the inputs must be a list") end
  local results, took, load_s
  if cache.enabled and stage_depth == 0 then
    -- a stage inside a stage is part of its enclosing stage's work
    stage_depth = stage_depth + 1
    local _ <close> = setmetatable({}, { __close = function() stage_depth = stage_depth - 1 end })
    results, took, load_s = cache.stage(name, inputs, fn, replay_effect, param_value, S.log)
  else
    local t0 = core.now()
    results = table.pack(fn(table.unpack(inputs, 1, inputs.n or #inputs)))
    took = core.now() - t0
  end
  if took == "cached" then S.log("stage %-10s cached (%.3f s to load)", name, load_s)
  else S.log("stage %-10s %.3f s", name, took) end
  return table.unpack(results, 1, results.n)
end

-- ---------------------------------------------------------------------------
-- outputs: S.out(name) is a path in this run's output folder. Files go to a
-- staging folder first and are moved into place when the whole recipe has
-- succeeded, so a failing run leaves the previous outputs untouched.
-- ---------------------------------------------------------------------------
function S.out(name)
  if type(name) ~= "string" or name == "" or name:sub(1, 1) == "/" or name:find("%.%.") then
    core.error("S.out: expected a relative file name inside the output folder, got " .. tostring(name))
  end
  local dir = name:match("^(.*)/[^/]*$")
  if dir then core.mkdirs(run.staging .. "/" .. dir) end
  return run.staging .. "/" .. name
end
-- a relative path a recipe saves to is a file of its outputs (staged)
R.output_path = function(path)
  if path:find("%.%.") then core.error("expected a file name inside the output folder, got " .. path) end
  return S.out(path)
end
-- S.previewing: true when the run renders previews (--preview): skip work
-- only views need. S.sandboxed: true in the sandbox (--sandbox): a library can
-- tell what it may do (no io, os or debug; files only through strata).
-- S.output_dir: the output folder. Served through S's metatable, so a stage
-- that reads one depends on it (its cache entries are per value) and a stage
-- that does not, not.
local run_values = { previewing = run.preview and true or false, output_dir = run.out,
                     sandboxed = run.sandboxed and true or false }
setmetatable(S, { __index = function(_, k)
  local v = run_values[k]
  if v ~= nil and cache.tracking() then cache.param_read("@" .. k, v) end
  return v
end })

-- Previews: S.preview and S.view check their arguments when called (a typo
-- fails on every run, not only with --preview) and keep what they will render
-- only when the run previews. They keep the geometry itself (a copy-on-write
-- clone), so closing or dropping the recipe's object does not break the image.
-- the sun's elevation and a false-colour range, which one option's min/max cannot say
local function check_preview(o)
  if o.sun and (o.sun[2] < 0 or o.sun[2] > 90) then
    return string.format("option 'sun'[2] (the elevation) must be from 0 to 90 degrees, got %s", R.literal(o.sun[2]))
  end
  if o.range and not (o.range[1] < o.range[2]) then
    return string.format("option 'range' must be {low, high} with low < high, got {%s, %s}", R.literal(o.range[1]), R.literal(o.range[2]))
  end
end

local preview_op = R.op {
  kind = "S", name = "preview", raw = true,
  summary = "Chooses the meshes --preview renders into preview.png (without it, every mesh the recipe saved).",
  doc = [[Call it once with the meshes and, last, an optional table of options.
Instances (a `strata.Points` from `S.scatter` or `curve:place`) are drawn as
their default proxies (`p:proxies{}`); pass `p:proxies{styles = ...}` for
shapes and sizes per asset. Without `--preview` the call only checks its
arguments.

Shading: the vertex colour `Cd` (when `colour`), lit by a sun with ray-traced
shadows and by the sky (a hemisphere light: sky blue from above, a darker
ground bounce from below) darkened by the mesh's ambient occlusion attribute
(`ao`), then `exposure` and a filmic tone curve (Narkowicz's ACES fit); 4
fixed samples per pixel, no blur or denoising, and the same bytes for any
`--threads`. Meshes without the AO attribute get `sky_rays` short occlusion
rays per sample instead (noisy up close: that is the honest estimate).

Angles: `azimuth` is measured around +Y from +Z toward +X (azimuth 0 looks
from +Z toward -Z with +X to the right; 90 looks from +X), `elevation` above
the horizon. The sun's `{azimuth, elevation}` use the same convention and say
where the light comes from: `sun = {0, 45}` lights faces turned to +Z.

Framing: the camera's position is the nearest from which the projection of
every triangle fits the image (96 % of its width or height, whichever is
tighter), so the level fills the frame. `target` and `distance` override it.
`view = "map"` is an orthographic view straight down, +X to the right and -Z
up, framing the level's X and Z extent (centred on `target`'s x and z when
given; the angles, `distance` and `fov` do not apply).

False colour: `false_colour = "NAME"` shows a float point, vertex or face
attribute (the first component; at least one mesh must have it) through the
viridis ramp, dark purple at `range[1]` through blue, teal and green to yellow
at `range[2]`, clamped beyond; the range defaults to the attribute's min and
max over the drawn triangles and is written to the log. `"slope"` is built in:
the angle between the normal and +Y in degrees (0 flat, 90 a wall, more an
overhang; range 0 to 90 unless given). The colours are unlit except for a
relief factor (0.7 to 1 with the sun, no shadows), so a face turned to the sun
shows the ramp's colour exactly; meshes without the attribute are dark grey,
NaN or infinite values magenta.]],
  signature = "S.preview(mesh, ... [, {width = 1280, height = 720, azimuth = 35, elevation = 35, ...}])",
  stub = { { "...", "strata.Mesh|strata.Points|strata.Mesh[]|strata.preview.opts", "meshes or instances (or lists of them), then the options" } },
  options = {
    { "width", "integer", 1280, min = 1, max = 8192, unit = "pixels", doc = "image width" },
    { "height", "integer", 720, min = 1, max = 8192, unit = "pixels", doc = "image height" },
    { "view", "string", "perspective", choices = { "perspective", "map" },
      doc = "`perspective`: a camera around the level; `map`: orthographic from straight above, +X right and -Z up" },
    { "azimuth", "number", 35, unit = "degrees",
      doc = "camera direction around +Y, from +Z toward +X: the side the camera looks from (0 is a direction like any other, not the default)" },
    { "elevation", "number", 35, min = -89, max = 89, unit = "degrees", doc = "camera height above the horizon" },
    { "fov", "number", 40, gt = 1, lt = 170, unit = "degrees", doc = "vertical field of view of the perspective camera" },
    { "target", "vec3", nil, no_scalar = true, unit = "m", default_doc = "framed",
      doc = "the point the camera looks at `{x, y, z}`; absent, the camera frames the level" },
    { "distance", "number", nil, gt = 0, unit = "m", default_doc = "framed",
      doc = "camera to target; absent, the nearest distance from which the whole level fits" },
    { "sun", "vec2", nil, no_scalar = true, unit = "degrees", default_doc = "beside the camera",
      doc = "where the sunlight comes from, `{azimuth, elevation}`: azimuth from +Z toward +X as the camera's, elevation 0 to 90; absent, 70 degrees left of the camera's azimuth and 35 up (map view: 225 and 45, from the image's upper left)" },
    { "exposure", "number", 0, min = -10, max = 10, unit = "stops", doc = "brightness: light times 2^exposure before tone mapping (+1 is twice as bright)" },
    { "ao", "string", "ao", doc = "the ambient occlusion attribute (float, point, vertex or face; 1 open, 0 closed) that darkens the sky light; `\"\"` uses none" },
    { "sky_rays", "integer", 2, min = 0, max = 64,
      doc = "occlusion rays per sample (4 samples a pixel) toward the sky on meshes without the `ao` attribute, 3 % of the level's diagonal long; 0 for none" },
    { "false_colour", "string", nil, default_doc = "shaded",
      doc = "show this float point, vertex or face attribute (or `\"slope\"`, degrees from the normals) through the viridis ramp instead of shading" },
    { "range", "vec2", nil, no_scalar = true, default_doc = "the attribute's min and max (slope: 0 to 90)",
      doc = "`{low, high}` of the false-colour ramp: low is dark purple, high yellow, values beyond are clamped" },
    { "colour", "boolean", true, doc = "shade by the vertex or point colour `Cd` when present" },
  },
  check = check_preview,
  returns = {},
  example = 'S.preview(level, trees, { azimuth = 120, elevation = 25, sun = { 200, 30 }, exposure = 0.5 })',
}

-- false_colour must name "slope" or a float point, vertex or face attribute of
-- one of the meshes: a typo fails when S.preview or S.view is called
local function check_false_colour(first, meshes, name)
  if name == nil or name == "slope" then return end
  local names, seen = {}, {}
  for _, m in ipairs(meshes) do
    for _, a in ipairs(m:attributes()) do
      if a.type == "float" and (a.class == "point" or a.class == "vertex" or a.class == "face") then
        if a.name == name then return end
        if not seen[a.name] and a.name ~= "P" then seen[a.name] = true; names[#names + 1] = a.name end
      end
    end
  end
  table.sort(names)
  local hint = R.suggest(name, names)
  core.error(string.format("%s: option 'false_colour' must name \"slope\" or a float point, vertex or face attribute of the meshes, got %q%s (they have: %s)",
    first, name, hint and (" (did you mean '" .. hint .. "'?)") or "", #names > 0 and table.concat(names, ", ") or "none"))
end

local function preview_args(op, first, ...)
  local meshes, opts = {}, nil
  local n = select("#", ...)
  for i = 1, n do
    local v = select(i, ...)
    if type(v) == "table" and core.typeof(v) == nil and core.typeof(v[1]) == nil then
      if i ~= n then core.error(string.format("%s: the options table must come last (argument %d of %d)", first, i, n)) end
      opts = v
    elseif core.typeof(v) == "Mesh" or core.typeof(v) == "Points" then -- instances are drawn as proxies
      meshes[#meshes + 1] = v
    elseif type(v) == "table" and (core.typeof(v[1]) == "Mesh" or core.typeof(v[1]) == "Points") then -- a list
      for j = 1, #v do
        if core.typeof(v[j]) ~= "Mesh" and core.typeof(v[j]) ~= "Points" then
          core.error(string.format("%s: argument %d[%d] must be a strata.Mesh or strata.Points, got %s", first, i, j, type(v[j])))
        end
        meshes[#meshes + 1] = v[j]
      end
    else
      core.error(string.format("%s: argument %d must be a strata.Mesh or strata.Points (or the options table, last), got %s", first, i,
        core.typeof(v) and ("a strata." .. core.typeof(v)) or type(v)))
    end
  end
  local parsed = R.parse(op, opts)
  local drawn = {} -- instances are drawn as proxies, which do not carry their attributes
  for _, m in ipairs(meshes) do if core.typeof(m) == "Mesh" then drawn[#drawn + 1] = m end end
  check_false_colour(first, drawn, parsed.false_colour)
  return meshes, parsed
end

-- instances (strata.Points from S.scatter) become their default proxies
local function keep(meshes)
  local kept = {}
  for i, m in ipairs(meshes) do kept[i] = core._retain(core.typeof(m) == "Points" and m:proxies {} or m) end
  return kept
end

local preview_meshes, preview_opts = {}, nil
preview_op.lua = function(...)
  if cache.tracking() then cache.param_read("@previewing", run.preview and true or false) end
  local meshes, opts = preview_args(preview_op, "S.preview", ...)
  if #meshes == 0 then core.error("S.preview: no mesh to render") end
  if run.preview then
    local kept = keep(meshes)
    for _, m in ipairs(kept) do preview_meshes[#preview_meshes + 1] = m end
    preview_opts = opts
    if cache.tracking() then cache.effect { kind = "preview", meshes = kept, opts = opts } end
  end
end

local views, view_names = {}, {}
local view_op = R.op {
  kind = "S", name = "view", raw = true,
  summary = "An extra preview image name.png, rendered with --preview only (a close-up of a detail, say).",
  doc = [[Names are letters, digits, `_` and `-`, unique, and not `preview`. Pass a
cropped mesh for a close-up. Options as for `S.preview`. Wrap work only a view
needs in `if S.previewing then ... end`.]],
  signature = "S.view(name, mesh, ... [, opts])",
  stub = { { "name", "string", "the image's name" },
           { "...", "strata.Mesh|strata.Points|strata.Mesh[]|strata.preview.opts", "meshes or instances (or lists of them), then the options" } },
  options = preview_op.options,
  check = check_preview,
  returns = {},
  example = 'S.view("arch", level:crop { min = { -20, -20 }, max = { 20, 20 } }, { elevation = 10 })',
}
view_op.lua = function(name, ...)
  if cache.tracking() then cache.param_read("@previewing", run.preview and true or false) end
  if type(name) ~= "string" or not name:match("^[%w_%-]+$") then
    core.error("S.view: the first argument is the image's name (letters, digits, _ and -), got " .. tostring(name))
  end
  if name == "preview" then core.error("S.view: 'preview' is the main preview's name (S.preview); pick another") end
  if view_names[name] then core.error("S.view: a view named '" .. name .. "' already exists") end
  view_names[name] = true
  local meshes, opts = preview_args(view_op, "S.view '" .. name .. "'", ...)
  if #meshes == 0 then core.error("S.view '" .. name .. "': no mesh to render") end
  if run.preview then
    views[#views + 1] = { name = name, meshes = keep(meshes), opts = opts }
    if cache.tracking() then cache.effect { kind = "view", name = name, meshes = views[#views].meshes, opts = opts } end
  end
end

-- a preview or view a cached stage asked for, issued again on a hit
replay_effect = function(e)
  if e.kind == "saved" then
    core._remember(e.mesh)
  elseif e.kind == "preview" then
    for _, m in ipairs(e.meshes) do preview_meshes[#preview_meshes + 1] = m end
    preview_opts = e.opts
  elseif e.kind == "view" then
    if view_names[e.name] then core.error("S.view: a view named '" .. e.name .. "' already exists") end
    view_names[e.name] = true
    views[#views + 1] = { name = e.name, meshes = e.meshes, opts = e.opts }
  end
end

function S._finish()
  local overrides = run.overrides or {}
  if declared == nil and next(overrides) ~= nil then
    local key = sorted_keys(overrides)[1]
    error(string.format("%s: unknown parameter '%s': the recipe declares no parameters (S.params)",
      run.recipe, key), 0)
  end
  if run.preview then
    -- what the camera chose (to pin it with target and distance) and the false-colour range
    local function chosen(r, o)
      local t = r.target
      local text = o.view == "map" and string.format("map centre {%.1f, %.1f}", t[1], t[3])
        or string.format("target {%.1f, %.1f, %.1f}, distance %.1f m", t[1], t[2], t[3], r.distance)
      if r.range then text = text .. string.format("; false colour '%s' %.4g .. %.4g", o.false_colour, r.range[1], r.range[2]) end
      return text
    end
    local meshes = #preview_meshes > 0 and preview_meshes or core.saved()
    if #meshes == 0 then
      core.warn("--preview: the recipe saved no mesh and called no S.preview; no preview.png")
    else
      local t0 = core.now()
      local o = preview_opts or R.parse(preview_op, nil)
      local r = core.preview(run.staging .. "/preview.png", meshes, o)
      S.log("preview    %.3f s (%s)", core.now() - t0, chosen(r, o))
    end
    for _, v in ipairs(views) do
      local t0 = core.now()
      local r = core.preview(run.staging .. "/" .. v.name .. ".png", v.meshes, v.opts)
      S.log("view %-6s %.3f s (%s)", v.name, core.now() - t0, chosen(r, v.opts))
    end
  end
end

-- ---------------------------------------------------------------------------
-- geometry and volumes
-- ---------------------------------------------------------------------------
-- ---------------------------------------------------------------------------
-- the registry: every operation declared in lua/strata/ops_*.lua (loaded in
-- name order, so the reference's order does not depend on table order)
-- ---------------------------------------------------------------------------
-- the run functions above, declared like every other operation (help, the
-- reference and the stubs list them); raw: they check their own arguments
R.op { kind = "S", name = "params", raw = true, lua = S.params,
  summary = "Declares the recipe's parameters with their defaults and returns a read-only view of their values.",
  doc = [[Call it once, with every parameter in one table (nested tables allowed).
`-p key.path=value` and `--params FILE` override them, checked against the
default's type: a number takes any number (`voxel = 1` accepts `-p voxel=0.5`),
a boolean takes true/false/yes/no/1/0, a string any text (a value naming a file
on the command line is made absolute, so it is the shell's path). Reading an
unknown key of the view is an error naming the known ones; the view works
wherever a table is expected (options, lists, vectors). `strata params RECIPE`
lists them with the comment written beside each.]],
  args = { { "defaults", "table", doc = "{name = default, group = {name = default}, ...}" } },
  returns = { { "table", "the read-only view of the values" } },
  example = "local P = S.params { seed = 7, voxel = 0.5, track = { width = 10 } }",
}
R.op { kind = "S", name = "stage", raw = true, lua = S.stage,
  summary = "Runs one named step of the recipe, reports its time and returns its results.",
  doc = "Stage names are unique. `inputs` (a list) are passed to `fn` as arguments.",
  signature = "S.stage(name, [inputs,] fn)",
  stub = { { "name", "string", "the stage's name" }, { "inputs_or_fn", "any[]|fun(...): ...", "inputs (a list), or the work" },
           { "fn?", "fun(...): ...", "the work, when inputs are given" } },
  args = {
    { "name", "string", doc = "the stage's name" },
    { "inputs", "list", optional = true, doc = "values passed to fn" },
    { "fn", "function", doc = "the work" },
  },
  returns = { { "any", "what fn returns" } },
  example = 'local ground = S.stage("terrain", function() return S.grid { size = 200 } end)',
}
R.op { kind = "S", name = "out", raw = true, lua = S.out,
  summary = "The path of a file in this run's output folder (staged until the whole recipe succeeds).",
  doc = "The name may contain `/` (folders are made); `..` and absolute names are refused.",
  args = { { "name", "string", doc = "a relative file name" } },
  returns = { { "string", "the path to write" } },
  example = 'ground:save(S.out "terrain.glb")',
}
R.op { kind = "S", name = "log", raw = true, lua = S.log,
  summary = "Prints `[recipe] message` to stderr (not with --quiet); arguments as string.format's.",
  signature = "S.log(fmt, ...)",
  stub = { { "fmt", "string", "a string.format format" }, { "...", "any", "its values" } },
  args = { { "fmt", "string", doc = "a string.format format" } },
  returns = {},
  example = 'S.log("%d faces", m:face_count())',
}
R.op { kind = "S", name = "warn", raw = true, lua = S.warn,
  summary = "A warning on stderr, prefixed with the recipe's file:line.",
  args = { { "message", "string", doc = "the warning" } },
  returns = {},
  example = 'S.warn "the arch misses the terrain"',
}
R.op { kind = "S", name = "error", raw = true, lua = S.error,
  summary = "Raises an error prefixed with the recipe's file:line (the run stops, no outputs are written).",
  args = { { "message", "string", doc = "the error" } },
  returns = {},
  example = 'if P.size <= 0 then S.error "size must be positive" end',
}

R.recipe_dir = run.recipe and run.recipe:match("^(.*)/[^/]*$") or "."
local op_modules = {}
for name in pairs(package.preload) do
  if name:match("^strata%.ops_") then op_modules[#op_modules + 1] = name end
end
table.sort(op_modules)
for _, name in ipairs(op_modules) do require(name) end
R.install(S)

return S
