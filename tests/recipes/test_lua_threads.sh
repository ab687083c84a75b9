#!/usr/bin/env bash
# Ambient occlusion, scatter and regional carving give the same values for 1
# and 2 threads (issues 12 and 14): each Lua test prints a hash line ("ao hash
# ...", "scatter hash ..." over a three-rule scatter on 20 000 triangles,
# "carve hash ..." over its carved levels) for the two runs to agree on.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"
for pair in "test_ao:ao hash" "test_scatter:scatter hash" "test_carve:carve hash"; do
  t=${pair%%:*}; what=${pair#*:}
  "$bin" run "tests/lua/$t.lua" --out "$tmp/$t.1" --threads 1 | grep "^$what" > "$tmp/$t.h1"
  "$bin" run "tests/lua/$t.lua" --out "$tmp/$t.2" --threads 2 | grep "^$what" > "$tmp/$t.h2"
  check "$what printed" test -s "$tmp/$t.h1"
  check "$what identical for --threads 1 and 2" cmp -s "$tmp/$t.h1" "$tmp/$t.h2"
done
finish
