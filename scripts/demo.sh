#!/usr/bin/env bash
# End-to-end demo from a clean clone: dependencies, build, a small generated dataset (train + val scenes with
# PointNav episodes), then the main job on localhost over DDS (MODE=train, the default): an `ans server` on the
# train scenes, two learning workers (`ans agent --policy ans --train`) and `ans trainer`, which trains the Neural
# SLAM module, the global policy (PPO) and the local policy (imitation) for TRAIN_SECONDS and exports its weights;
# then an `ans server` on the val scenes evaluates the trained agent and frontier-based exploration (FBE) on the
# same episodes and seed (the trained agent also with the deterministic local policy, the paper's ablation), and
# `ans trainer report` compares them next to the training curves.
# MODE=dds: only the FBE evaluation over DDS (two FBE workers + `ans eval`, no LibTorch needed). MODE=explore: the
# in-process explorer (same agent stack, no DDS; adds MJPG videos). Idempotent: scenes with the same counts are
# reused.
# Knobs (environment): MODE=train|dds|explore DATA=data/scenes OUT=out/demo TRAIN_COUNT=4 VAL_COUNT=7 EPISODES=1
#   STEPS=1000 VIDEO=1 SEED=1 DOMAIN=42; MODE=train: TRAIN_SECONDS=600 ARCH=small WORKERS=2 WORKER_ENVS=2
#   TRAIN_STEPS=250 (steps of a training episode), EXPERT_FRAME=estimate (the imitation expert's pose: estimate,
#   a deviation that lets the local policy learn in minutes, or true = the reference; docs/LEARNING.md),
#   MAPPER_INPUT=depth (the depth projection is the map, as the shipped weights; rgb = the reference's mapper
#   network, which does not learn a useful map in ten CPU minutes: docs/LEARNING.md "Mapper input"),
#   TRAINER_ARGS="" (more `ans trainer` options, e.g.
#   "--obstacle-pos-weight 10"), EVAL_ARGS="" (more `ans eval --policy ans` options, e.g. "--global-goals mean
#   --pose-estimator-always" for the goal and pose handling before issue 6, or "--new-goal-when-reached");
#   ANS=path/to/ans skips the install and build (own build dir).
set -euo pipefail
cd "$(dirname "$0")/.."

DATA=${DATA:-data/scenes}
OUT=${OUT:-out/demo}
TRAIN_COUNT=${TRAIN_COUNT:-4}
VAL_COUNT=${VAL_COUNT:-7}     # val indices 2 and 5 of every 7 are large: 7 scenes = 5 small + 2 large
EPISODES=${EPISODES:-1}       # per val scene
STEPS=${STEPS:-1000}
VIDEO=${VIDEO:-1}
SEED=${SEED:-1}
MODE=${MODE:-train}
DOMAIN=${DOMAIN:-42}
TRAIN_SECONDS=${TRAIN_SECONDS:-600}
ARCH=${ARCH:-small}
WORKERS=${WORKERS:-2}
WORKER_ENVS=${WORKER_ENVS:-2}
TRAIN_STEPS=${TRAIN_STEPS:-250}  # 10 global decisions an episode: a PPO column of 10 (see --ppo-steps below)
EXPERT_FRAME=${EXPERT_FRAME:-estimate}
MAPPER_INPUT=${MAPPER_INPUT:-depth}
read -r -a trainer_extra <<<"${TRAINER_ARGS:-}"
read -r -a eval_extra <<<"${EVAL_ARGS:-}"

case $MODE in train|dds|explore) ;; *) echo "demo: MODE must be train, dds or explore, not '$MODE'" >&2; exit 2 ;; esac
if [ -z "${ANS:-}" ]; then
  scripts/install-deps.sh
  TARGETS=ans scripts/build.sh
  ANS=build/ans
fi

