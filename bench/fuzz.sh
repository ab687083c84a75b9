#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, STRATA_FUZZ=ON, in build-fuzz) and runs
# each reader's fuzzer for a while. See docs/fuzzing.md.
#
#   bash bench/fuzz.sh [SECONDS_PER_READER] [READERS...]
#
# SECONDS_PER_READER defaults to 60; READERS to "obj ply glb json png".
# Prints one JSON line for the build and one per reader:
#   {"reader":"obj","seconds":60,"executions":123456,"exec_per_s":2057,
#    "corpus_in":3,"corpus_out":412,"status":"ok","crashes":[],"log":"..."}
# and exits 1 when any fuzzer found a crash, a sanitizer report, a leak, a
# timeout or an out-of-memory input (their files are listed under "crashes").
#
# Environment:
#   STRATA_FUZZ_BUILD    build folder (default: build-fuzz in the repository)
#   STRATA_FUZZ_SCRATCH  where corpora, artifacts and logs go (default: a new
#                        folder under /tmp); the repository's corpus is copied
#                        there, so fuzzing never writes into tests/fuzz
#   STRATA_FUZZ_JOBS     fuzzers run at the same time (default: the number of
#                        cores, at most 2)
#   STRATA_FUZZ_NO_INSTALL=1  never call apt-get; fail when clang or libFuzzer
#                        is missing
set -u

secs=${1:-60}
if [ $# -gt 0 ]; then shift; fi
case "$secs" in ''|*[!0-9]*) echo "fuzz.sh: SECONDS_PER_READER must be a whole number (got '$secs')" >&2; exit 2;; esac
all_readers="obj ply glb json png"
readers=${*:-$all_readers}
for r in $readers; do
    case " $all_readers " in *" $r "*) ;; *) echo "fuzz.sh: unknown reader '$r' (known: $all_readers)" >&2; exit 2;; esac
done

root=$(cd "$(dirname "$0")/.." && pwd)
build=${STRATA_FUZZ_BUILD:-$root/build-fuzz}
scratch=${STRATA_FUZZ_SCRATCH:-$(mktemp -d /tmp/strata-fuzz.XXXXXX)}
mkdir -p "$scratch"
cores=$(nproc 2>/dev/null || echo 1)
jobs=${STRATA_FUZZ_JOBS:-$cores}
[ "$jobs" -gt 2 ] && [ -z "${STRATA_FUZZ_JOBS:-}" ] && jobs=2
[ "$jobs" -gt "$cores" ] && jobs=$cores
[ "$jobs" -lt 1 ] && jobs=1

# Longest input libFuzzer may generate, per format: a few times the largest
# seed, large enough for headers that declare many elements.
max_len() {
    case "$1" in
    json) echo 8192 ;;
    *) echo 16384 ;;
    esac
}

