#!/usr/bin/env bash
# Active Neural SLAM training and its evaluation on one Slurm allocation, each role an srun step (the way
# habitat-baselines runs DD-PPO): a Fast DDS discovery server on the first node, SERVERS `ans server`s on the train
# split spread over the nodes, WORKERS learning workers, RANKS data-parallel `ans trainer` ranks (rendezvous on the
# first node, rank = SLURM_PROCID), then an `ans server` on the val split and an `ans eval` of the trained weights.
#
#   sbatch scripts/slurm/ans-train.sbatch                      # defaults below, from the repository root
#   sbatch --nodes=4 --ntasks=32 --export=ALL,SERVERS=4,WORKERS=16,RANKS=4,TRAIN_SECONDS=86400 \
#          scripts/slurm/ans-train.sbatch
#
# Knobs (environment): ANS (binary), TRAIN / VAL (split folders: `ans scenes generate`), RUN (run folder, on a file
# system every node sees), ARCH, TRAIN_SECONDS, SERVERS, ENVS_PER_SERVER, WORKERS, ENVS_PER_WORKER, RANKS,
# EVAL_EPISODES, EVAL_STEPS, EVAL_ENVS, DOMAIN, DISCOVERY_PORT, RENDEZVOUS_PORT, RESUME=1 (continue RUN's checkpoint),
# EXTRA_TRAINER / EXTRA_WORKER (more flags). The allocation needs SERVERS + WORKERS + RANKS + 3 tasks.
# Output: RUN/ (checkpoint/, rank-K/, slam.pt, global.pt, local.pt, report.html) and RUN/eval/ (metrics.json,
# index.html). docs/DDS.md "Slurm" has the details; tests/slurm/slurm_test.sh runs it on a one-node Slurm.
#SBATCH --job-name=ans-train
#SBATCH --ntasks=8
#SBATCH --output=ans-train-%j.out
set -euo pipefail

ANS=${ANS:-build/ans}
TRAIN=${TRAIN:-data/scenes/train}
VAL=${VAL:-data/scenes/val}
RUN=${RUN:-out/slurm-${SLURM_JOB_ID}}
ARCH=${ARCH:-small}
TRAIN_SECONDS=${TRAIN_SECONDS:-3600}
SERVERS=${SERVERS:-1}
ENVS_PER_SERVER=${ENVS_PER_SERVER:-8}
WORKERS=${WORKERS:-2}
ENVS_PER_WORKER=${ENVS_PER_WORKER:-4}
RANKS=${RANKS:-2}
EVAL_EPISODES=${EVAL_EPISODES:-1}
EVAL_STEPS=${EVAL_STEPS:-1000}
EVAL_ENVS=${EVAL_ENVS:-2}
DOMAIN=${DOMAIN:-$((SLURM_JOB_ID % 200))}
DISCOVERY_PORT=${DISCOVERY_PORT:-$((20000 + SLURM_JOB_ID % 10000))}
RENDEZVOUS_PORT=${RENDEZVOUS_PORT:-$((DISCOVERY_PORT + 10000))}
need=$((SERVERS + WORKERS + RANKS + 3))
[ "${SLURM_NTASKS:-0}" -ge "$need" ] ||
  { echo "ans-train: needs $need tasks (SERVERS + WORKERS + RANKS + 3), the allocation has ${SLURM_NTASKS:-0}" >&2; exit 2; }
[ -f "$TRAIN/manifest.json" ] || { echo "ans-train: TRAIN=$TRAIN is not a split folder (ans scenes generate)" >&2; exit 2; }
[ -f "$VAL/manifest.json" ] || { echo "ans-train: VAL=$VAL is not a split folder (ans scenes generate)" >&2; exit 2; }

mapfile -t nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
head=${nodes[0]}
common=(--domain "$DOMAIN" --discovery-server "$head:$DISCOVERY_PORT")
mkdir -p "$RUN"
log() { echo "ans-train: $(date +%T) $*"; }

# One task of one node, in the background; --overlap: the steps share the allocation's CPUs (servers, workers and
# trainers are each a few threads).
step_on() {  # node name command...
  local node=$1 name=$2
  shift 2
  srun --job-name="$name" --nodes=1 --ntasks=1 --nodelist="$node" --overlap --kill-on-bad-exit=0 "$@" &
}

