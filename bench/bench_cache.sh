#!/usr/bin/env bash
# The stage cache on the canyon (issue 15): a cold run (an empty cache, every
# stage computed and stored), a warm run with no change (every stage from the
# cache), and a warm run with one vegetation parameter changed (scatter and
# export computed, the rest from the cache). Prints one JSON object: each
# run's wall, user and system seconds, which stages it computed, and the
# cache's size. Run it with nothing else busy (`nice` does not shield it).
#   bash bench/bench_cache.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build}
bin="$build/strata"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
TIMEFORMAT='%R %U %S'
run() { # name args...: times one run, keeps its log
  local name=$1; shift
  { time "$bin" run recipes/canyon.lua --out "$scratch/out" "$@" > "$scratch/$name.log" 2>&1; } 2> "$scratch/$name.time"
}
run cold
run warm
run warm_vegetation -p vegetation.trees=0.02
run warm_vegetation_2 -p vegetation.trees=0.021
python3 - "$scratch" <<'PY'
import json, os, re, sys
d = sys.argv[1]
out = {"bench": "bench_cache", "recipe": "recipes/canyon.lua", "runs": {}, "loadavg": open("/proc/loadavg").read().split()[:3]}
for name in ["cold", "warm", "warm_vegetation", "warm_vegetation_2"]:
    wall, user, sys_ = (float(x) for x in open(os.path.join(d, name + ".time")).read().split())
    log = open(os.path.join(d, name + ".log")).read()
    computed = re.findall(r"stage (\w+) +([0-9.]+) s", log)
    cached = re.findall(r"stage (\w+) +cached \(([0-9.]+) s to load\)", log)
    out["runs"][name] = {"wall_s": wall, "cpu_s": round(user + sys_, 3), "user_s": user, "sys_s": sys_,
                         "computed": {k: float(v) for k, v in computed}, "cached": {k: float(v) for k, v in cached}}
size = 0
for root, _, files in os.walk(os.path.join(d, ".strata-cache")):
    size += sum(os.path.getsize(os.path.join(root, f)) for f in files)
out["cache_mb"] = round(size / 1e6, 1)
out["aim"] = "warm run with one vegetation parameter changed under 1 s"
print(json.dumps(out, indent=1))
PY
