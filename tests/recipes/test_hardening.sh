#!/usr/bin/env bash
# Defects a hostile review found in the host (issue: hardening), one check each:
# the memory cap's holes, --out that escapes, staging paths in caught errors,
# NaN spelled "-nan", stops that a run ignored.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
printf 'local S = require "strata"\nS.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "g.obj")\n' > "$tmp/g.lua"

# --out: empty, the root folder, an existing file, the current folder: refused, nothing written
expect_fail "--out empty" '--out "": the output folder is empty' -- "$bin" run "$tmp/g.lua" --out ""
check "nothing written to /" test ! -e /g.obj -a ! -e /.strata-outputs
expect_fail "--out /" "the root folder cannot be an output folder" -- "$bin" run "$tmp/g.lua" --out /
echo x > "$tmp/file"
expect_fail "--out a file" "exists and is not a folder" -- "$bin" run "$tmp/g.lua" --out "$tmp/file"
expect_fail "--out the current folder" "holds the current folder" -- bash -c "cd '$tmp' && '$bin' run g.lua --out ."
expect_fail "--out the recipe's folder" "holds the recipe" -- "$bin" run "$tmp/g.lua" --out "$tmp"

# the memory cap: a cap that rounds to nothing is refused, not replaced by the default
expect_fail "--memory-cap 1e-12" "a run needs at least 16 MiB" -- "$bin" run "$tmp/g.lua" --memory-cap 1e-12 --out "$tmp/o"
expect_fail "--memory-cap below what strata holds" "is below what strata holds before running anything" -- "$bin" run "$tmp/g.lua" --memory-cap 0.016 --out "$tmp/o"
# a refusal says what the cap is
expect_fail "the refusal names the cap" "the memory cap is" -- "$bin" run recipes/canyon.lua --memory-cap 0.06 --quiet --out "$tmp/o"
# Lua's own memory counts (without the sandbox too)
printf 'local S = require "strata"\nlocal t = {}\nfor i = 1, 1e9 do t[i] = {i, i, i} end\n' > "$tmp/lua_mem.lua"
expect_fail "Lua memory under --memory-cap" "lua_mem.lua:3: stopped: the recipe's Lua data" -- "$bin" run "$tmp/lua_mem.lua" --memory-cap 0.08 --out "$tmp/o"

# errors caught with pcall name the output folder, never the staging folder
printf 'local S = require "strata"\nlocal ok, e = pcall(function() S.grid { size = {1, 1}, cells = {1, 1} }:save(S.out "x.fbx") end)\nassert(not ok)\nassert(not e:find("staging", 1, true), e)\nassert(e:find(S.output_dir, 1, true), e)\n' > "$tmp/pcall_path.lua"
check "a caught error names the output folder" "$bin" run "$tmp/pcall_path.lua" --quiet --out "$tmp/o"

# NaN is spelled NaN, never -nan
printf 'local S = require "strata"\nS.grid { size = {0/0, 1}, cells = {1, 1} }\n' > "$tmp/nan.lua"
expect_fail "NaN in a message" "option 'size'[1] must be a finite number, got NaN" -- "$bin" run "$tmp/nan.lua" --out "$tmp/o"

# --timeout without the sandbox; its value is checked
printf 'local S = require "strata"\nlocal x = 0\nwhile true do x = x + 1 end\n' > "$tmp/spin.lua"
expect_fail "--timeout" "spin.lua:3: stopped: the --timeout of 0.5 s passed" -- "$bin" run "$tmp/spin.lua" --timeout 0.5 --out "$tmp/o"
"$bin" run "$tmp/spin.lua" --timeout 0.5 --out "$tmp/o" 2>/dev/null; rc=$?
check "--timeout exits 124, got $rc" test "$rc" -eq 124
expect_fail "--timeout 0" "--timeout 0: expected a positive number of seconds" -- "$bin" run "$tmp/spin.lua" --timeout 0
# a timeout inside a long C call lands too (the volume stage polls the stop flag)
"$bin" run recipes/canyon.lua --no-cache --timeout 2 --quiet --out "$tmp/canyon" 2>"$tmp/canyon.err"; rc=$?
check "canyon under --timeout 2: exit 124, got $rc" test "$rc" -eq 124
check "canyon under --timeout 2: no outputs" test ! -e "$tmp/canyon"
finish
