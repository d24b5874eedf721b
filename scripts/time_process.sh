#!/usr/bin/env bash
# Whole-process timings: runs a pemcal command line several times under GNU
# time (/usr/bin/time, Debian package `time`) and prints the median wall
# time, the median user+system CPU time and the largest maximum resident set
# size. The "whole process" figures of docs/performance.md come from this script. The wall
# time is bash's EPOCHREALTIME around a run of the binary alone (GNU time's %e
# resolves only 10 ms, and its own start adds several); CPU time and memory
# come from a second run of each under GNU time.
#
#   scripts/time_process.sh [-n RUNS] -- ARGS...      (default 5 runs)
#   scripts/time_process.sh -n 5 -- calibrate configs/real/xsens.yaml --output /tmp/r.yaml
#
# The binary is build/pemcal (PEMCAL_BINARY overrides it). Its own stderr goes
# to /dev/null; a run that exits with a status other than 0, 3 or 7 (a complete
# calibration, the last a poor fit) is reported.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=5
if [ "${1:-}" = "-n" ]; then runs="$2"; shift 2; fi
if [ "${1:-}" = "--" ]; then shift; fi
if [ "$#" -eq 0 ]; then
  echo "usage: scripts/time_process.sh [-n RUNS] -- PEMCAL_ARGUMENTS..." >&2
  exit 2
fi
binary="${PEMCAL_BINARY:-build/pemcal}"
if [ ! -x /usr/bin/time ]; then
  echo "scripts/time_process.sh: /usr/bin/time is missing; install it with: apt-get install time" >&2
  exit 2
fi
if [ ! -x "$binary" ]; then
  echo "scripts/time_process.sh: $binary not found; build first (scripts/setup.sh)" >&2
  exit 2
fi
out="$(mktemp)"
trap 'rm -f "$out"' EXIT
walls=(); cpus=(); rss=0
for ((i = 0; i < runs; i++)); do
  status=0
  t0="$EPOCHREALTIME"
  "$binary" "$@" >/dev/null 2>&1 || status=$?
  t1="$EPOCHREALTIME"
  /usr/bin/time -f "%e %U %S %M" -o "$out" "$binary" "$@" >/dev/null 2>&1 || true
  if [ "$status" -ne 0 ] && [ "$status" -ne 3 ] && [ "$status" -ne 7 ]; then
    echo "scripts/time_process.sh: run $((i + 1)) exited with status $status" >&2
  fi
  read -r _ user sys kb < <(tail -n 1 "$out")
  walls+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}')")
  cpus+=("$(awk -v u="$user" -v s="$sys" 'BEGIN {print u + s}')")
  if [ "$kb" -gt "$rss" ]; then rss="$kb"; fi
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
printf 'pemcal %s\n  runs %d, median wall %.3f s, median CPU %.3f s, max RSS %.1f MiB\n' \
  "$*" "$runs" "$(median "${walls[@]}")" "$(median "${cpus[@]}")" "$(awk -v k="$rss" 'BEGIN {print k / 1024}')"
