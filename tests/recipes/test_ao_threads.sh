#!/usr/bin/env bash
# Ambient occlusion gives the same values for 1 and 2 threads (issue 12): the
# Lua test prints a hash of its AO array.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
"$bin" run tests/lua/test_ao.lua --out "$tmp/t1" --threads 1 | grep "^ao hash" > "$tmp/h1"
"$bin" run tests/lua/test_ao.lua --out "$tmp/t2" --threads 2 | grep "^ao hash" > "$tmp/h2"
check "AO hash printed" test -s "$tmp/h1"
check "AO identical for --threads 1 and 2" cmp -s "$tmp/h1" "$tmp/h2"
finish
