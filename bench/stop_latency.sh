#!/usr/bin/env bash
# Stop latency: how long a run of the canyon recipe takes to exit after SIGINT.
#
#   bash bench/stop_latency.sh BUILD_DIR [N]
#
# Runs `strata run recipes/canyon.lua --out <scratch>` N times (default 12),
# each time sending SIGINT after a random delay spread over the whole run (the
# delay is drawn uniformly from [0.05 s, the length of one uninterrupted run]),
# and measures the time from the signal to the process's exit. Every stopped
# run must exit non-zero and leave the outputs of the previous, complete run in
# the output folder byte for byte as they were. Prints one JSON line per run,
# then a summary line {"summary": {..., "max_s", "median_s", "over_1s"}}.
# Run it from the repository root, with no build running (it measures time).
set -u
build=${1:?usage: stop_latency.sh BUILD_DIR [N]}
runs=${2:-12}
bin="$build/strata"
[ -x "$bin" ] || { echo "stop_latency: no strata binary in $build" >&2; exit 2; }
[ -f recipes/canyon.lua ] || { echo "stop_latency: run from the repository root" >&2; exit 2; }
command -v python3 >/dev/null || { echo "stop_latency: needs python3" >&2; exit 2; }

scratch=$(mktemp -d "${TMPDIR:-/tmp}/strata-stop.XXXXXX")
trap 'rm -rf "$scratch"' EXIT

python3 - "$bin" "$runs" "$scratch" <<'EOF'
import hashlib, json, os, random, signal, statistics, subprocess, sys, time

binary, runs, scratch = sys.argv[1], int(sys.argv[2]), sys.argv[3]
out = os.path.join(scratch, "out")
cmd = [binary, "run", "recipes/canyon.lua", "--out", out, "--quiet"]

def snapshot(folder):
    """Every file under folder (hidden ones too) with its SHA-256."""
    files = {}
    for root, _, names in os.walk(folder):
        for n in names:
            p = os.path.join(root, n)
            with open(p, "rb") as f:
                files[os.path.relpath(p, folder)] = hashlib.sha256(f.read()).hexdigest()
    return files

# One complete run first: the outputs the stopped runs must leave alone, and
# the length of a run (the range the signal times are drawn from).
t0 = time.monotonic()
full = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
full_s = time.monotonic() - t0
if full.returncode != 0:
    print(json.dumps({"error": "the uninterrupted run failed", "status": full.returncode,
                      "stderr": full.stderr[-2000:]}))
    sys.exit(1)
before = snapshot(out)
print(json.dumps({"full_run_s": round(full_s, 3), "outputs": len(before)}), flush=True)

rng = random.Random(int.from_bytes(os.urandom(8), "little"))
latencies, failures = [], 0
for i in range(runs):
    # spread over the whole run: the i-th of `runs` equal slices, at a random point in it
    delay = max(0.05, (i + rng.random()) / runs * full_s)
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    sent = time.monotonic()
    exited_before = p.poll() is not None
    if not exited_before:
        p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
    latency = time.monotonic() - sent
    after = snapshot(out)
    untouched = after == before
    record = {"run": i + 1, "signal_at_s": round(delay, 3), "latency_s": round(latency, 4),
              "status": p.returncode, "outputs_untouched": untouched}
    lines = [l.strip() for l in err.splitlines() if l.strip()]
    said = [l for l in lines if "stopped" in l or "interrupted" in l] or lines
    if said:
        record["message"] = said[0][:200]  # which operation saw the stop
    if exited_before:
        record["note"] = "the run ended before the signal"
    else:
        latencies.append(latency)
        ok = p.returncode != 0 and untouched
        record["ok"] = ok
        failures += not ok
    print(json.dumps(record), flush=True)

summary = {"runs": runs, "stopped": len(latencies), "failures": failures,
           "max_s": round(max(latencies), 4) if latencies else None,
           "median_s": round(statistics.median(latencies), 4) if latencies else None,
           "over_1s": sum(1 for l in latencies if l > 1.0)}
print(json.dumps({"summary": summary}))
sys.exit(1 if failures else 0)
EOF
exit $?
