-- strata.tools: the subcommands that read the registry instead of running a
-- recipe (runtime/cli/main.c): `strata help [NAME]`, `strata stubs DIR`,
-- `strata doc --check|--write FILE`. Each returns an exit status.
require "strata" -- loads and installs every declaration
local R = require "strata.registry"

local T = {}

local function say(f, fmt, ...) f:write(string.format(fmt, ...)) end

function T.help(name)
  if not name then
    io.stdout:write(R.help_index(), "\n")
    return 0
  end
  local text, why = R.help(name)
  if not text then
    say(io.stderr, "strata help: %s\n", why)
    return 2
  end
  io.stdout:write(text)
  return 0
end

-- writes a file whole or not at all (a temporary beside it, then a rename)
local function write_file(path, text)
  local tmp = path .. ".tmp"
  local f, err = io.open(tmp, "wb")
  if not f then return nil, err end
  local ok, werr = f:write(text)
  local cok, cerr = f:close()
  if not ok or not cok then
    os.remove(tmp)
    return nil, werr or cerr
  end
  local rok, rerr = os.rename(tmp, path)
  if not rok then os.remove(tmp); return nil, rerr end
  return true
end

function T.stubs(dir)
  if not dir or dir == "" then
    say(io.stderr, "strata stubs: expected a folder: strata stubs DIR (writes DIR/strata.lua)\n")
    return 2
  end
  local core = require "strata.core"
  local mk = pcall(core.mkdirs, dir)
  if not mk then say(io.stderr, "strata stubs: cannot create the folder %s\n", dir); return 1 end
  local path = dir .. "/strata.lua"
  local ok, err = write_file(path, R.stubs())
  if not ok then
    say(io.stderr, "strata stubs: cannot write %s: %s\n", path, tostring(err))
    return 1
  end
  say(io.stdout, "strata stubs: wrote %s (%d operations); point lua-language-server's workspace.library at %s\n",
    path, #R.list(), dir)
  return 0
end

local BEGIN = "<!-- BEGIN generated reference: `strata doc --write docs/lua-api.md` -->"
local END = "<!-- END generated reference -->"

-- the file with its generated block replaced, or nil, why
local function regenerate(text)
  local a, b = text:find(BEGIN, 1, true)
  local c = text:find(END, 1, true)
  if not a or not c or c < b then return nil, "has no generated block (" .. BEGIN .. " ... " .. END .. ")" end
  return text:sub(1, b) .. "\n\n" .. R.reference() .. "\n" .. text:sub(c)
end

function T.doc(mode, path)
  if (mode ~= "--check" and mode ~= "--write") or not path then
    say(io.stderr, "strata doc: usage: strata doc --check FILE | strata doc --write FILE\n")
    return 2
  end
  local f, err = io.open(path, "rb")
  if not f then say(io.stderr, "strata doc: cannot read %s: %s\n", path, tostring(err)); return 1 end
  local text = f:read("a")
  f:close()
  local new, why = regenerate(text)
  if not new then say(io.stderr, "strata doc: %s %s\n", path, why); return 1 end
  if mode == "--write" then
    if new == text then say(io.stdout, "strata doc: %s is up to date\n", path); return 0 end
    local ok, werr = write_file(path, new)
    if not ok then say(io.stderr, "strata doc: cannot write %s: %s\n", path, tostring(werr)); return 1 end
    say(io.stdout, "strata doc: wrote %s\n", path)
    return 0
  end
  if new == text then return 0 end
  -- the first line that differs, so the failure says what drifted
  local line, i = 1, 1
  while i <= #new and new:byte(i) == text:byte(i) do
    if new:byte(i) == 10 then line = line + 1 end
    i = i + 1
  end
  local want = new:match("([^\n]*)", new:sub(1, i):match(".*()\n") or 1)
  say(io.stderr, "strata doc: %s differs from the registry from line %d (registry: %s)\n"
    .. "  run `strata doc --write %s` and commit the result\n", path, line, want or "?", path)
  return 1
end

return T
