#!/usr/bin/env bash
# The stage cache (issue 15) on tests/recipes/team: a recipe whose parts are
# other people's files. What each kind of change recomputes, that a warm
# run's outputs are the cold run's bytes, that damaged entries are caught,
# that it works in the sandbox, concurrently, under a size cap, and that
# `strata cache clear` and --no-cache do what they say.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
cp -r tests/recipes/team "$tmp/team"
recipe="$tmp/team/level.lua"
cache="$tmp/.strata-cache"

# which stages a run computed (a time) and which it took from the cache
run_log() { local name=$1; shift; "$bin" run "$recipe" --out "$tmp/$name" "$@" > "$tmp/$name.log" 2>&1; }
computed() { grep -E "stage [a-z]+ +[0-9.]+ s" "$tmp/$1.log" | awk '{print $3}' | tr '\n' ' ' | sed 's/ $//'; }
cached() { grep -E "stage [a-z]+ +cached" "$tmp/$1.log" | awk '{print $3}' | tr '\n' ' ' | sed 's/ $//'; }
same_outputs() { diff -r -x manifest.json "$tmp/$1" "$tmp/$2" > /dev/null; }

# cold, then warm: nothing recomputed, the same bytes
check "cold run" run_log cold
check "cold run computes every stage" test "$(computed cold)" = "layout rock scatter export"
check "the cache is beside the outputs, tagged" test -f "$cache/CACHEDIR.TAG"
check "warm run" run_log cold
check "a second run recomputes no stage" test "$(cached cold)" = "layout rock scatter export"
check "and computes none" test -z "$(computed cold)"
check "reference without the cache" run_log ref --no-cache
check "--no-cache computes every stage" test "$(computed ref)" = "layout rock scatter export"
check "warm outputs are the cold run's bytes" same_outputs cold ref

# one vegetation parameter: only scatter and export, and the files of a cold run with it
check "vegetation parameter run" run_log veg -p veg.density=0.5
check "a vegetation parameter recomputes only scatter and export" test "$(computed veg)" = "scatter export"
check "the rest comes from the cache" test "$(cached veg)" = "layout rock"
check "cold run with that parameter" run_log vegref -p veg.density=0.5 --no-cache
check "the same files as a cold run with that parameter" same_outputs veg vegref
check "back to the old value: all cached" run_log veg2
check "the old value's entries are still there" test "$(cached veg2)" = "layout rock scatter export"

# editing a part recomputes the stages that use it
sed -i 's/seed = 5/seed = 6/' "$tmp/team/parts/vegetation.lua"
check "after editing vegetation.lua" run_log part
check "editing vegetation.lua recomputes only scatter and export" test "$(computed part)" = "scatter export"
echo "-- a comment outside any function" >> "$tmp/team/parts/layout.lua"
sed -i 's/^function M.ground(size, cells)$/function M.ground(size, cells) -- a comment inside it/' "$tmp/team/parts/layout.lua"
check "after comments in layout.lua" run_log comment
check "comments recompute nothing (a function is keyed by its code)" test -z "$(computed comment)"
sed -i 's/cells = { cells, cells }/cells = { cells, cells + 1 }/' "$tmp/team/parts/layout.lua"
check "after editing layout.lua's function" run_log layout
check "editing layout.lua's function recomputes everything after it" test "$(computed layout)" = "layout rock scatter export"

# a stage edited on its own runs on its inputs from the cache: they come back
# as what they were (the plants a strata.Points, the ground a strata.Mesh)
sed -i 's/local version = 1/local version = 2/' "$tmp/team/level.lua"
check "after editing the export stage alone" run_log export_only
check "only the export runs again" test "$(computed export_only)" = "export"

# an input file another tool rewrote
printf 'v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 2\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' > "$tmp/team/rock.obj"
check "after rewriting rock.obj" run_log input
check "a changed input file recomputes the stage that loaded it and those after" test "$(computed input)" = "rock scatter export"

