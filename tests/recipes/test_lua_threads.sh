#!/usr/bin/env bash
# Ambient occlusion, scatter and regional carving give the same values for 1
# and 2 threads (issues 12 and 14): each Lua test prints a hash line ("ao hash
# ...", "scatter hash ..." over a three-rule scatter on 20 000 triangles,
# "carve hash ..." over its carved levels) for the two runs to agree on. The
# carve runs once more without the huge-page restart (STRATA_HUGEPAGES=0, see
# runtime/cli/main.c): the memory's layout must not change a result.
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
STRATA_HUGEPAGES=0 "$bin" run tests/lua/test_carve.lua --out "$tmp/test_carve.4k" --threads 2 | grep "^carve hash" > "$tmp/test_carve.h4k"
check "carve hash identical with and without huge pages" cmp -s "$tmp/test_carve.h2" "$tmp/test_carve.h4k"
finish
