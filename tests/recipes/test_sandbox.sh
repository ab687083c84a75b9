#!/usr/bin/env bash
# The sandbox (--sandbox), the timeout and Lua's memory cap, tried as a hostile
# recipe would: every forbidden call is a clear error naming the recipe's line,
# the process exits non-zero within the timeout, and the previous outputs stay
# exactly as they were. After Redis's Lua sandbox tests: bytecode refused,
# read-only built-ins, loops killable even inside pcall and coroutines.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp/r"
out="$tmp/out"

# a good run first: its outputs must survive every hostile run below
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "a.obj")\nassert(S.sandboxed)\n' > "$tmp/r/good.lua"
check "sandboxed good run" "$bin" run "$tmp/r/good.lua" --sandbox --out "$out" --quiet
before=$(cd "$out" && find . -type f | sort | xargs sha256sum)

# hostile NAME LINE2 PATTERN [extra args]: a recipe whose line 2 does LINE2 must
# fail naming line 2 and PATTERN, and leave the outputs alone
hostile() {
  local name=$1 code=$2 pattern=$3; shift 3
  printf 'local S = require "strata"\n%s\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "a.obj")\n' "$code" > "$tmp/r/$name.lua"
  local err rc
  err=$("$bin" run "$tmp/r/$name.lua" --sandbox --out "$out" "$@" 2>&1 >/dev/null); rc=$?
  err=$(head -n 1 <<<"$err")
  if [ "$rc" -ne 0 ]; then ok; else bad "$name: exited 0"; fi
  if grep -qF -- "$name.lua:2:" <<<"$err" && grep -qF -- "$pattern" <<<"$err"; then ok
  else bad "$name: '$err' lacks '$name.lua:2:' or '$pattern'"; fi
}
hostile os_execute   'os.execute("touch /tmp/strata-pwned")'          "attempt to call a nil value (field 'execute')"
hostile io_popen     'io.popen("id")'                                 "attempt to index a nil value (global 'io')"
hostile io_open      'io.open("/etc/passwd")'                         "global 'io'"
hostile os_remove    'os.remove("x")'                                 "field 'remove'"
hostile os_rename    'os.rename("a", "b")'                            "field 'rename'"
hostile os_exit      'os.exit(0)'                                     "field 'exit'"
hostile os_getenv    'os.getenv("HOME")'                              "field 'getenv'"
hostile loadlib      'package.loadlib("libc.so.6", "system")'         "global 'package'"
hostile c_module     'require "lfs"'                                  "no module"
hostile debug_lib    'debug.sethook()'                                "global 'debug'"
hostile string_dump  'string.dump(print)'                             "field 'dump'"
hostile method_dump  'local d = ("x").dump(print)'                    "field 'dump'"
hostile string_mt    'getmetatable("").__index.dump(print)'            "(field '__index')"
hostile lib_write    'string.rep = nil'                               "read-only library table"
hostile global_write 'print = nil'                                    "built-in and read-only"
hostile dofile_out   'dofile("/etc/passwd")'                          "not a Lua file under the recipe's folder"
hostile loadfile_out 'assert(loadfile("/etc/passwd"))'                "not a Lua file under the recipe's folder"
hostile read_out     'S.load("/etc/hostname")'                        "sandbox: reading '/etc/hostname' is not allowed"
hostile read_dotdot  'S.load(S.output_dir .. string.rep("/..", 40) .. "/etc/hostname")' "is not allowed"
hostile read_missing 'S.load("/nonexistent/x.obj")'                  "sandbox: reading '/nonexistent/x.obj' is not allowed"
hostile write_out    'S.grid { size = {1, 1}, cells = {1, 1} }:save("/tmp/strata-pwned.obj")' "sandbox: writing"
hostile mkdirs_out   'require("strata.core").mkdirs("/tmp/strata-pwned")' "sandbox: writing"
hostile vol_save     'S.volume.from_mesh(S.sphere { radius = 1 }, { voxel = 0.25 }):save("/tmp/strata-pwned.vdb")' "sandbox: writing"
hostile vol_load     'S.volume.load("/etc/hostname.vdb")'              "sandbox: reading"
hostile export_json  'S.export.instances("/tmp/strata-pwned.json", (S.scatter(S.grid { size = {2, 2}, cells = {1, 1} }, { { name = "a", density = 1 } })))' "sandbox: writing"
hostile export_t3d   'S.export.t3d("/tmp/strata-pwned.t3d", (S.scatter(S.grid { size = {2, 2}, cells = {1, 1} }, { { name = "a", density = 1 } })))' "sandbox: writing"
hostile export_glb   'S.export.gltf("/tmp/strata-pwned.glb", { mesh = S.grid { size = {1, 1}, cells = {1, 1} } })' "sandbox: writing"
hostile export_usda  'S.export.usda("/tmp/strata-pwned.usda", { mesh = S.grid { size = {1, 1}, cells = {1, 1} } })' "sandbox: writing"
hostile read_json    'S.load_json("/etc/hostname")'                    "sandbox: reading"
hostile gc_stop      'collectgarbage("stop")'                         "option 'stop' is not allowed"
hostile gc_final     'setmetatable({}, { __gc = function() end })'   "__gc finalizers are not allowed"
hostile bytecode     'assert(load("\27Lua\84\0\25\147\r\n\26\n\4\8\8xV\0\0\0\0\0\0\0\0\0\0\0(w@\1\128\128\128\0\1\2\133Q\0\0\0"))' "binary chunks are refused"
hostile bytecode_b   'assert(load("return 1", "x", "b"))'             "mode 'b' is refused"
check "no file escaped the sandbox" test ! -e /tmp/strata-pwned -a ! -e /tmp/strata-pwned.obj -a ! -e /tmp/strata-pwned.vdb \
  -a ! -e /tmp/strata-pwned.json -a ! -e /tmp/strata-pwned.t3d -a ! -e /tmp/strata-pwned.glb -a ! -e /tmp/strata-pwned.usda