# damaged entries: a flipped byte, a truncated file: detected, removed, recomputed
check "warm before damage" run_log dmg0
for f in $(find "$cache" -type f ! -name CACHEDIR.TAG); do
  printf '\xff\xfe' | dd of="$f" bs=1 seek=$(( $(stat -c %s "$f") / 2 )) conv=notrunc status=none
done
check "run after a flipped byte in every entry" run_log dmg1
check "the damaged entries are reported" grep -q "damaged cache entry" "$tmp/dmg1.log"
check "a damaged entry is recomputed, not trusted" test "$(computed dmg1)" = "layout rock scatter export"
check "and the outputs are right" same_outputs dmg1 dmg0
for f in $(find "$cache" -type f ! -name CACHEDIR.TAG); do truncate -s $(( $(stat -c %s "$f") / 3 )) "$f"; done
check "run after truncating every entry" run_log dmg2
check "a truncated entry is recomputed" test "$(computed dmg2)" = "layout rock scatter export"
check "outputs after the truncated entries" same_outputs dmg2 dmg0

# the sandbox: the cache works there too
check "sandboxed cold" run_log sbx --sandbox --cache "$tmp/sbx-cache"
check "sandboxed warm" run_log sbx --sandbox --cache "$tmp/sbx-cache"
check "the cache works under --sandbox" test "$(cached sbx)" = "layout rock scatter export"
check "sandboxed outputs" same_outputs sbx dmg0

# two runs sharing a cold cache at once: both succeed with the same outputs
( run_log par1 --cache "$tmp/par-cache" ) & ( run_log par2 --cache "$tmp/par-cache" ) & wait
check "concurrent runs agree" same_outputs par1 par2
check "and agree with the reference" same_outputs par1 dmg0
check "no temporaries left" test -z "$(find "$tmp/par-cache" -name '*.tmp-*')"

# a size cap: the least recently used entries go
check "capped run" run_log cap --cache "$tmp/cap-cache" --cache-size 0.00001
total=$(find "$tmp/cap-cache" -type f ! -name CACHEDIR.TAG -printf '%s\n' | awk '{s += $1} END {print s + 0}')
check "the cache stays under its cap ($total bytes)" test "$total" -le 10737

