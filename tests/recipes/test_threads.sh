#!/usr/bin/env bash
# --threads: the pool's limit (STRATA_MAX_THREADS, 256) is refused with exit 2
# and one clear line, not cut silently; the limit itself is accepted; an odd
# count above the cores gives the same files as one thread.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
printf 'local S = require "strata"\nS.grid { size = {4, 4}, cells = {8, 8} }:save(S.out "g.obj")\n' > "$tmp/g.lua"

# refused: exit status 2, the exact message, nothing written
refused() {
  local arg=$1 err status
  err=$("$bin" run "$tmp/g.lua" --out "$tmp/refused" --threads "$arg" 2>&1 >/dev/null); status=$?
  check "--threads $arg exits 2 (got $status)" test "$status" -eq 2
  check "--threads $arg message (got '$err')" \
    test "$err" = "strata: --threads $arg: expected a whole number from 1 to 256"
  check "--threads $arg writes nothing" test ! -e "$tmp/refused"
}
refused 300
refused 257
refused 0
refused -2
refused 3x
refused ""

# the default recipe as the issue states it: refused before anything runs
err=$("$bin" run recipes/canyon.lua --threads 300 --out "$tmp/canyon300" 2>&1 >/dev/null); status=$?
check "canyon --threads 300 exits 2 (got $status)" test "$status" -eq 2
check "canyon --threads 300 message (got '$err')" \
  test "$err" = "strata: --threads 300: expected a whole number from 1 to 256"

# accepted: 1 and the limit itself
check "--threads 1 runs" "$bin" run "$tmp/g.lua" --out "$tmp/one" --threads 1 --quiet
check "--threads 256 runs" "$bin" run "$tmp/g.lua" --out "$tmp/max" --threads 256 --quiet
check "same file for 1 and 256" cmp -s "$tmp/one/g.obj" "$tmp/max/g.obj"

# 7 threads (more than most test machines have cores: the pool raises TBB's
# worker limit for it) give the same files as 1
small=(-p size=80 -p cells=40 -p voxel=1 --quiet)
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/t1" -p seed=5 --threads 1 "${small[@]}"
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/t7" -p seed=5 --threads 7 "${small[@]}" 2>"$tmp/t7.err"
for f in terrain.glb terrain.obj; do
  check "$f identical for --threads 1 and 7" cmp -s "$tmp/t1/$f" "$tmp/t7/$f"
done
# TBB prints a warning when an arena asks for more workers than it allows
check "no TBB warning at --threads 7" bash -c "! grep -q 'TBB Warning' '$tmp/t7.err'"
finish
