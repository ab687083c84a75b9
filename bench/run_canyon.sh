#!/usr/bin/env bash
# The canyon, timed per operation, at 0.5 m and 0.25 m voxels, 1 and 2 threads,
# one process per measurement so each peak-memory reading is its own.
# Usage: bash bench/run_volume.sh [build-dir]   (prints one JSON line per run)
set -euo pipefail
build="${1:-build}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for voxel in 0.5 0.25; do
  for threads in 1 2; do
    "$build/strata" run bench/bench_canyon.lua --out "$out" --quiet --threads "$threads" -p voxel="$voxel" |
      sed "s/^{/{\"voxel\": $voxel, /"
  done
done
