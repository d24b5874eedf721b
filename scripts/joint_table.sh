#!/usr/bin/env bash
# The table of docs/performance.md, "The joint fit on every bundled log": for
# each bundled real log and thread count, the median whole-process time (of 5) of
# the joint fit (33 parameters) and of the same config with only D and b_a
# free (written to a temporary folder: the joint config without its other
# free blocks), with the joint fit's status and iterations.
#
#   scripts/joint_table.sh [THREADS...]      (default: 1 2)
set -euo pipefail
cd "$(dirname "$0")/.."
threads=("$@")
[ "${#threads[@]}" -gt 0 ] || threads=(1 2)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# D and b_a only: drop the free-list entries from gyroscope.bias through the
# gyroscope noise block.
awk '/- gyroscope.bias/ {skip = 1} /# Hand-held turns add/ {skip = 0} !skip' \
  configs/accgyro_joint.yaml >"$work/dba.yaml"
median() { scripts/time_process.sh -n 5 -- "$@" | sed -n 's/.*median wall \([0-9.]*\) s.*/\1/p'; }
for log in data/mikoff_mpu9150/imu{0,1,2,3,4}.csv data/imu_tk_xsens/xsens.csv \
           data/imucal_annotated/annotated_session_canonical.csv; do
  for t in "${threads[@]}"; do
    joint=$(median calibrate configs/accgyro_joint.yaml --data "$log" --threads "$t" \
            --output "$work/joint.yaml")
    status=$(sed -n 's/^status: "\(.*\)"/\1/p' "$work/joint.yaml")
    iterations=$(sed -n 's/^iterations: //p' "$work/joint.yaml")
    dba=$(median calibrate "$work/dba.yaml" --data "$log" --threads "$t" --output "$work/dba_result.yaml")
    ratio=$(awk -v a="$joint" -v b="$dba" 'BEGIN {printf "%.2f", a / b}')
    echo "$log threads=$t joint=${joint}s ($status, $iterations iterations) d_ba=${dba}s ratio=${ratio}x"
  done
done
