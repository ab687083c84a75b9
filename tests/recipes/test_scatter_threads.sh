#!/usr/bin/env bash
# Scatter gives the same instances for 1 and 2 threads (issue 12): the Lua
# test prints a hash of a three-rule scatter over 20 000 triangles.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
"$bin" run tests/lua/test_scatter.lua --out "$tmp/t1" --threads 1 | grep "^scatter hash" > "$tmp/h1"
"$bin" run tests/lua/test_scatter.lua --out "$tmp/t2" --threads 2 | grep "^scatter hash" > "$tmp/h2"
check "scatter hash printed" test -s "$tmp/h1"
check "scatter identical for --threads 1 and 2" cmp -s "$tmp/h1" "$tmp/h2"
finish
