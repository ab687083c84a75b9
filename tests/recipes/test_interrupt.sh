#!/usr/bin/env bash
# Ctrl-C stops a run within a second wherever it is: a Lua loop inside a
# coroutine, and long C operations (a fine volume.from_mesh, a big reduce, a
# dense scatter, a reduce inside a coroutine). SIGINT is sent a second after
# the recipe says the long step began; the process must exit within 1 s of
# it with status 130, name the step it stopped, and leave the output folder
# exactly as the previous complete run left it (no new or half-written
# files, no staging folder beside it).
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

cat > "$tmp/stop.lua" <<'EOF'
local S = require "strata"
local P = S.params { mode = "quick" }
-- the test waits for this line before it starts counting
local function mark() io.stderr:write("long step starts\n"); io.stderr:flush() end
local function reduce()
  local g = S.grid { size = 100, cells = 1400 }
  g:displace_noise { amplitude = 2, frequency = 0.05 }
  mark()
  return g:reduce { target = 1000 }
end
-- written before the long step too: a stop must not commit them
S.grid { size = 2, cells = 2 }:save(S.out "early.obj")
if P.mode == "coroutine" then
  coroutine.wrap(function() mark(); local x = 0; while true do x = x + 1 end end)()
elseif P.mode == "from_mesh" then
  local m = S.sphere { radius = 10, segments = 32 }
  mark()
  S.volume.from_mesh(m, { voxel = 0.01 })
elseif P.mode == "reduce" then
  reduce()
elseif P.mode == "scatter" then
  local g = S.grid { size = 400, cells = 200 }
  mark()
  S.scatter(g, { { name = "grass", density = 40, radius = 0.05 } })
elseif P.mode == "coroutine_reduce" then
  local co = coroutine.create(reduce)
  local ok, err = coroutine.resume(co)
  if not ok then error(err, 0) end
end
S.grid { size = 1, cells = 1 }:save(S.out ("done-" .. P.mode .. ".obj"))
EOF
out="$tmp/out"
snapshot() { (cd "$1" && find . -type f | sort | xargs sha256sum); }
"$bin" run "$tmp/stop.lua" --quiet --out "$out" || bad "the complete run"
before=$(snapshot "$out")
check "the complete run wrote its files" test -f "$out/done-quick.obj"

# MODE PATTERN: the step's name in the error message
stop_in() {
  local mode=$1 pattern=$2 err="$tmp/$1.err"
  "$bin" run "$tmp/stop.lua" --out "$out" -p mode="$mode" 2>"$err" &
  local pid=$!
  for _ in $(seq 1 200); do grep -q 'long step starts' "$err" 2>/dev/null && break; sleep 0.05; done
  check "$mode: the long step began" grep -q 'long step starts' "$err"
  sleep 1
  local t0 t1 rc
  t0=$(date +%s%N); kill -INT "$pid"; wait "$pid"; rc=$?; t1=$(date +%s%N)
  local ms=$(( (t1 - t0) / 1000000 ))
  echo "$mode: exit $rc ${ms} ms after SIGINT"
  check "$mode: exit 130 (SIGINT), got $rc" test "$rc" -eq 130
  check "$mode: exits within 1 s of SIGINT, took ${ms} ms" test "$ms" -lt 1000
  check "$mode: the message names the step ($pattern)" grep -qF -- "$pattern" "$err"
  check "$mode: no outputs written message" grep -qE 'no outputs were written|stopped by a signal' "$err"
  check "$mode: the output folder is unchanged" test "$(snapshot "$out")" = "$before"
  check "$mode: no staging or old folder left" test -z "$(ls -A "$tmp" | grep -e '^\.out\.')"
}
stop_in coroutine "stop.lua:14: interrupted by a signal"
stop_in from_mesh "volume.from_mesh: stopped by a signal"
stop_in reduce "mesh:reduce: stopped by a signal"
stop_in scatter "scatter: stopped by a signal"
# the resumer is stopped at its own line as the coroutine's error comes back
stop_in coroutine_reduce "stop.lua:28: interrupted by a signal"
finish