# ---- toolchain: clang with libFuzzer and the sanitizer runtimes ----
can_fuzz() {
    command -v clang >/dev/null 2>&1 || return 1
    local t
    t=$(mktemp -d /tmp/strata-fuzz-probe.XXXXXX) || return 1
    printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' > "$t/probe.c"
    clang -fsanitize=fuzzer,address,undefined "$t/probe.c" -o "$t/probe" >/dev/null 2>&1
    local rc=$?
    rm -rf "$t"
    return $rc
}
if ! can_fuzz; then
    if [ "${STRATA_FUZZ_NO_INSTALL:-0}" != 1 ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "fuzz.sh: clang with libFuzzer not usable; installing clang and libclang-rt-14-dev" >&2
        apt-get install -y clang libclang-rt-14-dev >&2 ||
            { apt-get update >&2 && apt-get install -y clang libclang-rt-14-dev >&2; }
    fi
    if ! can_fuzz; then
        echo "fuzz.sh: clang cannot link -fsanitize=fuzzer,address,undefined; install clang and libclang-rt-14-dev (Debian 12)" >&2
        exit 2
    fi
fi

# ---- build ----
t0=$(date +%s.%N)
if [ ! -f "$build/CMakeCache.txt" ]; then
    CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DSTRATA_FUZZ=ON \
        -DCMAKE_BUILD_TYPE=RelWithDebInfo > "$scratch/configure.log" 2>&1 ||
        { cat "$scratch/configure.log" >&2; echo "fuzz.sh: configure failed" >&2; exit 2; }
fi
cmake --build "$build" --target strata_fuzzers -j "$cores" > "$scratch/build.log" 2>&1 ||
    { tail -50 "$scratch/build.log" >&2; echo "fuzz.sh: build failed (log: $scratch/build.log)" >&2; exit 2; }
t1=$(date +%s.%N)
printf '{"build":"%s","seconds":%.1f,"scratch":"%s"}\n' "$build" "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')" "$scratch"

# Sanitizer settings: every report is fatal and leaves a crash file; a small
# quarantine keeps the resident set (which the memory cap counts) small.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:quarantine_size_mb=32:malloc_context_size=20}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:silence_unsigned_overflow=1}

json_str() { printf '%s' "$1" | sed 's/\\/\\\\/g; s/"/\\"/g'; }

run_reader() {
    local r=$1 dir="$scratch/$1"
    local bin="$build/fuzz/fuzz_$r"
    mkdir -p "$dir/corpus" "$dir/artifacts"
    # the seeds and every saved crash input; README / dot files stay behind
    local f n_in=0
    for f in "$root/tests/fuzz/corpus/$r"/* "$root/tests/fuzz/crashes/$r"/*; do
        [ -f "$f" ] || continue
        case "$(basename "$f")" in .*|README*) continue ;; esac
        cp "$f" "$dir/corpus/" && n_in=$((n_in + 1))
    done
    local dict=()
    [ -f "$root/tests/fuzz/$r.dict" ] && dict=(-dict="$root/tests/fuzz/$r.dict")
    "$bin" "$dir/corpus" "${dict[@]}" -max_total_time="$secs" -max_len="$(max_len "$r")" \
        -timeout=10 -rss_limit_mb=2048 -artifact_prefix="$dir/artifacts/" -print_final_stats=1 \
        > "$dir/fuzz.log" 2>&1
    local rc=$?
    local execs
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$dir/fuzz.log" | tail -1)
    [ -n "$execs" ] || execs=$(sed -n 's/^#\([0-9][0-9]*\).*/\1/p' "$dir/fuzz.log" | tail -1)
    [ -n "$execs" ] || execs=0
    local crashes=() c
    for c in "$dir"/artifacts/*; do
        [ -f "$c" ] || continue
        case "$(basename "$c")" in
        min-*|slow-unit-*) ;;
        *) crashes+=("$c") ;;
        esac
    done
    local status=ok
    if [ $rc -ne 0 ] || [ ${#crashes[@]} -gt 0 ] ||
        grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer|libFuzzer)|runtime error:|oracle failed' "$dir/fuzz.log"; then
        status=crash
        # a minimised copy of each crash input beside it (min-<name>), bounded in time
        for c in "${crashes[@]}"; do
            "$bin" -minimize_crash=1 -max_total_time=30 -timeout=10 \
                -exact_artifact_path="$dir/artifacts/min-$(basename "$c")" "$c" > "$dir/minimize-$(basename "$c").log" 2>&1
        done
    fi
    local n_out list="" sep=""
    n_out=$(find "$dir/corpus" -type f | wc -l)
    for c in "${crashes[@]}" "$dir"/artifacts/min-*; do
        [ -f "$c" ] || continue
        list="$list$sep\"$(json_str "$c")\""
        sep=","
    done
    printf '{"reader":"%s","seconds":%s,"executions":%s,"exec_per_s":%s,"corpus_in":%s,"corpus_out":%s,"status":"%s","exit_code":%s,"crashes":[%s],"log":"%s"}\n' \
        "$r" "$secs" "$execs" "$(( secs > 0 ? execs / secs : 0 ))" "$n_in" "$n_out" "$status" "$rc" "$list" \
        "$(json_str "$dir/fuzz.log")" > "$dir/result.json"
    cat "$dir/result.json"
}

# at most $jobs fuzzers at a time, one process each
running=0
for r in $readers; do
    run_reader "$r" &
    running=$((running + 1))
    if [ "$running" -ge "$jobs" ]; then
        wait -n
        running=$((running - 1))
    fi
done
wait

failed=0
for r in $readers; do
    grep -q '"status":"ok"' "$scratch/$r/result.json" 2>/dev/null || failed=1
done
exit $failed
