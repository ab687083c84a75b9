#!/usr/bin/env bash
# The registry's subcommands: strata help, strata params, strata stubs, strata doc.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

# strata help: every operation by kind; one in full
"$bin" help > "$tmp/index.txt"; check "help exits 0" test $? -eq 0
check "help lists S.grid" grep -q '^  S.grid ' "$tmp/index.txt"
check "help lists displace" grep -qE '^  (mesh|geometry):displace ' "$tmp/index.txt"
check "help lists volume:union" grep -q '^  volume:union ' "$tmp/index.txt"
"$bin" help mesh:displace > "$tmp/displace.txt"; check "help OP exits 0" test $? -eq 0
check "help OP shows the signature" grep -qE '^(mesh|geometry):displace' "$tmp/displace.txt"
check "help OP shows options" grep -q '^options:' "$tmp/displace.txt"
check "help OP shows returns" grep -q '^returns:' "$tmp/displace.txt"
check "help OP shows an example" grep -q '^example:' "$tmp/displace.txt"
"$bin" help S.volume.from_mesh | grep -q 'voxel' ; check "help of a module function" test $? -eq 0
expect_fail "help of an unknown name" "no operation 'subdivid' (did you mean 'subdivide'?)" -- "$bin" help subdivid

# strata params: every parameter, default, type, comment; runs no stage, writes nothing
"$bin" params recipes/canyon.lua --out "$tmp/params-out" -p voxel=0.4 > "$tmp/params.txt"
check "params exits 0" test $? -eq 0
check "params lists voxel with its comment" grep -q '^  voxel .*number .*0.5 .*0.4 .*metres per voxel' "$tmp/params.txt"
check "params lists nested names" grep -q '^  terrain.amplitude ' "$tmp/params.txt"
check "params writes no outputs" test ! -e "$tmp/params-out"
printf 'local S = require "strata"\nS.stage("x", function() error("ran a stage") end)\n' > "$tmp/noparams.lua"
"$bin" params "$tmp/noparams.lua" --out "$tmp/np" > "$tmp/np.txt"; check "params of a recipe without S.params" test $? -eq 0
check "params says there are none" grep -q 'declares no parameters' "$tmp/np.txt"
expect_fail "params checks -p values" "expected a number" -- "$bin" params recipes/canyon.lua -p voxel=big --out "$tmp/o"

# strata stubs: valid Lua naming every operation
"$bin" stubs "$tmp/stubs" > /dev/null; check "stubs exits 0" test $? -eq 0
check "stubs file exists" test -s "$tmp/stubs/strata.lua"
check "stub is LuaCATS meta" grep -q '^---@meta' "$tmp/stubs/strata.lua"
check "stub declares strata.Mesh" grep -q '^---@class strata.Mesh : strata.Geometry' "$tmp/stubs/strata.lua"
printf 'assert(loadfile("%s"))\n' "$tmp/stubs/strata.lua" > "$tmp/load_stub.lua"
"$bin" run "$tmp/load_stub.lua" --out "$tmp/ls" --quiet; check "the stub is valid Lua" test $? -eq 0
# every operation that help lists is a function in the stub
missing=0
while read -r name; do
  case $name in
    *:*) pat="function ${name%%:*}:${name#*:}(" ;;
    *) pat="function $name(" ;;
  esac
  kind=${name%%:*}
  case $name in *:*) pat="function $(tr '[:lower:]' '[:upper:]' <<<"${kind:0:1}")${kind:1}:${name#*:}(" ;; esac
  grep -qF "$pat" "$tmp/stubs/strata.lua" || { missing=$((missing + 1)); echo "stub lacks $name" >&2; }
done < <(grep -E '^  [A-Za-z]' "$tmp/index.txt" | awk '{print $1}')
check "the stub names every operation help lists" test "$missing" -eq 0
check "the stub gives S.grid's options" grep -q '^---@field cells? ' "$tmp/stubs/strata.lua"

# strata doc: the committed reference is what the registry makes
"$bin" doc --check docs/lua-api.md; check "docs/lua-api.md matches the registry" test $? -eq 0
cp docs/lua-api.md "$tmp/api.md"
sed -i 's/^#### `S.grid{.*/#### `S.grid{stale}`/' "$tmp/api.md"
expect_fail "doc --check finds a stale reference" "differs from the registry" -- "$bin" doc --check "$tmp/api.md"
"$bin" doc --write "$tmp/api.md" > /dev/null; check "doc --write repairs it" cmp -s "$tmp/api.md" docs/lua-api.md

finish