# --no-cache stores nothing; cache clear empties it
check "no cache run" "$bin" run "$recipe" --out "$tmp/nc/out" --no-cache --quiet
check "--no-cache makes no cache" test ! -e "$tmp/nc/.strata-cache"
check "cache clear" "$bin" cache clear --out "$tmp/cold"
check "cache clear leaves no entry" test -z "$(find "$cache" -type f ! -name CACHEDIR.TAG)"
check "after clear" run_log cleared
check "after clear every stage runs" test "$(computed cleared)" = "layout rock scatter export"
mkdir -p "$tmp/notcache"; touch "$tmp/notcache/keep"
expect_fail "cache clear refuses a folder that is not a cache" "not a strata stage cache" -- "$bin" cache clear --cache "$tmp/notcache"
check "and leaves it alone" test -f "$tmp/notcache/keep"
expect_fail "bad --cache-size" "--cache-size" -- "$bin" run "$recipe" --cache-size -2
# a file the stage read that cannot be hashed afterwards: not stored, never stored without it
mkdir -p "$tmp/gone"; cp "$tmp/team/rock.obj" "$tmp/gone/rock.obj"
cat > "$tmp/gone/gone.lua" <<EOF2
local S = require "strata"
S.stage("gone", function() local m = S.load "rock.obj"; os.remove("$tmp/gone/rock.obj"); return m end)
EOF2
check "a stage whose input vanished" "$bin" run "$tmp/gone/gone.lua" --out "$tmp/gone/out" > "$tmp/gone.log" 2>&1
check "is not cached, and says why" grep -q "not cached (it read or returned a file that cannot be hashed" "$tmp/gone.log"
# what a stage depends on, case by case (each recipe prints its answer; the
# second run changes one thing and must print the new answer)
mkdir -p "$tmp/k/parts"
answer() { "$bin" run "$tmp/k/$1.lua" --out "$tmp/k/out_$1" --quiet "${@:2}" 2>&1 | tail -1; }
# two functions on one line: told apart by their code
cat > "$tmp/k/oneline.lua" <<'EOF2'
local S = require "strata"
local P = S.params { mode = "a" }
local op = P.mode == "a" and function(x) return x + 1 end or function(x) return x * 100 end
print(S.stage("s", function() return op(5) end))
EOF2
answer oneline > /dev/null
check "two functions on one line are told apart" test "$(answer oneline -p mode=b)" = "500"
# an object's behaviour in its metatable
cat > "$tmp/k/meta.lua" <<'EOF2'
local S = require "strata"
local P = S.params { k = 2 }
local obj = setmetatable({}, { __index = { k = P.k } })
print(S.stage("s", function() return obj.k * 10 end))
EOF2
answer meta > /dev/null
check "an upvalue's metatable is part of the key" test "$(answer meta -p k=3)" = "30"
# iterating a parameter table reads its keys
cat > "$tmp/k/pairs.lua" <<'EOF2'
local S = require "strata"
local P = S.params { biomes = { a = 1, b = 2 } }
print(S.stage("s", function() local n = 0; for _, v in pairs(P.biomes) do n = n + v end; return n end))
EOF2
answer pairs > /dev/null
sed -i 's/b = 2 }/b = 2, c = 4 }/' "$tmp/k/pairs.lua"
check "a key added to a parameter table re-runs a stage that iterates it" test "$(answer pairs)" = "7"
# a part required inside the stage, and a file run with dofile
printf 'return { v = 1 }\n' > "$tmp/k/parts/val.lua"
cat > "$tmp/k/req.lua" <<'EOF2'
local S = require "strata"
print(S.stage("s", function() return require("parts.val").v end))
EOF2
answer req > /dev/null
printf 'return { v = 2 }\n' > "$tmp/k/parts/val.lua"
check "a part required inside a stage is one of its inputs" test "$(answer req)" = "2"
# a stage that changes a value outside itself is not stored
cat > "$tmp/k/side.lua" <<'EOF2'
local S = require "strata"
local registry = { count = -1 }
S.stage("a", function() registry.count = 42 end)
print(S.stage("b", function() return registry.count end))
EOF2
answer side > /dev/null
check "a stage's effect on an upvalue survives a warm run" test "$(answer side)" = "42"
# the run's settings: S.output_dir is per run
cat > "$tmp/k/od.lua" <<'EOF2'
local S = require "strata"
print(S.stage("s", function() return (S.output_dir:match("[^/]*$")) end))
EOF2
"$bin" run "$tmp/k/od.lua" --out "$tmp/k/od1" --quiet > /dev/null
check "S.output_dir is read per run" test "$("$bin" run "$tmp/k/od.lua" --out "$tmp/k/od2" --quiet | tail -1)" = "od2"
# the sandbox cannot reach the cache's primitives
cat > "$tmp/k/sb.lua" <<'EOF2'
local core = require "strata.core"
print(core._cache_write == nil and core._file_hash == nil and core._cache_evict == nil and "hidden" or "exposed")
EOF2
check "a sandboxed recipe cannot reach the cache's file functions" test "$(answer sb --sandbox)" = "hidden"
# --cache with ".." in it
mkdir -p "$tmp/k/sub"
abs_bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
check "a --cache path with .. works" bash -c "cd '$tmp/k/sub' && '$abs_bin' run '$tmp/k/meta.lua' --out '$tmp/k/o_dd' --cache ../dd --quiet && '$abs_bin' run '$tmp/k/meta.lua' --out '$tmp/k/o_dd' --cache ../dd 2>&1 | grep -q cached"
finish
