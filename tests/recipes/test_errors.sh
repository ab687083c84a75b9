#!/usr/bin/env bash
# Bad input: a one-line cause naming the file and line, a non-zero exit, and no
# partial or lost output.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

printf 'local S = require "strata"\nlocal x = = 1\n' > "$tmp/bad_syntax.lua"
expect_fail "syntax error" "bad_syntax.lua:2:" -- "$bin" run "$tmp/bad_syntax.lua" --out "$tmp/o"
printf 'local S = require "strata"\n\nS.grid { cells = {0, 1} }\n' > "$tmp/bad_call.lua"
expect_fail "runtime error names the line" "bad_call.lua:3: S.grid: option 'cells'" -- "$bin" run "$tmp/bad_call.lua" --out "$tmp/o"
expect_fail "unknown -p key" "unknown parameter 'nope'" -- "$bin" run recipes/canyon.lua -p nope=1 --out "$tmp/o"
expect_fail "unknown -p key lists known keys" "terrain.amplitude" -- "$bin" run recipes/canyon.lua -p terrain.nope=1 --out "$tmp/o"
expect_fail "unknown -p key names the recipe line" "canyon.lua:" -- "$bin" run recipes/canyon.lua -p nope=1 --out "$tmp/o"
# a number parameter takes any number; the operation that needs a whole one says so
expect_fail "a fractional seed" "option 'seed' must be a whole number, got 1.5" -- "$bin" run recipes/canyon.lua -p seed=1.5 --out "$tmp/o"
expect_fail "wrong -p number" "expected a number" -- "$bin" run recipes/canyon.lua -p voxel=big --out "$tmp/o"
expect_fail "-p without =" "expected key.path=value" -- "$bin" run recipes/canyon.lua -p seed --out "$tmp/o"
expect_fail "bad --threads" "--threads 0" -- "$bin" run recipes/canyon.lua --threads 0
expect_fail "missing recipe" "recipe not found" -- "$bin" run "$tmp/none.lua"
expect_fail "NaN voxel" "voxel" -- "$bin" run recipes/canyon.lua -p voxel=nan --out "$tmp/o"

# malformed inputs: the loader names the file and line / offset
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' > "$tmp/bad.obj"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n' > "$tmp/bad.ply"
printf 'glTF\002\000\000\000\377\377\000\000' > "$tmp/bad.glb"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\001\002' > "$tmp/huge.ply"
for f in bad.obj bad.ply bad.glb huge.ply; do
  printf 'local S = require "strata"\nS.load("%s")\n' "$tmp/$f" > "$tmp/load_$f.lua"
  expect_fail "malformed $f" "$tmp/$f" -- "$bin" run "$tmp/load_$f.lua" --out "$tmp/o"
done
expect_fail "obj error names the line" "bad.obj:4" -- "$bin" run "$tmp/load_bad.obj.lua" --out "$tmp/o"
expect_fail "obj error names the recipe line" "load_bad.obj.lua:2:" -- "$bin" run "$tmp/load_bad.obj.lua" --out "$tmp/o"

# no partial output: a run that saves a file and then fails leaves the old outputs alone
mkdir -p "$tmp/keep"
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "a.obj")\n' > "$tmp/good.lua"
check "good run" "$bin" run "$tmp/good.lua" --out "$tmp/keep" --quiet
before=$(sha256sum "$tmp/keep/a.obj")
printf 'local S = require "strata"\nS.grid { size = {2, 2}, cells = {3, 3} }:save(S.out "a.obj")\nS.grid { size = {2, 2}, cells = {3, 3} }:save(S.out "b.obj")\nerror("stop here")\n' > "$tmp/fails.lua"
expect_fail "failing run" "fails.lua:4: stop here" -- "$bin" run "$tmp/fails.lua" --out "$tmp/keep"
check "old output kept" test "$(sha256sum "$tmp/keep/a.obj")" = "$before"
check "no new output from a failed run" test ! -e "$tmp/keep/b.obj"
check "no temporary files left" bash -c "[ -z \"\$(ls -A '$tmp/keep' | grep -v -e '^a.obj$' -e '^.strata-outputs$')\" ]"
# parameters: list elements by index, a params file, -p over the file
printf 'local S = require "strata"\nlocal P = S.params { list = {1, 2, 3}, flag = false, n = 2 }\nassert(P.list[2] == 9 and P.flag == true and P.n == 5, "got " .. P.list[2] .. " " .. tostring(P.flag) .. " " .. P.n)\n' > "$tmp/params.lua"
printf '# look\nflag = yes\nn = 4\n' > "$tmp/look.txt"
check "list index, params file, -p wins" "$bin" run "$tmp/params.lua" --out "$tmp/p" --quiet -p list.2=9 --params "$tmp/look.txt" -p n=5
printf 'flag\n' > "$tmp/bad_look.txt"
expect_fail "bad params file line" "bad_look.txt:1: expected key.path=value" -- "$bin" run "$tmp/params.lua" --params "$tmp/bad_look.txt"
expect_fail "bad --memory-cap" "--memory-cap" -- "$bin" run "$tmp/params.lua" --memory-cap -1
expect_fail "memory cap refuses the volume" "(--memory-cap)" -- "$bin" run recipes/canyon.lua --memory-cap 0.06 --quiet --out "$tmp/o"
check "refusals keep peak memory under the cap" "$bin" run tests/recipes/check_cap.lua --memory-cap 0.25 --quiet --out "$tmp/cap"

