#!/usr/bin/env bash
# --preview without S.preview renders the meshes the recipe saved. save keeps
# the geometry itself, only when the run previews: a mesh <close>d or dropped
# after its save still previews, and a run without --preview keeps nothing.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

cat > "$tmp/closed.lua" <<'EOF'
local S = require "strata"
local core = require "strata.core"
do
  local m <close> = S.grid { size = { 4, 4 }, cells = { 4, 4 } }
  m:save(S.out "closed.obj")
end
do -- dropped and collected
  S.grid { size = { 2, 2 }, cells = { 2, 2 }, center = { 5, 0, 0 } }:save(S.out "dropped.obj")
end
collectgarbage(); collectgarbage()
-- points and curves are saved but not previewed
S.points { { 0, 0, 0 } }:save(S.out "pts.ply")
local n = S.previewing and 2 or 0
assert(#core.saved() == n, "saved meshes remembered: " .. #core.saved() .. ", expected " .. n)
-- core.saved() returns fresh objects: closing them leaves the list intact
do local first <close> = core.saved()[1] end
assert(#core.saved() == n)
if S.previewing then assert(core.saved()[1]:point_count() == 25) end
EOF

check "a <close>d saved mesh previews" "$bin" run "$tmp/closed.lua" --out "$tmp/p" --preview --quiet
check "preview.png written" test -s "$tmp/p/preview.png"
check "the saved files are there" test -s "$tmp/p/closed.obj" -a -s "$tmp/p/dropped.obj"
check "without --preview nothing is remembered" "$bin" run "$tmp/closed.lua" --out "$tmp/n" --quiet
check "without --preview no preview.png" test ! -e "$tmp/n/preview.png"

# the preview still fails loudly when there is nothing to render, not at "?"
printf 'local S = require "strata"\nS.points { { 0, 0, 0 } }:save(S.out "p.ply")\n' > "$tmp/none.lua"
err=$("$bin" run "$tmp/none.lua" --out "$tmp/none" --preview 2>&1 >/dev/null)
check "no saved mesh: a warning, no preview.png" test ! -e "$tmp/none/preview.png"
check "no saved mesh: the warning says why" grep -qF "saved no mesh" <<<"$err"
finish
