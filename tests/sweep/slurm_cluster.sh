#!/usr/bin/env bash
# The Slurm backend of nav sweep on a real single-node Slurm cluster (docs/sweep.md):
#   slurm_cluster.sh NAV_BINARY SOURCE_DIR WORK_DIR
# Installs Debian's slurm-wlm and munge if missing (root), starts munged, slurmctld and slurmd on
# localhost with a private config (own ports, spool and state folders, munge socket), submits a
# small sweep with `nav sweep --backend slurm --wait`, and checks the merged results equal a
# local run of the same sweep (timing columns aside). Stops the daemons at the end.
# Exit 77 (ctest: skipped) when the cluster cannot be started outside CI; with CI=true it fails.
set -uo pipefail
nav=$1
source_dir=$2
work=$3

skip() {
  if [ "${CI:-}" = "true" ]; then
    echo "FAIL (CI=true, so this must run): $*" >&2
    exit 1
  fi
  echo "SKIP: $*" >&2
  exit 77
}

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  [ "$(id -u)" = 0 ] || skip "slurm-wlm and munge are not installed and this is not root"
  (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    slurm-wlm munge) >/dev/null 2>&1 || skip "cannot install slurm-wlm and munge"
fi
[ "$(id -u)" = 0 ] || skip "the test cluster's daemons run as root"

rm -rf "$work"
mkdir -p "$work"/{state,spool,munge,log}
work=$(cd "$work" && pwd)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
  done
}
trap cleanup EXIT

# munge: a private key and socket.
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$work/munge/munge.key"
munged --force --key-file="$work/munge/munge.key" --socket="$work/munge/munge.sock" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/log/munged.log" \
  --seed-file="$work/munge/seed" || skip "munged does not start ($work/log/munged.log)"
pids+=("$(cat "$work/munge/munged.pid")")

cpus=$(nproc)
export SLURM_CONF="$work/slurm.conf"
cat >"$SLURM_CONF" <<EOF
ClusterName=navtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.sock
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -i -f "$SLURM_CONF" || skip "slurmctld does not start ($work/log/slurmctld.log)"
for _ in $(seq 50); do [ -s "$work/slurmctld.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmctld.pid")")
slurmd -N localhost -f "$SLURM_CONF" || skip "slurmd does not start ($work/log/slurmd.log)"
for _ in $(seq 50); do [ -s "$work/slurmd.pid" ] && break; sleep 0.1; done
pids+=("$(cat "$work/slurmd.pid")")
ready=no
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ready=yes; break; fi
  sleep 0.2
done
[ "$ready" = yes ] || skip "the node does not come up: $(sinfo 2>&1 | tail -1)"

d="$source_dir/datasets/default"
cat >"$work/sweep.spec" <<EOF
design = grid
metrics = heading.rms.complementary, speed.rmse.*, truth.*
[drive.embedded]
calibration = $d/circles.bag
log = $d/drive.bag
truth = $d/drive.truth.csv
truth-gps = $d/drive.truth_gps.csv
[base]
cf-mode = first-order
[vary]
cf-cutoff = log:0.005:0.2:3
vibration-threshold = 0.1,0.3
EOF
timeout 300 "$nav" sweep --backend slurm --spec "$work/sweep.spec" --out "$work/slurm" --tasks 3 \
  --wait || { cat "$work"/slurm/slurm/task-*.log "$work/log/slurmctld.log" >&2; exit 1; }
"$nav" sweep --spec "$work/sweep.spec" --out "$work/local" --jobs 2 --no-progress || exit 1
ls "$work/slurm/parts"
[ "$(ls "$work/slurm/parts" | wc -l)" = 3 ] || { echo "expected 3 part files" >&2; exit 1; }
# Compare without wall_s and solver_s (columns 6 and 7; no error text here, so no quoted commas).
strip() { cut -d, -f1-5,8- "$1"; }
if ! diff <(strip "$work/slurm/results.csv") <(strip "$work/local/results.csv"); then
  echo "FAIL: the Slurm sweep's results differ from the local run's" >&2
  exit 1
fi
cmp "$work/slurm/summary.csv" "$work/local/summary.csv" || exit 1
grep -c ',ok,' "$work/slurm/results.csv"
echo "PASS: Slurm array sweep (3 tasks) equals the local sweep"