# endless loops: inside pcall, inside a coroutine; the timeout stops them with the line
printf 'local S = require "strata"\nwhile true do\n  pcall(function() while true do end end)\nend\n' > "$tmp/r/loop_pcall.lua"
printf 'local S = require "strata"\nlocal co = coroutine.wrap(function()\n  while true do end\nend)\nco()\n' > "$tmp/r/loop_co.lua"
printf 'local S = require "strata"\nlocal co = coroutine.create(function() while true do pcall(function() while true do end end) end end)\nprint(coroutine.resume(co))\nwhile true do end\n' > "$tmp/r/loop_co_pcall.lua"
printf 'local S = require "strata"\nlocal co = coroutine.create(function() while true do end end)\nwhile true do coroutine.resume(co) end\n' > "$tmp/r/loop_resume.lua"
printf 'local S = require "strata"\nlocal co = coroutine.wrap(function() while true do coroutine.yield() end end)\nwhile true do co() end\n' > "$tmp/r/loop_yield.lua"
for r in loop_pcall loop_co loop_co_pcall loop_resume loop_yield; do
  t0=$(date +%s%N)
  "$bin" run "$tmp/r/$r.lua" --sandbox --timeout 1 --out "$out" 2>"$tmp/$r.err" >/dev/null
  rc=$?; t1=$(date +%s%N)
  check "$r: exit 124 (timeout), got $rc" test "$rc" -eq 124
  check "$r: stopped within 3 s of the start" test $(( (t1 - t0) / 1000000 )) -lt 3000
  check "$r: the message names the recipe line and the timeout" grep -q "$r.lua:[0-9]*: stopped: the --timeout of 1 s passed" "$tmp/$r.err"
done

