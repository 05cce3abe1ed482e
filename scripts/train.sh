#!/usr/bin/env bash
# Trains the small Active Neural SLAM agent the way models/ans-small was trained (models/ans-small/README.md):
# a generated train split, an `ans server`, two learning workers (`ans agent --policy ans --train`) and
# `ans trainer` on localhost over DDS for SECONDS_TRAIN, then packs the exported weights (fp16) with slam_pose.json
# and the report into OUT/model. One stage per call: INIT=DIR (a previous stage's OUT/train or a shipped model name)
# continues from those weights with fresh optimisers, as the shipped weights' second stage did.
# Knobs (environment): SECONDS_TRAIN=3600 OUT=out/train-small DATA=data/train-scenes SCENES=12 SEED=1 STEPS=500
#   DOMAIN=61 INIT="" EXPERT_FRAME=estimate (true = the reference's expert) MAPPER_INPUT=rgb (depth: the depth
#   projection is the map, networks/arch.h) TRAINER_ARGS="" (more trainer options)
#   ANS=path/to/ans skips the install and build.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_TRAIN=${SECONDS_TRAIN:-3600}
OUT=${OUT:-out/train-small}
DATA=${DATA:-data/train-scenes}
SCENES=${SCENES:-12}
SEED=${SEED:-1}
STEPS=${STEPS:-500}
DOMAIN=${DOMAIN:-61}
INIT=${INIT:-}
EXPERT_FRAME=${EXPERT_FRAME:-estimate}
MAPPER_INPUT=${MAPPER_INPUT:-rgb}
read -r -a trainer_extra <<<"${TRAINER_ARGS:-}"

if [ -z "${ANS:-}" ]; then
  scripts/install-deps.sh
  TARGETS=ans scripts/build.sh
  ANS=build/ans
fi
if [ ! -f "$DATA/train/manifest.json" ]; then
  "$ANS" scenes generate --split train --count "$SCENES" --seed "$SEED" --out "$DATA"
fi
init=()
[ -n "$INIT" ] && init=(--init-weights "$INIT")

rm -rf "$OUT"
mkdir -p "$OUT/logs"
pids=()
stop_all() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap stop_all EXIT
common=(--domain "$DOMAIN")
# The trainer is the bottleneck on a small machine: server and workers run niced (docs/BENCHMARKS.md).
nice -n 10 "$ANS" --log-level warn server --scenes "$DATA/train" --envs 4 --seed "$SEED" --max-steps "$STEPS" \
  --threads 1 "${common[@]}" >"$OUT/logs/server.log" 2>&1 &
pids+=($!)
# Deviations from the reference schedule, each measured in docs/LEARNING.md "Shipped weights".
"$ANS" --log-level info trainer --arch small --run "$OUT/train" --seconds "$SECONDS_TRAIN" --seed "$SEED" \
  --ppo-steps $((STEPS / 25)) --ppo-envs 4 --broadcast-every-s 60 --metrics-every-s 30 --checkpoint-every 500 \
  --no-checkpoint-memory --mapper-input "$MAPPER_INPUT" --obstacle-pos-weight 3 --slam-lr 5e-4 --local-lr 1e-3 "${init[@]}" "${trainer_extra[@]}" \
  "${common[@]}" >"$OUT/logs/trainer.log" 2>&1 &
trainer=$!
pids+=($trainer)
for w in 1 2; do
  nice -n 10 "$ANS" --log-level info agent --policy ans --arch small --train --expert-frame "$EXPERT_FRAME" \
    --mapper-input "$MAPPER_INPUT" --envs 2 --steps "$STEPS" --threads 1 --seed $((SEED + w)) "${common[@]}" >"$OUT/logs/worker$w.log" 2>&1 &
  pids+=($!)
done
echo "train: $SECONDS_TRAIN s of ans trainer --arch small into $OUT/train (logs in $OUT/logs)"
wait "$trainer" || { echo "train: the trainer failed, see $OUT/logs/trainer.log" >&2; exit 1; }
grep 'trainer done' "$OUT/logs/trainer.log" | sed 's/^/train: /' || true
stop_all
trap - EXIT
# The shipped form (models/NAME): fp16 tensors, half the size, loaded back as float32.
"$ANS" trainer pack --arch small --weights "$OUT/train" --out "$OUT/model" >/dev/null
cp "$OUT/train/report.html" "$OUT/model/"
echo "train: weights in $OUT/model (fp16; ans explore|eval --policy ans --arch small --mapper-input $MAPPER_INPUT --weights $OUT/model)"
