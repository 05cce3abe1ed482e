#!/usr/bin/env bash
# scripts/slurm/ans-train.sbatch on a one-node Slurm that this test starts itself (issue 30; ctest label slurm):
# munged, slurmctld and slurmd in the foreground with a configuration of their own in a temporary folder (their
# own ports and munge socket: nothing of the machine's Slurm, if any, is touched), then `sbatch --wait` of the
# training job (2 trainer ranks, 2 learning workers of the tiny arch, a discovery server, a server), and checks
# the trainer's checkpoints (both ranks), the exported weights and the eval report. Needs root (slurmd runs jobs as
# their user and must be able to) and Debian's slurm-wlm + munge; exits 77 (skipped) without them.
# Usage: slurm_test.sh ANS_BINARY REPO_ROOT
set -euo pipefail
ANS=$(realpath "$1")
ROOT=$(realpath "$2")
skip() { echo "slurm_test: skipped: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root (slurmd)"
for b in munged slurmctld slurmd sbatch sinfo scontrol; do command -v "$b" >/dev/null || skip "no $b (apt install slurm-wlm munge)"; done

T=$(mktemp -d /tmp/ans-slurm.XXXXXX)
pids=()
cleanup() {
  [ -n "${SLURM_CONF:-}" ] && scancel --quiet --full "--name=ans-train" 2>/dev/null || true
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  [ "${KEEP:-0}" = 1 ] || rm -rf "$T"
}
trap cleanup EXIT
mkdir -p "$T"/{state,spool,log,munge}
host=$(hostname -s)
# Ports of its own (the machine's Slurm, if any, keeps 6817/6818).
port=$((17000 + RANDOM % 2000))

# Munge with a key of its own.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --foreground --force --key-file="$T/munge/munge.key" --socket="$T/munge/socket" \
  --pid-file="$T/munge/pid" --log-file="$T/munge/log" --seed-file="$T/munge/seed" &
pids+=($!)
for _ in $(seq 100); do [ -S "$T/munge/socket" ] && break; sleep 0.1; done
[ -S "$T/munge/socket" ] || { cat "$T/munge/log"; echo "slurm_test: munged did not start"; exit 1; }

cat >"$T/slurm.conf" <<EOF
ClusterName=anstest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$T/munge/socket
CryptoType=crypto/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
# More CPUs than the machine has: the job's steps are light and share them (--overlap); config_overrides lets
# slurmd take the node as configured.
SlurmdParameters=config_overrides
NodeName=$host NodeAddr=127.0.0.1 CPUs=16 RealMemory=8000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$T/slurm.conf
slurmctld -D -f "$SLURM_CONF" >"$T/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$T/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 300); do [ "$(sinfo -h -N -o %T 2>/dev/null)" = idle ] && break; sleep 0.2; done
state=$(sinfo -h -N -o %T 2>/dev/null || true)
[ "$state" = idle ] || { tail -20 "$T"/log/*; echo "slurm_test: the node is '$state', not idle"; exit 1; }
echo "slurm_test: one-node Slurm up on $host (ports $port, $((port + 1)))"

# Splits of one small scene each.
"$ANS" --log-level warn scenes generate --split train --count 1 --size small --triangles 5000 --no-textures \
  --episodes 2 --seed 3 --out "$T/data" >/dev/null
"$ANS" --log-level warn scenes generate --split val --count 1 --size small --triangles 5000 --no-textures \
  --episodes 2 --seed 4 --out "$T/data" >/dev/null

RUN=$T/run
cd "$ROOT"
start=$(date +%s)
# The job's knobs (scripts/slurm/ans-train.sbatch), through the environment (--export=ALL).
export DOMAIN=218 ANS TRAIN="$T/data/train" VAL="$T/data/val" RUN ARCH=tiny TRAIN_SECONDS=30 ENVS_PER_SERVER=4 \
  ENVS_PER_WORKER=2 EVAL_EPISODES=2 EVAL_STEPS=100 EVAL_ENVS=2 \
  EXTRA_TRAINER="--threads 1 --slam-min-samples 16 --slam-batch 16 --ppo-envs 2 --ppo-steps 2 --broadcast-every-s 5 --metrics-every-s 2" \
  EXTRA_WORKER="--threads 1 --steps 100 --map-size 320"
sbatch --wait --ntasks=8 --output="$T/job.out" --export=ALL scripts/slurm/ans-train.sbatch ||
  { cat "$T/job.out"; tail -30 "$RUN/trainer.log" 2>/dev/null; echo "slurm_test: the job failed"; exit 1; }
echo "slurm_test: the job took $(($(date +%s) - start)) s"
cat "$T/job.out"

fail=0
check() { [ -e "$1" ] || { echo "slurm_test: missing $1"; fail=1; }; }
check "$RUN/checkpoint/checkpoint.pt"
check "$RUN/rank-1/checkpoint/checkpoint.pt"
check "$RUN/slam.pt"
check "$RUN/global.pt"
check "$RUN/local.pt"
check "$RUN/eval/metrics.json"
check "$RUN/eval/index.html"
if [ -f "$RUN/eval/metrics.json" ]; then
  n=$(grep -o '"episode_id"' "$RUN/eval/metrics.json" | wc -l)
  [ "$n" -eq 2 ] || { echo "slurm_test: the eval report has $n of 2 episodes"; fail=1; }
fi
steps=$(grep -o '"env_steps":[0-9.]*' "$RUN/metrics.jsonl" 2>/dev/null | tail -1 | cut -d: -f2)
echo "slurm_test: the trainer's last env_steps: ${steps:-none}"
awk -v s="${steps:-0}" 'BEGIN { exit !(s > 0) }' || { echo "slurm_test: the trainer received no samples"; fail=1; }
grep -q "rank 1 of 2 joined" "$RUN/trainer.log" || { echo "slurm_test: rank 1 never joined"; fail=1; }
[ "$fail" -eq 0 ] && echo "slurm_test: pass"
exit "$fail"
