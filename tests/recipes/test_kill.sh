#!/usr/bin/env bash
# Outputs are committed as one set: SIGKILL at random moments of a run that
# writes several files (during the recipe, the writes, the commit and the
# clean-up) must leave the output folder holding exactly the previous run's
# files or exactly the new run's, never a mix; the next run clears what the
# killed one left behind.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

# tag A and tag B write the same names with different contents
cat > "$tmp/multi.lua" <<'EOF'
local S = require "strata"
local P = S.params { tag = 1, cells = 240 }
local g = S.grid { size = { P.tag * 10, P.tag * 10 }, cells = { P.cells, P.cells } }
g:save(S.out "a.obj")
g:save(S.out "b.glb")
g:save(S.out "c.ply")
g:save(S.out "sub/d.obj")
EOF
snapshot() { (cd "$1" && find . -type f ! -name '.strata-outputs' | sort | xargs sha256sum); }
"$bin" run "$tmp/multi.lua" --no-cache --quiet --out "$tmp/refA" -p tag=1 || bad "reference A"
"$bin" run "$tmp/multi.lua" --no-cache --quiet --out "$tmp/refB" -p tag=2 || bad "reference B"
refA=$(snapshot "$tmp/refA"); refB=$(snapshot "$tmp/refB")
check "the two runs differ" test "$refA" != "$refB"
t0=$(date +%s%N); "$bin" run "$tmp/multi.lua" --no-cache --quiet --out "$tmp/o" -p tag=1; t1=$(date +%s%N)
run_ms=$(( (t1 - t0) / 1000000 ))

mixed=0; old=0; new=0
RANDOM=7
for i in $(seq 1 24); do
  tag=$(( i % 2 + 1 ))
  "$bin" run "$tmp/multi.lua" --no-cache --quiet --out "$tmp/o" -p tag=$tag 2>/dev/null &
  pid=$!
  # a moment anywhere in the run, the commit at its end included
  delay_ms=$(( RANDOM % (run_ms + 40) ))
  sleep "$(printf '0.%03d' "$delay_ms")" 2>/dev/null || sleep 0
  kill -KILL $pid 2>/dev/null; wait $pid 2>/dev/null
  now=$(snapshot "$tmp/o")
  if [ "$now" = "$refA" ] || [ "$now" = "$refB" ]; then
    if { [ "$tag" = 1 ] && [ "$now" = "$refA" ]; } || { [ "$tag" = 2 ] && [ "$now" = "$refB" ]; }; then new=$((new + 1)); else old=$((old + 1)); fi
  else
    mixed=$((mixed + 1)); echo "kill $i after ${delay_ms} ms left a mix:" >&2; echo "$now" >&2
  fi
done
echo "kill test: 24 kills over a ${run_ms} ms run: $old left the old set, $new the new set, $mixed a mix"
check "no kill left a mix of old and new outputs" test "$mixed" -eq 0
# a kill leaves at most a staging folder beside the outputs; the next run removes it
"$bin" run "$tmp/multi.lua" --no-cache --quiet --out "$tmp/o" -p tag=1
check "the next run completes" test "$(snapshot "$tmp/o")" = "$refA"
check "no staging or old folders left" test -z "$(ls -A "$tmp" | grep -e '^\.o\.')"
check "no temporary files left" test -z "$(find "$tmp/o" -name '*.tmp.*')"
finish
