#!/usr/bin/env bash
# End-to-end demo from a clean clone: dependencies, build, a small generated dataset (train + val scenes with
# PointNav episodes), then frontier-based exploration (FBE) on the val scenes with metrics, Figure-4-style maps and
# videos. Idempotent: existing scenes with the same counts are reused; out/demo is rewritten.
# Knobs (environment): DATA=data/scenes OUT=out/demo TRAIN_COUNT=4 VAL_COUNT=7 EPISODES=1 STEPS=1000 VIDEO=1 SEED=1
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

scripts/install-deps.sh
scripts/build.sh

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