# unbounded Lua memory: stopped at the line, under the cap
printf 'local S = require "strata"\nlocal t = {}\nfor i = 1, math.huge do\n  t[i] = ("x"):rep(1000) .. i\nend\n' > "$tmp/r/mem.lua"
expect_fail "unbounded Lua memory" "mem.lua:4: stopped: the recipe's Lua data" -- "$bin" run "$tmp/r/mem.lua" --sandbox --memory-cap 0.1 --out "$out"
printf 'local S = require "strata"\nlocal ok = pcall(string.rep, "x", 1e9)\nwhile true do end\n' > "$tmp/r/mem_pcall.lua"
expect_fail "a refused allocation caught by pcall still stops the run" "mem_pcall.lua:2) while the run held" -- "$bin" run "$tmp/r/mem_pcall.lua" --sandbox --memory-cap 0.1 --timeout 20 --out "$out"
if command -v python3 >/dev/null; then
  peak=$(python3 - "$bin" "$tmp/r/mem.lua" "$out" <<'EOF'
import resource, subprocess, sys
subprocess.run([sys.argv[1], "run", sys.argv[2], "--sandbox", "--memory-cap", "0.1", "--out", sys.argv[3]],
               stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024)
EOF
)
  check "peak memory of the stopped run ($peak bytes) under the 0.1 GiB cap" test "$peak" -lt 107374182
fi

# a SIGINT lands inside a coroutine's endless loop within a second
"$bin" run "$tmp/r/loop_co.lua" --sandbox --out "$out" 2>"$tmp/int.err" >/dev/null &
pid=$!
sleep 1
t0=$(date +%s%N); kill -INT $pid; wait $pid; rc=$?; t1=$(date +%s%N)
check "SIGINT in a coroutine: exit 130, got $rc" test "$rc" -eq 130
check "SIGINT in a coroutine lands within 1 s" test $(( (t1 - t0) / 1000000 )) -lt 1000
check "SIGINT message" grep -q "interrupted by a signal; no outputs were written" "$tmp/int.err"

# every hostile run left the good outputs as they were
after=$(cd "$out" && find . -type f | sort | xargs sha256sum)
check "previous outputs untouched" test "$before" = "$after"
check "no staging folder left" test -z "$(ls -A "$tmp" | grep staging)"

# reads the command line names are allowed; parts beside the recipe can be required
mkdir -p "$tmp/elsewhere" "$tmp/r/parts"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$tmp/elsewhere/tri.obj"
printf 'return { tri = function(S, path) return S.load(path) end }\n' > "$tmp/r/parts/shapes.lua"
printf 'local S = require "strata"\nlocal P = S.params { input = "" }\nlocal shapes = require "parts.shapes"\nshapes.tri(S, P.input):save(S.out "tri.obj")\n' > "$tmp/r/allowed.lua"
check "a -p path and a part beside the recipe" "$bin" run "$tmp/r/allowed.lua" --sandbox --quiet --out "$tmp/out2" -p input="$tmp/elsewhere/tri.obj"
printf 'local S = require "strata"\nS.load("%s"):save(S.out "tri.obj")\n' "$tmp/elsewhere/tri.obj" > "$tmp/r/allow_read.lua"
expect_fail "outside without --allow-read" "allow_read.lua:2:" -- "$bin" run "$tmp/r/allow_read.lua" --sandbox --out "$tmp/out3"
check "--allow-read" "$bin" run "$tmp/r/allow_read.lua" --sandbox --quiet --out "$tmp/out3" --allow-read "$tmp/elsewhere"

# without --sandbox: everything is there, but bytecode still never loads
printf 'local S = require "strata"\nassert(io and os.execute and debug and not S.sandboxed)\nlocal f = string.dump(function() return 1 end)\nlocal bad = f:sub(1, 20) .. string.rep("\\255", 40)\nlocal chunk, err = load(bad)\nassert(chunk == nil and err:find("binary chunks are refused"), err)\nassert(load(f) == nil)\nlocal h = io.open("%s/mod.lua", "wb") h:write(f) h:close()\npackage.path = "%s/?.lua"\nlocal ok, e = pcall(require, "mod")\nassert(not ok and e:find("binary"), e)\nassert(loadfile("%s/mod.lua") == nil)\nassert(not pcall(dofile, "%s/mod.lua"))\n' "$tmp" "$tmp" "$tmp" "$tmp" > "$tmp/r/plain.lua"
check "without the sandbox: binary chunks refused by load, require, loadfile and dofile" "$bin" run "$tmp/r/plain.lua" --quiet --out "$tmp/out4"
finish
