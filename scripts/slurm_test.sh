#!/usr/bin/env bash
# The Slurm scripts of `pemcal experiment --slurm` (docs/experiments.md,
# "Slurm") on a real one-node Slurm cluster started here: munged, slurmctld
# and slurmd on this machine with a private configuration, every address
# and listening socket 127.0.0.1 (free ports; munged on its own socket),
# every file in a temporary folder (removed at the end, the daemons stopped,
# also on failure). The generated job array and its merge job run with one
# `sbatch`; the merged PREFIX.csv and PREFIX.md must equal, byte for byte,
# those of one `pemcal experiment` process.
#
#   scripts/slurm_test.sh PEMCAL_BINARY [CONFIG [SHARDS]]   (ctest: slurm_job_array)
#
# Without CONFIG, a small study written here: 16 runs of
# configs/poster_montecarlo.yaml's model on a shorter protocol (11 s).
#
# Needs root (the daemons run as root: SlurmUser=root) and Debian's slurm-wlm
# and munge packages; without them it exits with status 77 (ctest: skipped).
# Each stage prints its time.
set -euo pipefail
skip=77
if [ "$#" -lt 1 ]; then
  echo "usage: scripts/slurm_test.sh PEMCAL_BINARY [CONFIG [SHARDS]]" >&2
  exit 2
fi
pemcal="$(realpath "$1")"
config="${2:+$(realpath "$2")}"
shards="${3:-4}"
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIPPED: the Slurm test starts slurmctld, slurmd and munged as root; run it as root"
  exit "$skip"
fi
for program in slurmctld slurmd munged sbatch sinfo squeue scontrol; do
  if ! command -v "$program" >/dev/null; then
    echo "SKIPPED: $program not found (apt-get install slurm-wlm munge)"
    exit "$skip"
  fi
done

start=$SECONDS
stage_start=$SECONDS
stage() {
  if [ -n "${stage_name:-}" ]; then
    echo "== $stage_name took $((SECONDS - stage_start)) s"
  fi
  stage_name="$1"
  stage_start=$SECONDS
  [ -z "$1" ] || echo "== $1"
}

work="$(mktemp -d /tmp/pemcal-slurm.XXXXXX)"
chmod 755 "$work"   # munged refuses a socket folder others can write to
pids=()
cleanup() {
  local status=$?
  # Jobs still queued or running (a failed run) cancelled while the daemons
  # are up, and their slurmstepd given up to 15 s to finish (their sockets,
  # spool/HOST_JOB.STEP, gone); then the daemons started here, by their
  # process ids (killed after 10 s if they have not stopped).
  if [ -n "${SLURM_CONF:-}" ]; then
    timeout 10 squeue -h -o %i 2>/dev/null | xargs -r timeout 10 scancel 2>/dev/null || true
    for _ in $(seq 1 150); do
      if [ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ] &&
         ! compgen -G "$work/spool/${host}_*" >/dev/null; then
        break
      fi
      sleep 0.1
    done
  fi
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for _ in $(seq 1 100); do
    local alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" -eq 1 ] || break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do
    kill -9 "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  if [ "$status" -ne 0 ] && [ "$status" -ne "$skip" ]; then
    for log in "$work"/*.stderr "$work"/*.log "$work/out dir"/*/*.log; do
      [ -f "$log" ] || continue
      echo "== the end of $log:"
      tail -n 30 "$log"
    done
  fi
  rm -rf "$work"
  exit "$status"
}
trap cleanup EXIT

# A TCP port nothing listens on (so that two runs, or a real Slurm, do not meet).
free_port() {
  local port
  for _ in $(seq 1 50); do
    port=$((20000 + RANDOM % 30000))
    if ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
      echo "$port"
      return
    fi
  done
  echo "no free TCP port found" >&2
  return 1
}

stage "munged"
key=/etc/munge/munge.key
if [ ! -f "$key" ]; then
  key="$work/munge.key"
  mungekey --create --keyfile="$key" 2>/dev/null ||
    dd if=/dev/urandom of="$key" bs=1 count=1024 status=none
  chmod 400 "$key"
fi
munge_socket="$work/munge.socket"
munged --force --key-file="$key" --socket="$munge_socket" --pid-file="$work/munged.pid" \
  --log-file="$work/munged.log" --seed-file="$work/munge.seed" --foreground \
  >"$work/munged.stderr" 2>&1 &
pids+=("$!")
for _ in $(seq 1 50); do [ -S "$munge_socket" ] && break; sleep 0.1; done
munge --socket="$munge_socket" -n </dev/null | unmunge --socket="$munge_socket" >/dev/null

