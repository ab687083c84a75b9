-- The stage cache (issue 15). S.stage(name, inputs, fn) asks it for a stored
-- result before running fn, and stores what fn returned afterwards.
--
-- A stage's key has two parts.
--  * Known before it runs: the runtime build (a hash of the strata binary),
--    the stage's name, the stage function itself
--    (the source text of it and of every Lua function it reaches through its
--    upvalues, and the values of those upvalues: numbers, strings, tables,
--    the content of meshes and volumes) and the stage's inputs (their
--    producing stage's key, or their content). This is the folder of the
--    stage's entries.
--  * Known only once it has run: the parameters it read (tracked through the
--    S.params view: path and value; S.previewing, S.preview and S.view count
--    as reading "@previewing") and the files it loaded (path and content
--    hash). Each entry records them; an entry is taken when every parameter
--    it read has the same value now and every file it read the same bytes.
-- An entry holds the results (tables, numbers, strings, booleans, meshes,
-- points, curves, volumes; shared objects stay shared), the files the stage
-- wrote into the outputs, and the previews it asked for, and replays all of
-- them. Its checksum is verified before anything is used: a damaged or
-- truncated entry is removed and the stage recomputed. Entries are written
-- whole to a temporary and renamed, so two runs sharing a cache never read a
-- half-written one. After each store the least recently used entries go until
-- the cache is under its cap (--cache-size, default 4 GiB).
--
-- Not tracked: globals (_ENV) a stage function reads (use locals), and Lua
-- random state. A result the cache cannot store (a function, a coroutine, a
-- table with a metatable, an Array) makes the stage run every time, with a
-- note saying why.
local core = require "strata.core"
local debug = debug
-- the primitives (runtime/lua/l_cache.c) are not in strata.core, which a
-- sandboxed recipe can require: only the library reaches the registry
local C = debug and debug.getregistry()["strata.cache_fns"] or {}

local M = {}
local run = core.run()
local root = run.cache
M.enabled = root ~= nil and debug ~= nil

local MAGIC, VERSION = "SSTG", 3

-- ---------------------------------------------------------------------------
-- tracking: a stack of the stages running now (the innermost is the cached one)
-- ---------------------------------------------------------------------------
local active = {}
local param_views = setmetatable({}, { __mode = "k" })  -- S.params views -> their prefix
local produced = setmetatable({}, { __mode = "k" })     -- a stage's objects -> "key/index"

function M.tracking() return #active > 0 end

local function literal(v)
  local t = type(v)
  if t == "number" then
    return math.type(v) == "integer" and string.format("i%d", v) or string.format("f%.17g", v)
  elseif t == "string" then return "s" .. (string.format("%q", v):gsub("\\\n", "\\n")) -- one line
  else return (t == "boolean" and (v and "T" or "F")) or t end
end

function M.param_view(view, prefix) param_views[view] = prefix end

