#!/usr/bin/env bash
# The progress display. Not on a terminal: plain lines for an operation
# longer than 2 s (at most three at 25/50/75 % and one with its time), none
# with --quiet. On a terminal (a pty from script(1), when there is one): a
# bar line redrawn in place that never mixes into the other output (S.log,
# warnings, print) and is erased when the run ends.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp"

# one long operation (volume.from_mesh reports as it goes), with output around it
cat > prog.lua <<'EOF'
local S = require "strata"
local P = S.params { voxel = 0.035 }
S.log("start")
local v = S.stage("vol", function()
  return S.volume.from_mesh(S.sphere { radius = 10, segments = 48 }, { voxel = P.voxel })
end)
S.warn("a warning after the long step")
io.stderr:write("a line written "); io.stderr:flush(); io.stderr:write("in two parts\n")
print("printed on stdout")
S.log("done")
EOF

"$bin" run prog.lua --no-cache --out o --threads 1 >plain.out 2>plain.err; rc=$?
check "plain run exits 0, got $rc" test "$rc" -eq 0
check "plain: the operation's time on one line" grep -qE '^strata: volume\.from_mesh: [0-9]+\.[0-9] s$' plain.err
n=$(grep -c '^strata: volume\.from_mesh' plain.err)
check "plain: at most four lines for the operation, got $n" test "$n" -ge 1 -a "$n" -le 4
check "plain: progress lines are 25/50/75 %" test -z "$(grep '^strata: volume\.from_mesh: [0-9]*%' plain.err | grep -vE ': (25|50|75)% after [0-9.]+ s$')"
check "plain: no carriage returns or escapes" test -z "$(tr -d '\n' < plain.err | tr -dc '\r\033')"
check "plain: the log lines are whole" grep -qx '\[prog\] stage vol .* s' plain.err
check "plain: stdout is untouched" test "$(cat plain.out)" = "printed on stdout"

"$bin" run prog.lua --no-cache --out o --threads 1 --quiet >quiet.out 2>quiet.err
check "--quiet: no progress" test -z "$(grep 'volume' quiet.err)"

# a short operation gets no line at all
"$bin" run prog.lua --no-cache --out o -p voxel=1 2>short.err >/dev/null
check "plain: nothing for a short operation" test -z "$(grep '^strata: volume' short.err)"

# on a terminal
if script -qefc true /dev/null >/dev/null 2>&1; then
  script -qefc "'$bin' run prog.lua --no-cache --out o --threads 1" /dev/null > tty.txt; rc=$?
  check "terminal run exits 0, got $rc" test "$rc" -eq 0
  check "terminal: a bar was drawn in place" grep -qa $'\rvolume\.from_mesh \[' tty.txt
  check "terminal: it shows a percentage and the time" grep -qaE 'volume\.from_mesh \[[#-]+\] +[0-9]+%  [0-9]+\.[0-9] s' tty.txt
  # what the terminal shows once every \r and erase is applied
  cat > vis.awk <<'EOF'
{
  line = $0
  gsub(/\033\[K/, "\001", line)
  screen = ""
  n = split(line, segs, "\r")
  for (s = 1; s <= n; s++) {
    cur = 0
    m = split(segs[s], parts, "\001")
    for (p = 1; p <= m; p++) {
      t = parts[p]
      screen = substr(screen, 1, cur) t substr(screen, cur + length(t) + 1)
      cur += length(t)
      if (p < m) screen = substr(screen, 1, cur)
    }
  }
  print screen
}
EOF
  awk -f vis.awk tty.txt > screen.txt
  check "terminal: no bar is left on the screen" test -z "$(grep -a 'volume\.from_mesh \[' screen.txt)"
  check "terminal: the stage line is whole" grep -qax '\[prog\] stage vol .* s' screen.txt
  check "terminal: the warning is whole" grep -qax 'strata: warning: .*a warning after the long step' screen.txt
  check "terminal: a line written in two parts is whole" grep -qax 'a line written in two parts' screen.txt
  check "terminal: print() is whole" grep -qax 'printed on stdout' screen.txt
  check "terminal: the log lines keep their order" test "$(grep -a '^\[prog\]' screen.txt | cut -c1-12 | tr '\n' '|')" = "[prog] start|[prog] stage|[prog] done|"
  check "terminal: no line mixes the bar into other text" test -z "$(grep -a '\[[#= -]*\]' screen.txt)"
  check "terminal: no plain progress lines" test -z "$(grep -a '^strata: volume' screen.txt)"
  script -qefc "'$bin' run prog.lua --no-cache --out o --threads 1 --quiet" /dev/null > ttyq.txt
  check "terminal --quiet: no bar" test -z "$(grep -a 'volume\.from_mesh' ttyq.txt)"
else
  echo "no pty (script -c failed): the terminal display is not checked"
fi
finish
