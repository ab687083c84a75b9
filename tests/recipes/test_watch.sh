#!/usr/bin/env bash
# strata watch (issue 15): runs the recipe, then again after each change to a
# part it required; with the stage cache only the stages that use the part
# run again; an error keeps the last good outputs and names the file and
# line; Ctrl-C ends it.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
cp -r tests/recipes/team "$tmp/team"
log="$tmp/watch.log"

"$bin" watch "$tmp/team/level.lua" --out "$tmp/out" > "$log" 2>&1 &
pid=$!
# waits until the log holds `n` lines matching the pattern (30 s at most)
wait_for() {
  local pattern=$1 n=$2
  for _ in $(seq 300); do
    [ "$(grep -c -- "$pattern" "$log")" -ge "$n" ] && return 0
    sleep 0.1
  done
  echo "--- watch log:" >&2; cat "$log" >&2
  return 1
}
check "the first run finishes and watches" wait_for "watching" 1
check "the first run wrote the outputs" test -s "$tmp/out/plants.ply"
cp "$tmp/out/plants.ply" "$tmp/plants.1"
sleep 0.3

sed -i 's/seed = 5/seed = 8/' "$tmp/team/parts/vegetation.lua"
check "an edit of a part starts a run" wait_for "watching" 2
check "the change is named" grep -q "vegetation.lua changed; running again" "$log"
check "only the stages using the part ran again" \
  test "$(sed -n '/vegetation.lua changed/,$p' "$log" | grep -E 'stage [a-z]+ +[0-9.]+ s' | awk '{print $3}' | tr '\n' ' ')" = "scatter export "
check "the outputs changed" bash -c "! cmp -s '$tmp/plants.1' '$tmp/out/plants.ply'"
cp "$tmp/out/plants.ply" "$tmp/plants.2"
sleep 0.3

printf 'local broken = \n' >> "$tmp/team/parts/vegetation.lua"
check "a broken part is reported" wait_for "watching" 3
check "the error names the file and line" grep -q "vegetation.lua:[0-9]*:" "$log"
check "and says the last good outputs are kept" grep -q "the run failed, the last good outputs are kept" "$log"
check "the last good outputs are kept" cmp -s "$tmp/plants.2" "$tmp/out/plants.ply"
sleep 0.3

sed -i '$d' "$tmp/team/parts/vegetation.lua"
check "the fix runs again" wait_for "watching" 4
check "and writes the outputs" grep -c "outputs written" "$log" | grep -q 3

# an input file a cached stage read is watched too
printf 'v 0 0 0\nv 3 0 0\nv 0 3 0\nv 0 0 3\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' > "$tmp/team/rock.obj"
check "a rewritten input file starts a run" wait_for "watching" 5
check "which recomputes the stage that read it" grep -q "rock.obj changed; running again" "$log"

kill -INT "$pid"
wait "$pid"; rc=$?
check "Ctrl-C ends watch (status $rc)" test "$rc" -ne 0
finish
