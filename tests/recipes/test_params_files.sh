#!/usr/bin/env bash
# --params FILE in its three forms (key=value lines, FILE.lua, FILE.json),
# several of them with -p in command-line order (a later one wins), their
# errors (file, line, column), and `strata params` naming where each value
# came from.
set -uo pipefail
bin=$(realpath "$1"); tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"; cd "$tmp"

# the recipe prints what it got
cat > r.lua <<'EOF'
local S = require "strata"
local P = S.params { seed = 7, voxel = 0.5, name = "a", flag = false,
  terrain = { amplitude = 10, rough = 0.3 }, list = { 1, 2, 3 } }
io.write(string.format("seed=%s voxel=%s name=%s flag=%s amp=%s rough=%s list=%s,%s,%s\n", P.seed, P.voxel, P.name,
  tostring(P.flag), P.terrain.amplitude, P.terrain.rough, P.list[1], P.list[2], P.list[3]))
EOF
cat > team.lua <<'EOF'
-- the team's settings
return {
  seed = 3,
  terrain = { amplitude = 25 },
  list = { [2] = 9 },
  flag = true,
}
EOF
printf '{\n  "seed": 4,\n  "terrain": {"rough": 0.5},\n  "list": [5, 6],\n  "name": "x"\n}\n' > site.json
printf '# a look\nseed = 8\nvoxel=0.25\n' > look.txt
run() { "$bin" run r.lua --out o --quiet "$@"; }

check "a Lua file: nested tables and list items" test "$(run --params team.lua)" = \
  "seed=3 voxel=0.5 name=a flag=true amp=25 rough=0.3 list=1,9,3"
check "a JSON file: objects, arrays, strings" test "$(run --params site.json)" = \
  "seed=4 voxel=0.5 name=x flag=false amp=10 rough=0.5 list=5,6,3"
check "a key=value file" test "$(run --params look.txt)" = \
  "seed=8 voxel=0.25 name=a flag=false amp=10 rough=0.3 list=1,2,3"
check "later files win, -p last" test "$(run --params team.lua --params site.json -p seed=5)" = \
  "seed=5 voxel=0.5 name=x flag=true amp=25 rough=0.5 list=5,6,3"
check "command-line order: a file after -p wins" test "$(run -p seed=5 --params site.json)" = \
  "seed=4 voxel=0.5 name=x flag=false amp=10 rough=0.5 list=5,6,3"
check "three files in order" test "$(run --params site.json --params look.txt --params team.lua)" = \
  "seed=3 voxel=0.25 name=x flag=true amp=25 rough=0.5 list=5,9,3"
printf '{"seed": 3.5, "voxel": 1}\n' > num.json
check "JSON numbers: a whole number for a float default, a fraction for an integer one" test "$(run --params num.json)" = \
  "seed=3.5 voxel=1.0 name=a flag=false amp=10 rough=0.3 list=1,2,3"
# the sandbox reads the params files the host was given
cat > sb.lua <<'EOF'
local S = require "strata"
local P = S.params { seed = 7, flag = false, terrain = { amplitude = 1 }, list = { 1, 2 } }
assert(P.seed == 3, "seed " .. tostring(P.seed))
EOF
check "a Lua params file with --sandbox" "$bin" run sb.lua --out o --quiet --sandbox --params team.lua