log "nodes ${nodes[*]}: discovery on $head:$DISCOVERY_PORT, $SERVERS servers, $WORKERS workers, $RANKS trainer ranks"
step_on "$head" discovery "$ANS" --log-level warn discovery --address 0.0.0.0 --port "$DISCOVERY_PORT" --domain "$DOMAIN"
servers=()
for ((k = 0; k < SERVERS; k++)); do
  step_on "${nodes[k % ${#nodes[@]}]}" "train-$k" "$ANS" --log-level warn server --scenes "$TRAIN" --envs "$ENVS_PER_SERVER" \
    --name "train-$k" --seed "$((k + 1))" "${common[@]}"
  servers+=("train-$k")
done

# The ranks: one step of RANKS tasks; each takes its rank from Slurm, rank 0's node is the rendezvous.
resume=()
[ "${RESUME:-0}" = 1 ] && resume=(--resume)
# shellcheck disable=SC2016 # $SLURM_PROCID / $SLURM_NTASKS are the task's, expanded inside the step
srun --job-name=trainer --ntasks="$RANKS" --overlap --kill-on-bad-exit=0 bash -c \
  'exec "$0" --log-level info trainer --world-size "$SLURM_NTASKS" --rank "$SLURM_PROCID" "$@"' "$ANS" \
  --arch "$ARCH" --run "$RUN" --seconds "$TRAIN_SECONDS" --rendezvous "$head:$RENDEZVOUS_PORT" "${resume[@]}" \
  ${EXTRA_TRAINER:-} "${common[@]}" >"$RUN/trainer.log" 2>&1 &
trainers=$!
srun --job-name=workers --ntasks="$WORKERS" --overlap --kill-on-bad-exit=0 "$ANS" --log-level warn agent --policy ans --arch "$ARCH" \
  --train --envs "$ENVS_PER_WORKER" --wait 120 ${EXTRA_WORKER:-} "${common[@]}" >"$RUN/workers.log" 2>&1 &

# A clean stop: SIGTERM to a step's tasks (scancel --signal; a signal to srun itself would cancel the step and
# SIGKILL them), then wait for the step.
stop() {  # step names...
  local ids
  for name in "$@"; do
    ids=$(squeue -h -s -j "$SLURM_JOB_ID" -o "%i %j" | awk -v n="$name" '$2 == n {print $1}')
    for id in $ids; do scancel --signal=TERM "$id" 2>/dev/null || true; done
  done
  wait_steps "$@"
}
wait_steps() {  # step names...: until none of them runs
  while squeue -h -s -j "$SLURM_JOB_ID" -o "%j" | grep -qxF -f <(printf '%s\n' "$@"); do sleep 1; done
}
trap 'stop workers trainer ${servers[*]} val discovery' EXIT

log "training for $TRAIN_SECONDS s into $RUN"
trainer_rc=0
wait "$trainers" || trainer_rc=$?
log "trainer ranks ended (exit $trainer_rc)"
stop workers "${servers[@]}"
[ "$trainer_rc" -eq 0 ] || { log "the trainer failed: $RUN/trainer.log"; exit 1; }

# The evaluation: the trained weights on the val split, through a server of its own.
step_on "$head" val "$ANS" --log-level warn server --scenes "$VAL" --envs "$EVAL_ENVS" --name val "${common[@]}"
log "evaluating $RUN on $VAL"
srun --job-name=eval --nodes=1 --ntasks=1 --nodelist="$head" --overlap "$ANS" --log-level warn eval --scenes "$VAL" --server val \
  --policy ans --arch "$ARCH" --weights "$RUN" --episodes "$EVAL_EPISODES" --steps "$EVAL_STEPS" --envs "$EVAL_ENVS" \
  --wait 120 --report "$RUN/eval" "${common[@]}"
stop val discovery
trap - EXIT
# What a killed process may have left in /dev/shm, once per node (docs/DDS.md "/dev/shm hygiene").
srun --ntasks-per-node=1 --overlap "$ANS" shm clean >/dev/null 2>&1 || true
log "done: $RUN (report.html, eval/index.html)"
