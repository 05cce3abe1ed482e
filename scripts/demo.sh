#!/usr/bin/env bash
# End-to-end demo from a clean clone: dependencies, build, a small generated dataset (train + val scenes with
# PointNav episodes), then the main job on localhost over DDS: an `ans server` hosting the val scenes, two
# `ans agent` workers exploring with FBE, and an `ans eval` client that runs named val episodes through the same
# server and writes metrics, Figure-4-style maps and an HTML report. MODE=explore runs the in-process explorer
# instead (same agent stack, no DDS; adds MJPG videos). Idempotent: scenes with the same counts are reused.
# Knobs (environment): MODE=dds|explore DATA=data/scenes OUT=out/demo TRAIN_COUNT=4 VAL_COUNT=7 EPISODES=1
#   STEPS=1000 VIDEO=1 SEED=1 DOMAIN=42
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
MODE=${MODE:-dds}
DOMAIN=${DOMAIN:-42}

scripts/install-deps.sh
TARGETS=ans scripts/build.sh

# Scenes: regenerate a split only when its manifest is missing or lists another number of scenes.
scene_count() { [ -f "$1/manifest.json" ] && grep -o '"scene_id"' "$1/manifest.json" | wc -l || echo 0; }
for split_count in "train:$TRAIN_COUNT" "val:$VAL_COUNT"; do
  split=${split_count%%:*}
  count=${split_count##*:}
  if [ "$(scene_count "$DATA/$split")" -ne "$count" ]; then
    echo "demo: generating $count $split scenes into $DATA/$split"
    build/ans scenes generate --split "$split" --count "$count" --seed "$SEED" --out "$DATA"
  else
    echo "demo: reusing $count $split scenes in $DATA/$split"
  fi
done

if [ "$MODE" = "dds" ]; then
  rm -rf "$OUT"
  mkdir -p "$OUT/logs"
  pids=()
  cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
  trap cleanup EXIT
  common=(--domain "$DOMAIN")
  echo "demo: ans server on the val scenes (8 environments, DDS domain $DOMAIN); logs in $OUT/logs"
  build/ans --log-level warn server --scenes "$DATA/val" --envs 8 --seed "$SEED" --max-steps "$STEPS" "${common[@]}" \
    >"$OUT/logs/server.log" 2>&1 &
  pids+=($!)
  for w in 1 2; do
    echo "demo: ans agent worker $w (FBE, 2 environments)"
    build/ans --log-level warn agent --policy fbe --envs 2 --steps "$STEPS" "${common[@]}" >"$OUT/logs/worker$w.log" 2>&1 &
    pids+=($!)
  done
  n_eval=$((EPISODES * VAL_COUNT))
  echo "demo: ans eval: $n_eval FBE episode(s) of $STEPS steps through the server, while the workers keep running"
  build/ans --log-level warn eval --scenes "$DATA/val" --episodes "$n_eval" --steps "$STEPS" --policy fbe --envs 4 \
    --seed "$SEED" --report "$OUT/eval" "${common[@]}"
  cleanup
  trap - EXIT
  echo
  echo "demo: results in $OUT/"
  echo "  $OUT/eval/index.html    HTML report: Cov, %Cov per episode and size class, maps"
  echo "  $OUT/eval/metrics.json  the same figures as JSON; episodes.csv one row per episode"
  echo "  $OUT/eval/maps/*.png    maps like the paper's Figure 4 (ground truth grey, predicted green, explored blue)"
  echo "  $OUT/logs/              server and worker logs"
  exit 0
fi
[ "$MODE" = "explore" ] || { echo "demo: MODE must be dds or explore, not '$MODE'" >&2; exit 2; }

video_flag=()
[ "$VIDEO" = "1" ] && video_flag=(--video)
rm -rf "$OUT"
echo "demo: FBE exploration, $EPISODES episode(s) per val scene, $STEPS steps"
build/ans --log-level warn explore --scenes "$DATA/val" --policy fbe --episodes "$EPISODES" --steps "$STEPS" \
  --seed "$SEED" --out "$OUT" "${video_flag[@]}"

echo
echo "demo: results in $OUT/"
echo "  $OUT/summary.json        Cov (m2) and %Cov overall and per size class, per episode"
echo "  $OUT/coverage_curve.csv  coverage every 25 steps"
echo "  $OUT/maps/*.png          maps like the paper's Figure 4 (ground truth grey, predicted green, explored blue)"
[ "$VIDEO" = "1" ] && echo "  $OUT/video/*.avi         RGB + map side by side (MJPG)"
exit 0