# errors: the file and its line (JSON: and column), exit status 2, no traceback
fails() { # WHAT PATTERN FILE CONTENT
  printf '%b' "$4" > "$3"
  expect_fail "$1" "$2" -- "$bin" run r.lua --out o --params "$3"
  "$bin" run r.lua --out o --params "$3" >/dev/null 2>err.txt; local rc=$?
  check "$1: exit 2, got $rc" test "$rc" -eq 2
  check "$1: no traceback" test -z "$(grep traceback err.txt)"
}
fails "Lua syntax error" "bad.lua:2: unexpected symbol near '}'" bad.lua 'return {\n  seed = }\n'
fails "Lua file returning a number" "nt.lua:2: the file must return a table of parameters" nt.lua '-- x\nreturn 5\n'
fails "Lua file returning nothing" "none.lua:1: the file must return a table of parameters (return { seed = 3 }), got nothing" none.lua 'local x = 1\n'
fails "no globals in a Lua file" "os.lua:1: attempt to index a nil value (global 'os')" os.lua 'return { seed = os.time() }\n'
fails "no io in a Lua file" "io.lua:1: attempt to index a nil value (global 'io')" io.lua 'io.open("x", "w")\nreturn {}\n'
fails "no require in a Lua file" "req.lua:1: attempt to call a nil value (global 'require')" req.lua 'require "strata"\nreturn {}\n'
fails "no string methods in a Lua file" "str.lua:1: attempt to index a string value" str.lua 'return { name = ("x"):rep(3) }\n'
fails "an endless loop in a Lua file" "loop.lua:2: the file runs too long" loop.lua 'local x = 0\nwhile true do x = x + 1 end\n'
fails "a function value" "fn.lua: 'seed' is a function" fn.lua 'return { seed = function() end }\n'
fails "NaN" "nan.lua: 'terrain.amplitude' is NaN" nan.lua 'return { terrain = { amplitude = 0/0 } }\n'
fails "a boolean key" "bk.lua: a boolean key in the table" bk.lua 'return { [true] = 1 }\n'
fails "a table inside itself" "cyc.lua: 'a.a.a" cyc.lua 'local t = {}\nt.a = t\nreturn t\n'
fails "a key given twice in a Lua file" "dup.lua: 'terrain.amplitude' is given twice" dup.lua 'return { ["terrain.amplitude"] = 1, terrain = { amplitude = 2 } }\n'
fails "a Lua value of the wrong type" "parameter 'seed' (ty.lua): expected a number, got the string \"3\"" ty.lua 'return { seed = "3" }\n'
fails "JSON syntax error: line and column" "bad.json:2:8: invalid JSON value" bad.json '{"seed": 3,\n  "x": }\n'
fails "JSON null" "null.json:2:11: 'seed' is null" null.json '{\n  "seed": null}\n'
fails "JSON not an object" "arr.json:1:1: expected an object of parameters" arr.json '[1]\n'
fails "a JSON value of the wrong type" "parameter 'flag' (jb.json:2): expected a boolean, got the number 1" jb.json '{\n "flag": 1}\n'
fails "an unknown key in JSON names its line" "unknown parameter 'sed' (from unk.json:3)" unk.json '{\n "seed": 3,\n "sed": 3}\n'
fails "a key given twice in JSON" "dupj.json:1:21: 'seed' is given twice" dupj.json '{"seed": 3, "seed": 4}\n'
fails "a bad key=value line" "bad.txt:2: expected key.path=value" bad.txt 'seed=1\nnonsense\n'
fails "a key=value value of the wrong type" "parameter 'seed' (badv.txt:1): expected a number, got 'abc'" badv.txt 'seed=abc\n'
expect_fail "a missing params file" "nope.json: cannot open params file" -- "$bin" run r.lua --out o --params nope.json
expect_fail "a missing Lua params file" "nope.lua: cannot open params file" -- "$bin" run r.lua --out o --params nope.lua
check "failed runs wrote nothing" test ! -e o/.strata-outputs -o -z "$(ls -A o 2>/dev/null | grep -v strata-outputs)"

# strata params: where each value came from
"$bin" params r.lua --params team.lua --params site.json -p voxel=0.25 -p seed=7 > list.txt
check "strata params with files exits 0" test $? -eq 0
row() { grep -E "^  $1 " list.txt | tr -s ' '; }
check "FROM heading" grep -qE '^  NAME +TYPE +DEFAULT +VALUE +FROM +COMMENT$' list.txt
check "a Lua file's value names the file" test "$(row terrain.amplitude)" = " terrain.amplitude number 10 25 team.lua"
check "a JSON value names its line" test "$(row terrain.rough)" = " terrain.rough number 0.3 0.5 site.json:3"
check "a JSON list item names its line" test "$(row list.2)" = " list.2 number 2 6 site.json:4"
check "-p is shown as -p" test "$(row voxel)" = " voxel number 0.5 0.25 -p"
check "a value set to its default still shows where" test "$(row seed)" = " seed number 7 7 -p"
check "an untouched value shows nothing" test "$(row list.3)" = " list.3 number 3"
# the columns line up: every row's VALUE starts where the heading's does
col=$(awk 'NR == 2 { print index($0, "VALUE") }' list.txt)
check "VALUE column aligned" test -z "$(awk -v c="$col" 'NR > 2 && length($0) >= c && (substr($0, c - 2, 2) != "  " || substr($0, c, 1) == " ") { print }' list.txt)"
"$bin" params r.lua --params look.txt > list2.txt
check "a key=value file names its line" grep -qE '^  voxel +number +0.5 +0.25 +look.txt:3$' list2.txt
"$bin" params r.lua > list3.txt
check "no overrides: no VALUE or FROM column" grep -qE '^  NAME +TYPE +DEFAULT +COMMENT$' list3.txt
finish