-- a table's keys as one sorted text (a parameter table's shape)
function M.key_list(t)
  local keys = {}
  for k in pairs(t) do keys[#keys + 1] = literal(k) end
  table.sort(keys)
  return table.concat(keys, ",")
end

-- a parameter's value read during a stage
function M.param_read(path, value)
  local lit = literal(value)
  for _, rec in ipairs(active) do rec.params[path] = lit end
end

-- a preview or view asked for during a stage, replayed on a cache hit
function M.effect(e)
  local rec = active[#active]
  if rec then rec.effects[#rec.effects + 1] = e end
end

-- ---------------------------------------------------------------------------
-- keys
-- ---------------------------------------------------------------------------
local function recipe_dir()
  local abs = core.abspath(run.recipe or "") or run.recipe or ""
  return (abs:match("^(.*)/[^/]*$")) or abs
end

local build_id
local function runtime_id()
  if not build_id then
    build_id = C._file_hash("/proc/self/exe") or core.version
  end
  return build_id
end

-- library tables and functions are the runtime's: constants of its build
local library
local function mark_library()
  library = setmetatable({}, { __mode = "k" })
  local function mark(t, name, depth)
    if library[t] then return end
    library[t] = name
    if depth == 0 then return end
    for k, v in pairs(t) do
      if type(k) == "string" and (type(v) == "table" or type(v) == "function") and not library[v] then
        if type(v) == "table" then mark(v, name .. "." .. k, depth - 1) else library[v] = name .. "." .. k end
      end
    end
  end
  for name, mod in pairs(package.loaded) do
    if type(mod) == "table" and (name == "strata" or name:match("^strata%.") or name == "string" or name == "table" or
        name == "math" or name == "utf8" or name == "coroutine" or name == "os" or name == "io" or name == "debug") then
      mark(mod, name, 3)
    end
  end
  -- the standard globals only, never a recipe's own
  for _, g in ipairs { "print", "pairs", "ipairs", "next", "type", "tostring", "tonumber", "select", "error", "assert",
                       "pcall", "xpcall", "rawget", "rawset", "rawequal", "rawlen", "setmetatable", "getmetatable",
                       "require", "load", "loadfile", "dofile", "collectgarbage" } do
    if _G[g] ~= nil then library[_G[g]] = library[_G[g]] or ("_G." .. g) end
  end
end

local function sorted_keys(t, why)
  local keys = {}
  for k in pairs(t) do
    local kt = type(k)
    if kt ~= "string" and kt ~= "number" and kt ~= "boolean" then why.reason = "a table with a " .. kt .. " key" end
    keys[#keys + 1] = k
  end
  table.sort(keys, function(a, b)
    local ta, tb = type(a), type(b)
    if ta ~= tb then return ta < tb end
    if ta == "boolean" then return (not a) and b end
    if ta == "number" or ta == "string" then return a < b end
    return false
  end)
  return keys
end

local function object_key(v, ty)
  local k = produced[v]
  if k then return k end
  return ty .. ":" .. v:hash()
end

-- Appends a canonical text of v to parts. why.reason is set when v holds
-- something whose effect the key cannot capture.
local function key_of(parts, v, seen, why)
  local t = type(v)
  if t == "nil" or t == "boolean" or t == "number" or t == "string" then
    parts[#parts + 1] = literal(v)
  elseif t == "function" then
    if library[v] then parts[#parts + 1] = "L" .. library[v]; return end
    if seen[v] then parts[#parts + 1] = "r" .. seen[v]; return end
    seen.n = seen.n + 1
    seen[v] = seen.n
    local info = debug.getinfo(v, "S")
    if info.what == "C" then
      parts[#parts + 1] = "C" -- a C function not in a library table: the runtime's, keyed by what it holds
    elseif info.source:sub(1, 12) == "@lua/strata/" then
      parts[#parts + 1] = "E" .. info.source .. ":" .. info.linedefined -- embedded: the build
    else
      -- the function's own code: its stripped bytecode (constants, nested
      -- functions; not comments or line numbers), which tells apart two
      -- functions on one line and chunks loaded from strings
      local ok, code = pcall(string.dump, v, true)
      if ok then parts[#parts + 1] = "B" .. code
      else parts[#parts + 1] = "S" .. info.source .. ":" .. info.linedefined .. ":" .. info.lastlinedefined end
    end
    for i = 1, 255 do
      local name, value = debug.getupvalue(v, i)
      if not name then break end
      parts[#parts + 1] = "u" .. name
      if type(value) == "thread" then why.reason = "a coroutine" end
      if name ~= "_ENV" then key_of(parts, value, seen, why) end
    end
  elseif t == "table" then
    if library[v] then parts[#parts + 1] = "L" .. library[v]; return end
    if param_views[v] then parts[#parts + 1] = "P" .. param_views[v]; return end -- reads are tracked
    if seen[v] then parts[#parts + 1] = "r" .. seen[v]; return end
    seen.n = seen.n + 1
    seen[v] = seen.n
    parts[#parts + 1] = "{"
    for _, k in ipairs(sorted_keys(v, why)) do
      key_of(parts, k, seen, why)
      key_of(parts, rawget(v, k), seen, why)
    end
    -- an object's behaviour lives in its metatable (methods, __index)
    local mt = debug.getmetatable(v)
    if mt ~= nil then parts[#parts + 1] = "m"; key_of(parts, mt, seen, why) end
    parts[#parts + 1] = "}"
  elseif t == "userdata" then
    local ty = core.typeof(v)
    if ty == "Mesh" or ty == "Points" or ty == "Curve" or ty == "Volume" then
      parts[#parts + 1] = "o" .. object_key(v, ty)
    else
      why.reason = "a " .. (ty and ("strata." .. ty) or "userdata")
      parts[#parts + 1] = "?"
    end
  else
    why.reason = "a " .. t
    parts[#parts + 1] = "?"
  end
end

local function key_text(v, why)
  local parts = {}
  key_of(parts, v, { n = 0 }, why)
  return table.concat(parts, "\0")
end

-- ---------------------------------------------------------------------------
-- values <-> bytes
-- ---------------------------------------------------------------------------
local function pack_value(out, v, ids, why)
  local t = type(v)
  if t == "nil" then out[#out + 1] = "n"
  elseif t == "boolean" then out[#out + 1] = v and "T" or "F"
  elseif t == "number" then
    if math.type(v) == "integer" then out[#out + 1] = string.pack("<c1j", "i", v)
    else out[#out + 1] = string.pack("<c1n", "f", v) end
  elseif t == "string" then
    -- a path in this run's staging folder names a folder the next run will not have
    if run.staging and v:find(run.staging, 1, true) then why.reason = "a path in this run's staging folder (S.out)" end
    out[#out + 1] = string.pack("<c1s4", "s", v)
  elseif t == "table" or t == "userdata" then
    local id = ids[v]
    if id then out[#out + 1] = string.pack("<c1I4", "r", id); return end
    ids.n = ids.n + 1
    ids[v] = ids.n
    if t == "table" then
      if getmetatable(v) ~= nil then why.reason = "a table with a metatable" end
      local keys = sorted_keys(v, why)
      out[#out + 1] = string.pack("<c1I4", "t", #keys)
      for _, k in ipairs(keys) do
        pack_value(out, k, ids, why)
        pack_value(out, rawget(v, k), ids, why)
      end
    else
      local ty = core.typeof(v)
      if ty == "Mesh" or ty == "Points" or ty == "Curve" then
        local bytes = C._geo_pack(v)
        out[#out + 1] = string.pack("<c1I8", "g", #bytes)
        out[#out + 1] = bytes
      elseif ty == "Volume" then
        out[#out + 1] = string.pack("<c1s4", "v", C._volume_pack(v, root))
      else
        why.reason = "a " .. (ty and ("strata." .. ty) or "userdata")
      end
    end
  else
    why.reason = "a " .. t
  end
end

local function unpack_value(s, pos, objs)
  local tag = s:sub(pos, pos)
  pos = pos + 1
  if tag == "n" then return nil, pos
  elseif tag == "T" then return true, pos
  elseif tag == "F" then return false, pos
  elseif tag == "i" then return string.unpack("<j", s, pos)
  elseif tag == "f" then return string.unpack("<n", s, pos)
  elseif tag == "s" then return string.unpack("<s4", s, pos)
  elseif tag == "r" then
    local id
    id, pos = string.unpack("<I4", s, pos)
    return objs[id], pos
  elseif tag == "t" then
    local n
    n, pos = string.unpack("<I4", s, pos)
    local t = {}
    objs[#objs + 1] = t
    for _ = 1, n do
      local k, v
      k, pos = unpack_value(s, pos, objs)
      v, pos = unpack_value(s, pos, objs)
      t[k] = v
    end
    return t, pos
  elseif tag == "g" then
    local n
    n, pos = string.unpack("<I8", s, pos)
    local o = C._geo_unpack(s, pos, n) -- read in place
    objs[#objs + 1] = o
    return o, pos + n
  elseif tag == "v" then
    local bytes
    bytes, pos = string.unpack("<s4", s, pos)
    local o = C._volume_unpack(bytes, root)
    objs[#objs + 1] = o
    return o, pos
  end
  error("stage cache: damaged value (tag " .. string.format("%q", tag) .. ")", 0)
end

-- every object in a stage's results gets the stage's key: the next stage's
-- key then names it instead of hashing its content
local function mark_produced(v, key, seen, path)
  if type(v) == "table" then
    if seen[v] then return end
    seen[v] = true
    for _, k in ipairs(sorted_keys(v, {})) do mark_produced(rawget(v, k), key, seen, path .. "/" .. literal(k)) end
  elseif type(v) == "userdata" and produced[v] == nil then
    produced[v] = key .. path
  end
end

-- ---------------------------------------------------------------------------
-- entries
-- ---------------------------------------------------------------------------
-- why.reason is set when a file the stage read cannot be hashed now (it went
-- away, say): such a stage is not stored, never stored with a dependency missing
local function deps_text(rec, why)
  local lines = {}
  for path, lit in pairs(rec.params) do lines[#lines + 1] = "p\t" .. path .. "\t" .. lit end
  local seen = {}
  for _, path in ipairs(rec.reads) do
    if not seen[path] then
      seen[path] = true
      local h, err = C._file_hash(path)
      if h then lines[#lines + 1] = "f\t" .. path .. "\t" .. h
      else why.reason = "a file that cannot be hashed (" .. tostring(err) .. ")" end
    end
  end
  table.sort(lines)
  return table.concat(lines, "\n")
end

-- whether every dependency an entry recorded holds now
local function deps_hold(text, param_value)
  for line in text:gmatch("[^\n]+") do
    local kind, path, want = line:match("^(%a)\t(.-)\t(.*)$")
    if kind == "p" and path:sub(1, 1) == "@" then -- the run's own settings
      local now = ({ ["@previewing"] = run.preview and true or false, ["@output_dir"] = run.out,
                     ["@sandboxed"] = run.sandboxed and true or false })[path]
      if literal(now) ~= want then return false end
    elseif kind == "p" then
      local ok, v = pcall(param_value, path)
      if not ok or literal(v) ~= want then return false end
    elseif kind == "f" then
      if C._file_hash(path) ~= want then return false end
    else
      return false
    end
  end
  return true
end

local function staged_relative(path)
  local staging = run.staging
  if path:sub(1, #staging + 1) == staging .. "/" then return path:sub(#staging + 2) end
  return nil
end

local function encode_entry(deps, results, rec, why)
  local out = {}
  local ids = { n = 0 }
  pack_value(out, results, ids, why)
  pack_value(out, rec.effects, ids, why)
  -- the files the stage wrote into the outputs, as they are now
  local files, seen = {}, {}
  for _, path in ipairs(rec.writes) do
    local rel = staged_relative(path)
    if rel and not seen[rel] then
      seen[rel] = true
      local bytes = C._staged_read(path)
      if bytes then files[#files + 1] = { rel, bytes } end
    end
  end
  table.sort(files, function(a, b) return a[1] < b[1] end)
  out[#out + 1] = string.pack("<I4", #files)
  for _, f in ipairs(files) do
    out[#out + 1] = string.pack("<s4I8", f[1], #f[2])
    out[#out + 1] = f[2]
  end
  -- the parts as they are: hashed and written one after another, never joined
  local hashed = { deps }
  for i = 1, #out do hashed[i + 1] = out[i] end
  table.insert(out, 1, MAGIC .. string.pack("<I4s4", VERSION, deps) .. C._hash(hashed))
  return out
end

-- the entry's deps text, or nil for a file that is not an entry
-- the entry's deps text, or nil for a file that is not an entry; with
-- `need`, the bytes the header needs when s is only the file's head
local function entry_deps(s)
  if #s < 12 or s:sub(1, 4) ~= MAGIC then return nil end
  local version, len = string.unpack("<I4I4", s, 5)
  if version ~= VERSION then return nil end
  if #s < 12 + len then return nil, 12 + len end
  return s:sub(13, 12 + len)
end

local function decode_entry(s)
  local version, deps, pos = string.unpack("<I4s4", s, 5)
  assert(version == VERSION)
  local sum = s:sub(pos, pos + 31)
  local body_at = pos + 32
  if #sum ~= 32 or C._hash(deps, s, body_at) ~= sum then return nil, "its checksum does not match" end
  local objs = {}
  local results, effects
  results, pos = unpack_value(s, body_at, objs)
  effects, pos = unpack_value(s, pos, objs)
  local n
  n, pos = string.unpack("<I4", s, pos)
  local files = {}
  for i = 1, n do
    local rel, len
    rel, len, pos = string.unpack("<s4I8", s, pos)
    files[i] = { rel, pos, len } -- written from the entry in place
    pos = pos + len
  end
  if pos ~= #s + 1 then return nil, "it has trailing bytes" end
  return { results = results, effects = effects, files = files }
end

-- ---------------------------------------------------------------------------
-- the stage
-- ---------------------------------------------------------------------------
-- Runs fn(...) for stage `name` through the cache. Returns the results table
-- (with n) and "cached" or the seconds it took. `replay(effect)` re-issues a
-- recorded preview; `param_value(path)` reads a parameter's current value.
function M.stage(name, inputs, fn, replay, param_value, log)
  local t_start = core.now()
  if not library then mark_library() end
  local why = {}
  -- the recipe's folder too: relative paths (S.load "rock.obj", parts)
  -- resolve against it, so two recipes' stages never share an entry
  local fn_text, inputs_text = key_text(fn, why), key_text(inputs, why)
  local pre_text = table.concat({ "strata stage", runtime_id(), recipe_dir(), name, fn_text, inputs_text }, "\0")
  local pre = C._hash(pre_text)
  local dir = root .. "/" .. pre
  if not why.reason then
    for _, file in ipairs(C._cache_list(dir)) do
      local path = dir .. "/" .. file
      local head = C._cache_read(path, 65536)
      local deps, need
      if head then deps, need = entry_deps(head) end
      if not deps and need then -- a long dependency list: read the whole header
        head = C._cache_read(path, need)
        deps = head and entry_deps(head)
      end
      if deps and deps_hold(deps, param_value) then
        local s = C._cache_read(path)
        local ok, e, err = pcall(decode_entry, s or "")
        if ok and e then
          C._cache_touch(path)
          -- the files the stage read are still this run's inputs (strata watch)
          local all = debug.getregistry()["strata.reads_all"]
          if all then for f in deps:gmatch("f\t([^\t]*)\t") do all[#all + 1] = f end end
          for _, f in ipairs(e.files) do C._staged_write(run.staging .. "/" .. f[1], s, f[2], f[3]) end
          for _, eff in ipairs(e.effects) do replay(eff) end
          local results = e.results
          mark_produced(results, file, {}, "")
          return results, "cached", core.now() - t_start
        end
        C._cache_remove(path)
        log("stage %s: a damaged cache entry was removed (%s); recomputing", name, ok and err or tostring(e))
      end
    end
  end
  local rec = { params = {}, reads = {}, writes = {}, effects = {} }
  local results, seconds
  do
    active[#active + 1] = rec
    local reg = debug.getregistry()
    local saved_reads, saved_writes = reg["strata.reads"], reg["strata.writes"]
    reg["strata.reads"], reg["strata.writes"] = rec.reads, rec.writes
    -- undone however fn ends (an error keeps its own message and traceback)
    local _ <close> = setmetatable({}, { __close = function()
      reg["strata.reads"], reg["strata.writes"] = saved_reads, saved_writes
      table.remove(active)
      -- what this stage read and wrote, its enclosing stage read and wrote too
      if saved_reads then for _, p in ipairs(rec.reads) do saved_reads[#saved_reads + 1] = p end end
      if saved_writes then for _, p in ipairs(rec.writes) do saved_writes[#saved_writes + 1] = p end end
      for path, lit in pairs(rec.params) do for _, outer in ipairs(active) do outer.params[path] = lit end end
      for _, eff in ipairs(rec.effects) do M.effect(eff) end
    end })
    -- meshes saved during the stage join the default preview's list: a hit replays that too
    local saved0 = run.preview and #core.saved() or 0
    local t0 = core.now()
    results = table.pack(fn(table.unpack(inputs, 1, inputs.n or #inputs)))
    seconds = core.now() - t0
    if run.preview then
      local saved = core.saved()
      for i = saved0 + 1, #saved do rec.effects[#rec.effects + 1] = { kind = "saved", mesh = saved[i] } end
    end
    -- a stage that wrote files may have saved meshes a preview renders, which
    -- only a previewing run remembers: its entries are per --preview or not
    if #rec.writes > 0 then rec.params["@previewing"] = literal(run.preview and true or false) end
  end
  if why.reason then
    log("stage %s: not cached (its function or inputs hold %s)", name, why.reason)
    return results, seconds
  end
  -- a stage that changed what it can see (an upvalue, an input) has an
  -- effect a hit would not have: not stored
  if key_text(fn, why) ~= fn_text or key_text(inputs, why) ~= inputs_text then
    log("stage %s: not cached (it changed a value outside itself: an upvalue or an input)", name)
    return results, seconds
  end
  local deps = deps_text(rec, why)
  local entry = encode_entry(deps, results, rec, why)
  local id = C._hash(pre_text .. "\0" .. deps)
  if why.reason then
    log("stage %s: not cached (it read or returned %s)", name, why.reason)
  else
    local stored, err = C._cache_write(dir .. "/" .. id, entry)
    if not stored then log("stage %s: not cached: %s", name, tostring(err)) end
    C._cache_evict(root, run.cache_cap)
  end
  mark_produced(results, id, {}, "")
  return results, seconds
end

return M