# Scenes: regenerate a split only when its manifest is missing or lists another number of scenes.
scene_count() { [ -f "$1/manifest.json" ] && grep -o '"scene_id"' "$1/manifest.json" | wc -l || echo 0; }
for split_count in "train:$TRAIN_COUNT" "val:$VAL_COUNT"; do
  split=${split_count%%:*}
  count=${split_count##*:}
  if [ "$(scene_count "$DATA/$split")" -ne "$count" ]; then
    echo "demo: generating $count $split scenes into $DATA/$split"
    "$ANS" scenes generate --split "$split" --count "$count" --seed "$SEED" --out "$DATA"
  else
    echo "demo: reusing $count $split scenes in $DATA/$split"
  fi
done

pids=()
stop_all() {  # SIGINT each background process we started, then wait for them
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
common=(--domain "$DOMAIN")
n_eval=$((EPISODES * VAL_COUNT))

if [ "$MODE" = "train" ]; then
  "$ANS" trainer --help >/dev/null 2>&1 || { echo "demo: this ans has no 'trainer' (built without LibTorch?); MODE=dds runs without it" >&2; exit 1; }
  rm -rf "$OUT"
  mkdir -p "$OUT/logs"
  trap stop_all EXIT
  echo "demo: ans server on the train scenes ($((WORKERS * WORKER_ENVS)) environments, supervision for the SLAM"
  echo "      samples, DDS domain $DOMAIN); logs in $OUT/logs"
  # Server and workers run niced: on a small machine the trainer is the bottleneck (it trains on a fraction of what
  # arrives, docs/BENCHMARKS.md "Training throughput"), so the cores go to it first and the workers use the rest.
  nice -n 10 "$ANS" --log-level warn server --scenes "$DATA/train" --envs $((WORKERS * WORKER_ENVS)) --seed "$SEED" \
    --max-steps "$TRAIN_STEPS" --threads 1 "${common[@]}" >"$OUT/logs/server-train.log" 2>&1 &
  pids+=($!)
  echo "demo: ans trainer --arch $ARCH --mapper-input $MAPPER_INPUT for $TRAIN_SECONDS s into $OUT/train"
  # PPO columns of one training episode's decisions (TRAIN_STEPS / 25), 4 columns an update.
  "$ANS" --log-level info trainer --arch "$ARCH" --run "$OUT/train" --seconds "$TRAIN_SECONDS" --seed "$SEED" \
    --ppo-steps $((TRAIN_STEPS / 25)) --ppo-envs 4 --broadcast-every-s 30 --metrics-every-s 10 \
    --mapper-input "$MAPPER_INPUT" --no-checkpoint-memory "${trainer_extra[@]}" "${common[@]}" >"$OUT/logs/trainer.log" 2>&1 &
  trainer_pid=$!
  pids+=($trainer_pid)
  for w in $(seq 1 "$WORKERS"); do
    echo "demo: learning worker $w (ans agent --policy ans --arch $ARCH --train, $WORKER_ENVS environments)"
    nice -n 10 "$ANS" --log-level info agent --policy ans --arch "$ARCH" --train --expert-frame "$EXPERT_FRAME" \
      --mapper-input "$MAPPER_INPUT" --envs "$WORKER_ENVS" --steps "$TRAIN_STEPS" \
      --threads 1 --seed $((SEED + w)) "${common[@]}" >"$OUT/logs/worker$w.log" 2>&1 &
    pids+=($!)
  done
  t0=$(date +%s)
  while kill -0 "$trainer_pid" 2>/dev/null; do
    sleep 30
    line=$(grep 'info trainer: .* workers, ' "$OUT/logs/trainer.log" | tail -n 1 | sed 's/^\[ans\] info trainer: //')
    [ -n "$line" ] && echo "demo: $(( $(date +%s) - t0 )) s: $line"
  done
  wait "$trainer_pid" || { echo "demo: the trainer failed, see $OUT/logs/trainer.log" >&2; exit 1; }
  grep 'trainer done' "$OUT/logs/trainer.log" | sed 's/^/demo: /' || true
  stop_all

  echo "demo: ans server on the val scenes; evaluating the trained agent and FBE on the same $n_eval episode(s)"
  "$ANS" --log-level warn server --scenes "$DATA/val" --envs 4 --seed "$SEED" --max-steps "$STEPS" \
    "${common[@]}" >"$OUT/logs/server-val.log" 2>&1 &
  pids+=($!)
  eval_args=(--scenes "$DATA/val" --episodes "$n_eval" --steps "$STEPS" --envs 4 --seed "$SEED" "${common[@]}")
  echo "demo: ans eval --policy ans --arch $ARCH --weights $OUT/train"
  "$ANS" --log-level warn eval --policy ans --arch "$ARCH" --weights "$OUT/train" --report "$OUT/eval-ans" \
    "${eval_extra[@]}" "${eval_args[@]}"
  # The paper's ablation "ANS w/o local policy + deterministic planner": the trained SLAM and global policy with the
  # planner's turn-or-forward rule, which separates what the mapper/global policy learnt from the local policy.
  echo "demo: ans eval --policy ans --arch $ARCH --weights $OUT/train --local deterministic"
  "$ANS" --log-level warn eval --policy ans --arch "$ARCH" --weights "$OUT/train" --local deterministic \
    --report "$OUT/eval-ans-det" "${eval_extra[@]}" "${eval_args[@]}"
  echo "demo: ans eval --policy fbe"
  "$ANS" --log-level warn eval --policy fbe --report "$OUT/eval-fbe" "${eval_args[@]}"
  # The shipped weights (models/ans-small, trained for about two hours by scripts/train.sh) on the same episodes:
  # what a longer run gives, next to what this short one gave. By folder, not by the shipped name: ans looks names
  # up beside its own binary, and ANS may be a binary built or installed elsewhere.
  shipped=()
  if [ "$ARCH" = "small" ] && [ -f models/ans-small/slam.pt ]; then
    echo "demo: ans eval --policy ans --arch small --weights models/ans-small (the shipped weights)"
    "$ANS" --log-level warn eval --policy ans --arch small --weights models/ans-small --report "$OUT/eval-shipped" \
      "${eval_args[@]}"
    shipped=(--eval "shipped ans-small=$OUT/eval-shipped")
  fi
  stop_all
  trap - EXIT
  "$ANS" trainer report --run "$OUT/train" "${shipped[@]}" --eval "trained $ARCH=$OUT/eval-ans" \
    --eval "trained $ARCH, deterministic local=$OUT/eval-ans-det" --eval "FBE=$OUT/eval-fbe" >/dev/null
  echo
  echo "demo: results in $OUT/"
  echo "  $OUT/train/report.html     training curves (SLAM / local / PPO losses, map IoU, frames/s) and the"
  echo "                             trained agent vs FBE on the val episodes (Cov, %Cov), with links to:"
  echo "  $OUT/eval-ans/index.html   the trained agent's eval report (maps like the paper's Figure 4)"
  echo "  $OUT/eval-ans-det/index.html  the trained SLAM + global policy with the deterministic local policy"
  echo "  $OUT/eval-fbe/index.html   FBE's eval report"
  [ ${#shipped[@]} -gt 0 ] && echo "  $OUT/eval-shipped/index.html  the shipped weights (models/ans-small) on the same episodes"
  echo "  $OUT/train/{slam,global,local}.pt  the trained weights (ans eval/explore --policy ans --weights DIR)"
  echo "  $OUT/train/metrics.csv     the training metrics; checkpoint/ resumes with ans trainer --resume"
  echo "  $OUT/logs/                 server, trainer and worker logs"
  exit 0
fi

if [ "$MODE" = "dds" ]; then
  rm -rf "$OUT"
  mkdir -p "$OUT/logs"
  trap stop_all EXIT
  echo "demo: ans server on the val scenes (8 environments, DDS domain $DOMAIN); logs in $OUT/logs"
  "$ANS" --log-level warn server --scenes "$DATA/val" --envs 8 --seed "$SEED" --max-steps "$STEPS" "${common[@]}" \
    >"$OUT/logs/server.log" 2>&1 &
  pids+=($!)
  for w in 1 2; do
    echo "demo: ans agent worker $w (FBE, 2 environments)"
    "$ANS" --log-level warn agent --policy fbe --envs 2 --steps "$STEPS" "${common[@]}" >"$OUT/logs/worker$w.log" 2>&1 &
    pids+=($!)
  done
  echo "demo: ans eval: $n_eval FBE episode(s) of $STEPS steps through the server, while the workers keep running"
  "$ANS" --log-level warn eval --scenes "$DATA/val" --episodes "$n_eval" --steps "$STEPS" --policy fbe --envs 4 \
    --seed "$SEED" --report "$OUT/eval" "${common[@]}"
  stop_all
  trap - EXIT
  echo
  echo "demo: results in $OUT/"
  echo "  $OUT/eval/index.html    HTML report: Cov, %Cov per episode and size class, maps"
  echo "  $OUT/eval/metrics.json  the same figures as JSON; episodes.csv one row per episode"
  echo "  $OUT/eval/maps/*.png    maps like the paper's Figure 4 (ground truth grey, predicted green, explored blue)"
  echo "  $OUT/logs/              server and worker logs"
  exit 0
fi

video_flag=()
[ "$VIDEO" = "1" ] && video_flag=(--video)
rm -rf "$OUT"
echo "demo: FBE exploration, $EPISODES episode(s) per val scene, $STEPS steps"
"$ANS" --log-level warn explore --scenes "$DATA/val" --policy fbe --episodes "$EPISODES" --steps "$STEPS" \
  --seed "$SEED" --out "$OUT" "${video_flag[@]}"

echo
echo "demo: results in $OUT/"
echo "  $OUT/summary.json        Cov (m2) and %Cov overall and per size class, per episode"
echo "  $OUT/coverage_curve.csv  coverage every 25 steps"
echo "  $OUT/maps/*.png          maps like the paper's Figure 4 (ground truth grey, predicted green, explored blue)"
[ "$VIDEO" = "1" ] && echo "  $OUT/video/*.avi         RGB + map side by side (MJPG)"
exit 0
