#!/usr/bin/env bash
# The paper's Table 2 (exploration, %Cov / Cov overall and per size class) and Figure 3 (%Cov against steps) on
# generated val scenes, in-process (`ans explore`, noise on), every policy on the same episodes and seed, written
# by `ans results` into OUT/results.md and OUT/results.html.
# Rows: Random, FBE (depth-projection mapper + frontier goals), ANS w/o local policy (deterministic planner
# actions), ANS w/o global policy (frontier goals on the Neural SLAM map), ANS w/o pose estimator (raw odometry),
# ANS (network local policy; the pose estimator where its slam_pose.json verdict says it helps).
# Knobs: WEIGHTS=ans-small (folder or shipped model name) ARCH=small VAL_COUNT=14 VAL_SEED=2 EPISODES=4 STEPS=1000
#   DATA=data/val-table OUT=out/paper-table POLICIES="random fbe ans-det ans-frontier ans-nopose ans" ANS=...
set -euo pipefail
cd "$(dirname "$0")/.."

WEIGHTS=${WEIGHTS:-ans-small}
ARCH=${ARCH:-small}
VAL_COUNT=${VAL_COUNT:-14}
VAL_SEED=${VAL_SEED:-2}
EPISODES=${EPISODES:-4}
STEPS=${STEPS:-1000}
DATA=${DATA:-data/val-table}
OUT=${OUT:-out/paper-table}
POLICIES=${POLICIES:-random fbe ans-det ans-frontier ans-nopose ans}

if [ -z "${ANS:-}" ]; then
  scripts/install-deps.sh
  TARGETS=ans scripts/build.sh
  ANS=build/ans
fi
if [ ! -f "$DATA/val/manifest.json" ]; then
  "$ANS" scenes generate --split val --count "$VAL_COUNT" --seed "$VAL_SEED" --out "$DATA"
fi
mkdir -p "$OUT"
common=(--scenes "$DATA/val" --episodes "$EPISODES" --steps "$STEPS" --seed 1 --envs 4)
learned=(--policy ans --arch "$ARCH" --weights "$WEIGHTS")
runs=()
for p in $POLICIES; do
  case $p in
    random) args=(--policy random); name="Random" ;;
    fbe) args=(--policy fbe); name="FBE" ;;
    ans-det) args=("${learned[@]}" --local deterministic); name="ANS w/o local policy (deterministic)" ;;
    ans-frontier) args=("${learned[@]}" --global-goals frontier); name="ANS w/o global policy (FBE goals)" ;;
    ans-nopose) args=("${learned[@]}" --no-pose-estimator); name="ANS w/o pose estimator" ;;
    ans) args=("${learned[@]}"); name="ANS" ;;
    *) echo "paper_table: unknown policy '$p'" >&2; exit 2 ;;
  esac
  echo "paper_table: $name"
  "$ANS" --log-level warn explore "${common[@]}" "${args[@]}" --out "$OUT/$p" >"$OUT/$p.log" 2>&1 ||
    { echo "paper_table: $name failed, see $OUT/$p.log" >&2; exit 1; }
  runs+=(--run "$name=$OUT/$p")
done
"$ANS" results "${runs[@]}" --markdown "$OUT/results.md" --html "$OUT/results.html" \
  --title "Exploration on $VAL_COUNT generated val scenes (seed $VAL_SEED), $EPISODES x $STEPS steps each"
cat "$OUT/results.md"
echo "paper_table: $OUT/results.md, $OUT/results.html"
