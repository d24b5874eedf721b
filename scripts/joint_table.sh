#!/usr/bin/env bash
# The table of docs/performance.md, "The joint fit on every bundled log": for
# each bundled real log and thread count, the median whole-process time (of 5) of
# the joint fit (33 parameters) and of the same config with only D and b_a
# free (written to a temporary folder: the joint config without its other
# free blocks), with the joint fit's status and iterations; printed as the
# table's Markdown (scripts/regenerate_docs.py puts it into the document).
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
header="| log | joint: status, iterations"
rule="|---|---"
for t in "${threads[@]}"; do
  header="$header | joint, $t thread(s) | D, b_a, $t thread(s) | ratio"
  rule="$rule|---|---|---"
done
echo "$header |"
echo "$rule|"
names=("MPU-9150 #1 (\`imu0.csv\`)" "MPU-9150 #2" "MPU-9150 #3" "MPU-9150 #4" "MPU-9150 #5" \
       "Xsens (imu_tk)" "imucal session")
i=0
for log in data/mikoff_mpu9150/imu{0,1,2,3,4}.csv data/imu_tk_xsens/xsens.csv \
           data/imucal_annotated/annotated_session_canonical.csv; do
  row="| ${names[$i]}"
  i=$((i + 1))
  for t in "${threads[@]}"; do
    joint=$(median calibrate configs/accgyro_joint.yaml --data "$log" --threads "$t" \
            --output "$work/joint.yaml")
    status=$(sed -n 's/^status: "\(.*\)"/\1/p' "$work/joint.yaml")
    iterations=$(sed -n 's/^iterations: //p' "$work/joint.yaml")
    dba=$(median calibrate "$work/dba.yaml" --data "$log" --threads "$t" --output "$work/dba_result.yaml")
    ratio=$(awk -v a="$joint" -v b="$dba" 'BEGIN {printf "%.2f", a / b}')
    [ "$t" = "${threads[0]}" ] && row="$row | $status, $iterations"
    row="$row | ${joint} s | ${dba} s | ${ratio}x"
  done
  echo "$row |"
done