stage "slurm.conf, slurmctld and slurmd"
host="$(hostname -s)"
# slurmd -C: this machine's CPUs, sockets, cores and memory, as a NodeName line.
node="$(slurmd -C | head -n 1 | sed "s/^NodeName=[^ ]*/NodeName=$host NodeAddr=127.0.0.1/")"
mkdir -p "$work/state" "$work/spool"
ctld_port="$(free_port)"
slurmd_port="$ctld_port"
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port="$(free_port)"; done
cat >"$work/slurm.conf" <<EOF
ClusterName=pemcaltest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$work/jobcomp.txt
MpiDefault=none
ReturnToService=2
MinJobAge=600
MailProg=/bin/true
# Listen on 127.0.0.1 only (SlurmctldHost and NodeAddr), not on every address.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
$node State=UNKNOWN
PartitionName=pemcaltest Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$work/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" >"$work/slurmctld.stderr" 2>&1 &
pids+=("$!")
slurmd -D -f "$SLURM_CONF" >"$work/slurmd.stderr" 2>&1 &
pids+=("$!")
idle=0
for _ in $(seq 1 120); do   # at most 60 s
  if [ "$(sinfo -h -n "$host" -o %t 2>/dev/null)" = "idle" ]; then idle=1; break; fi
  sleep 0.5
done
if [ "$idle" -ne 1 ]; then
  echo "the node did not become idle in 60 s:"
  sinfo -N -l || true
  exit 1
fi
sinfo

# All jobs of this private cluster done, within $1 seconds.
wait_for_jobs() {
  local deadline=$((SECONDS + $1))
  while [ -n "$(squeue -h -o %i)" ]; do
    if [ "$SECONDS" -ge "$deadline" ]; then
      echo "jobs still queued or running after $1 s:"
      squeue
      return 1
    fi
    sleep 1
  done
}
# Every job in the completion log COMPLETED with exit code 0, and $1 of them.
check_jobs() {
  local count failed
  count="$(wc -l <"$work/jobcomp.txt")"
  failed="$(grep -v -c 'JobState=COMPLETED.*ExitCode=0:0' "$work/jobcomp.txt" || true)"
  if [ "$count" -ne "$1" ] || [ "$failed" -ne 0 ]; then
    echo "expected $1 completed jobs; the completion log:"
    cat "$work/jobcomp.txt"
    return 1
  fi
}

stage "a trivial job array (sbatch --wrap)"
sbatch --array=1-"$shards" --output="$work/wrap-%a.log" --wrap 'echo "task $SLURM_ARRAY_TASK_ID"'
wait_for_jobs 60
check_jobs "$shards"
for i in $(seq 1 "$shards"); do grep -qx "task $i" "$work/wrap-$i.log"; done
: >"$work/jobcomp.txt"

if [ -z "$config" ]; then
  config="$work/study.yaml"
  cat >"$config" <<'EOF'
model:
  name: accgyro
  gravity: 9.81
  free: [accelerometer.gain_misalignment, accelerometer.bias, gyroscope.bias,
         accelerometer.noise_log_sd, accelerometer.noise_cholesky_offdiag,
         gyroscope.noise_log_sd, gyroscope.noise_cholesky_offdiag]
optimizer:
  name: gauss_newton
  derivatives: autodiff
  max_iterations: 100
  scaled_gradient_tolerance: 1e-3
simulation:
  sample_rate_hz: 100
  initial_orientation_deg: [0, 0, 0]
  profile:
    - {rest: 2.0}
    - {turn: x, angle_deg: 360, duration: 2.0}
    - {rest: 1.0}
    - {turn: y, angle_deg: 360, duration: 2.0}
    - {rest: 1.0}
    - {turn: z, angle_deg: 360, duration: 2.0}
    - {rest: 1.0}
  noise: {accelerometer_sigma: 0.3, gyroscope_sigma: 0.1}
  truth:
    accelerometer: {gain_misalignment: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], bias: [0, 0, 0]}
    gyroscope: {bias: [0, 0, 0]}
  random_truth: {gain_sigma: 0.02, acc_bias_sigma: 0.2, gyro_bias_sigma: 0.02,
                 acc_noise_log_sigma: 0.2, gyro_noise_log_sigma: 0.2}
experiment:
  kind: montecarlo
  runs: 16
  seed: 7
  output: study
  reference:
    source: "configs/poster_montecarlo.yaml's reference"
    rmse: {accelerometer.bias: 0.0858, gyroscope.bias: 0.01149}
EOF
fi

stage "pemcal experiment --slurm $shards (writes the scripts)"
# A folder with a space and an apostrophe: the scripts' quoting is tested too.
out="$work/out dir/it's here"
mkdir -p "$out"
submit="$("$pemcal" experiment "$config" --slurm "$shards" --output "$out/study" \
  --threads 1 --slurm-partition pemcaltest --slurm-time 00:10:00)"
echo "$submit"
test "$submit" = "sbatch '$work/out dir/it'\\''s here/study.slurm.sh'"
cat "$out/study.slurm.sh"

stage "sbatch: the job array and its merge job"
(cd "$work" && eval "$submit")
wait_for_jobs 300   # at most 5 minutes
check_jobs "$((shards + 1))"   # the array's tasks and the merge job
cat "$out/study.merge.log"

stage "one process: pemcal experiment"
"$pemcal" experiment "$config" --output "$work/single" --threads 2
cmp "$work/single.csv" "$out/study.csv"
cmp "$work/single.md" "$out/study.md"
echo "$(($(wc -l <"$out/study.csv") - 1)) runs; merged CSV and MD byte-identical to one process's"
stage ""
echo "slurm_job_array: passed in $((SECONDS - start)) s"
