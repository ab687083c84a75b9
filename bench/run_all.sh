#!/usr/bin/env bash
# Runs every benchmark in bench/ at its default size and writes one JSON
# report: an object keyed by benchmark, each value that bench's own JSON
# output (one object, or a list when it prints one per line), plus "date",
# "cores", "loadavg" (before and after) and "run" (per bench: wall seconds,
# exit status, and the command line, relative to the repository root).
#
#   bash bench/run_all.sh [BUILD_DIR [REPORT.json]]
#
# BUILD_DIR defaults to build; the report goes to stdout without REPORT.json.
# Progress goes to stderr. Needs python3 (as stop_latency.sh does) to put the
# report together. Environment:
#   ONLY="bench_noise canyon_scene"  run only these (names as in the report)
#   WITH_SLOW=1                      also run run_canyon.sh (0.25 m voxels, ~minutes)
#                                    and stop_latency.sh (12 interrupted canyon runs)
# fuzz.sh is never run: it builds its own clang tree and fuzzes for minutes
# per reader (docs/fuzzing.md).
#
# What runs, in order (a bench that reads another's output comes after it):
#   C (BUILD_DIR/bench/, every bench/*.c the build made): bench_foundation,
#   bench_stamp, bench_noise, bench_subdiv, bench_obj; bench_ao on the canyon's
#   terrain.glb that bench_canyon.lua writes; bench_reduce (when built: it
#   needs meshoptimizer) on reduce_inputs.lua's two meshes, as README-reduce.md.
#   Lua (strata run ... --quiet): bench_canyon, bench_detail, bench_registry,
#   bench_uv, bench_scatter, bench_export, manifold_stages, reduce_inputs,
#   canyon_scene (size 200; and canyon_scene_whole, -p carve=whole, when the
#   build has S.carve and the default is the regional carve).
#   Any other bench/*.c executable or bench/bench_*.lua runs with no arguments
#   (C) or with --out SCRATCH --quiet (Lua).
# The whole run takes about 5 minutes on 2 cores. The slow ones at their
# defaults: bench_reduce (about 80 s: strata and three meshoptimizer methods,
# two inputs, three repeats each), bench_subdiv, bench_obj (the old printf
# writer on 2 M triangles), bench_foundation, bench_noise, manifold_stages,
# reduce_inputs (20 to 30 s each), canyon_scene (10 to 20 s per carve path).
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-build}"
report="${2:-}"
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
if [ -n "$report" ]; then case "$report" in /*) ;; *) report="$PWD/$report" ;; esac; fi
[ -x "$build/strata" ] || { echo "run_all: no strata binary in $build (build it first)" >&2; exit 2; }
command -v python3 >/dev/null || { echo "run_all: needs python3" >&2; exit 2; }
cd "$here" || exit 2

scratch="$(mktemp -d "${TMPDIR:-/tmp}/strata-bench.XXXXXX")"
trap 'rm -rf "$scratch"' EXIT
res="$scratch/results"
mkdir -p "$res"
: > "$res/order"
cat /proc/loadavg > "$res/loadavg_start" 2>/dev/null || true

wanted() {
  [ -z "${ONLY:-}" ] && return 0
  case " $ONLY " in *" $1 "*) return 0 ;; esac
  return 1
}

# run NAME CMD...: stdout to results/NAME.out, stderr to NAME.err, wall seconds and exit status to NAME.meta
run() {
  local name="$1"; shift
  wanted "$name" || return 0
  echo "run_all: $name ..." >&2
  local t0 t1 rc
  t0=$(date +%s.%N)
  "$@" > "$res/$name.out" 2> "$res/$name.err"
  rc=$?
  t1=$(date +%s.%N)
  printf '%s %s\n' "$rc" "$(echo "$t1 - $t0" | bc 2>/dev/null || python3 -c "print($t1 - $t0)")" > "$res/$name.meta"
  # the command as typed from the repository root, without this run's scratch folder
  printf '%s\n' "$*" | sed -e "s#$scratch#SCRATCH#g" -e "s#$build#BUILD#g" > "$res/$name.cmd"
  echo "$name" >> "$res/order"
  echo "run_all: $name: exit $rc, $(cut -d' ' -f2 "$res/$name.meta") s" >&2
}

S="$build/strata"
B="$build/bench"
known=" "
# c NAME ARGS...: BUILD_DIR/bench/NAME (the report's key) when the build made it
c() { local n="$1"; shift; known="$known$n "; [ -x "$B/$n" ] && run "$n" "$B/$n" "$@"; }
# lua NAME ARGS...: strata run bench/NAME.lua
# (--no-cache: a bench times the work itself, every time)
lua() { local n="$1"; shift; known="$known$n "; run "$n" "$S" run "bench/$n.lua" --out "$scratch/$n" --quiet --no-cache "$@"; }

c bench_foundation --dir "$scratch"
c bench_stamp
c bench_noise
c bench_subdiv
c bench_obj --dir "$scratch"
lua bench_canyon
# bench_ao reads the canyon's game mesh: the one bench_canyon just wrote
if [ -f "$scratch/bench_canyon/terrain.glb" ]; then
  c bench_ao "$scratch/bench_canyon/terrain.glb" 64
else
  known="${known}bench_ao "
  wanted bench_ao && echo "run_all: bench_ao skipped: no canyon terrain.glb (bench_canyon did not run or failed)" >&2
fi
lua bench_detail
lua bench_registry
lua bench_uv
lua bench_scatter
lua bench_export
lua manifold_stages
if wanted reduce_inputs || wanted bench_reduce; then
  run reduce_inputs "$S" run bench/reduce_inputs.lua --out "$scratch/reduce_inputs" --quiet --no-cache
fi
known="${known}reduce_inputs "
if [ -f "$scratch/reduce_inputs/reduce_845k.ply" ]; then
  c bench_reduce "$scratch/reduce_inputs/reduce_845k.ply" 50000 "$scratch/reduce_inputs/reduce_1500k.ply" 35000
else
  known="${known}bench_reduce "
fi
lua canyon_scene
# with S.carve in the build the default is the regional carve: time today's whole-terrain path beside it
if "$S" help S.carve > /dev/null 2>&1; then
  known="${known}canyon_scene_whole "
  run canyon_scene_whole "$S" run bench/canyon_scene.lua --out "$scratch/canyon_scene_whole" --quiet --no-cache -p carve=whole
fi
# the stage cache: the canyon cold, warm, and warm with a vegetation parameter changed
known="${known}bench_cache "
run bench_cache bash bench/bench_cache.sh "$build"
# benches added later: every other executable of bench/*.c and bench/bench_*.lua
for src in bench/*.c; do
  n="$(basename "$src" .c)"
  case "$known" in *" $n "*) continue ;; esac
  [ -x "$B/$n" ] && run "$n" "$B/$n"
done
for src in bench/bench_*.lua; do
  n="$(basename "$src" .lua)"
  case "$known" in *" $n "*) continue ;; esac
  run "$n" "$S" run "$src" --out "$scratch/$n" --quiet --no-cache
done
if [ "${WITH_SLOW:-0}" = 1 ]; then
  run run_canyon bash bench/run_canyon.sh "$build"
  run stop_latency bash bench/stop_latency.sh "$build"
fi
cat /proc/loadavg > "$res/loadavg_end" 2>/dev/null || true

python3 - "$res" "$(nproc 2>/dev/null || getconf _NPROCESSORS_ONLN)" > "$scratch/report.json" <<'EOF'
import json, os, sys, datetime
res, cores = sys.argv[1], int(sys.argv[2])

def loadavg(name):
    try:
        return [float(x) for x in open(os.path.join(res, name)).read().split()[:3]]
    except OSError:
        return None

def parse(text):
    """The bench's JSON: the whole output, or one value per non-empty line (a list)."""
    text = text.strip()
    if not text:
        return None, "no output"
    try:
        return json.loads(text), None
    except ValueError:
        pass
    values = []
    for line in text.splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            values.append(json.loads(line))
        except ValueError:
            return None, "not JSON: " + line[:200]
    return values, None

report = {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"), "cores": cores,
          "loadavg": {"start": loadavg("loadavg_start"), "end": loadavg("loadavg_end")}, "run": {}}
for name in open(os.path.join(res, "order")).read().split():
    rc, wall = open(os.path.join(res, name + ".meta")).read().split()
    cmd = open(os.path.join(res, name + ".cmd")).read().strip()
    value, problem = parse(open(os.path.join(res, name + ".out"), errors="replace").read())
    meta = {"wall_s": round(float(wall), 3), "exit": int(rc), "command": cmd}
    if int(rc) != 0 or problem:
        err = open(os.path.join(res, name + ".err"), errors="replace").read().strip().splitlines()
        meta["error"] = problem or ("exit %s" % rc)
        meta["stderr_tail"] = err[-15:]
    report["run"][name] = meta
    report[name] = value
json.dump(report, sys.stdout, indent=1)
sys.stdout.write("\n")
EOF
if [ -n "$report" ]; then
  cp "$scratch/report.json" "$report" && echo "run_all: wrote $report" >&2
else
  cat "$scratch/report.json"
fi