# a failed run into a new folder leaves no folder
expect_fail "failing run, new folder" "fails.lua:4: stop here" -- "$bin" run "$tmp/fails.lua" --out "$tmp/never"
check "no folder from a failed run" test ! -e "$tmp/never"
# errors name the output folder, never the staging folder
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "a.fbx")\n' > "$tmp/ext.lua"
expect_fail "unknown extension names the output path" "$tmp/keep/a.fbx: unknown mesh file extension" -- "$bin" run "$tmp/ext.lua" --out "$tmp/keep"

# SIGTERM (what timeout and CI send) stops cleanly: no staging folder, old outputs kept
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "b.obj")\nwhile true do end\n' > "$tmp/spin.lua"
"$bin" run "$tmp/spin.lua" --out "$tmp/keep" --quiet 2>/dev/null & pid=$!
sleep 1; kill -TERM $pid; wait $pid; rc=$?
check "SIGTERM exits non-zero" test "$rc" -ne 0
check "SIGTERM leaves no staging folder" bash -c "[ -z \"\$(ls -A '$tmp/keep' | grep -v -e '^a.obj$' -e '^.strata-outputs$')\" ]"
# a recipe that catches the stop with pcall still stops, with no outputs
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "c.obj")\nfor i = 1, 1e12 do pcall(function() for j = 1, 1e6 do end end) end\n' > "$tmp/swallow.lua"
"$bin" run "$tmp/swallow.lua" --out "$tmp/keep" --quiet 2>/dev/null & pid=$!
sleep 1; kill -INT $pid; wait $pid; rc=$?
check "a swallowed signal still fails the run" test "$rc" -ne 0
check "a swallowed signal writes no outputs" test ! -e "$tmp/keep/c.obj"
# leftovers of a run killed outright (dead pid) are removed by the next run
mkdir -p "$tmp/keep/.staging-999999999" && touch "$tmp/keep/.staging-999999999/x" "$tmp/keep/.a.obj.tmp.999999999.1"
check "next run" "$bin" run "$tmp/good.lua" --out "$tmp/keep" --quiet
check "stale staging removed" test ! -e "$tmp/keep/.staging-999999999"
check "stale temp file removed" test ! -e "$tmp/keep/.a.obj.tmp.999999999.1"
# outputs a run no longer writes are removed; files strata did not write stay
mkdir -p "$tmp/man" && echo mine > "$tmp/man/notes.txt"
printf 'local S = require "strata"\nlocal g = S.grid { size = {1, 1}, cells = {1, 1} }\ng:save(S.out "a.obj")\ng:save(S.out "sub/b.obj")\n' > "$tmp/two.lua"
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "a.obj")\n' > "$tmp/one.lua"
check "two outputs" "$bin" run "$tmp/two.lua" --out "$tmp/man" --quiet
check "both written" test -e "$tmp/man/sub/b.obj"
check "one output" "$bin" run "$tmp/one.lua" --out "$tmp/man" --quiet
check "the output no longer written is removed" test ! -e "$tmp/man/sub/b.obj"
check "its emptied folder too" test ! -e "$tmp/man/sub"
check "the kept output stays" test -e "$tmp/man/a.obj"
check "a file strata did not write stays" test -e "$tmp/man/notes.txt"
finish
