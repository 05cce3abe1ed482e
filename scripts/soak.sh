#!/usr/bin/env bash
# A soak with faults on one machine (docs/RELIABILITY.md "Soak"): an `ans server`, 8 workers (4 learning workers of
# the tiny arch, 4 FBE workers), `ans trainer --arch tiny`, and an `ans eval` client every EVAL_EVERY seconds, for
# --minutes M (default 3). Every 10 s the RSS, open files and threads of every process and the /dev/shm entries
# go into OUT/samples.csv (OUT/samples.html plots them). Faults at seeded random times after the warm-up (the
# first third): kill -9 of a worker (restarted), kill -9 of the trainer (restarted with --resume), SIGSTOP of a
# worker for 15 s (past the 1.5 s liveliness lease: the server releases it; it is restarted when it exits), and a
# malformed publisher (undecodable and invalid requests, 15 s). Any other exit is a failure.
# Pass, else exit 1: RSS of every process that lived through the run grew < 5% from the end of the warm-up to the
# end; its open files did not grow by more than 8; every eval report is complete; the resumed trainer lost at
# most one checkpoint interval of updates; no Fast DDS /dev/shm entry is left after the run (after `ans shm clean`,
# which removes what kill -9ed processes left; the count before it is reported too).
# Knobs: OUT=out/soak DOMAIN=62 SEED=1 EVAL_EVERY=60 ANS=build/ans PEER=build/tests/dds/dds_peer
set -euo pipefail
cd "$(dirname "$0")/.."

MINUTES=3
while [ $# -gt 0 ]; do
  case $1 in
    --minutes) MINUTES=$2; shift 2 ;;
    *) echo "usage: scripts/soak.sh [--minutes M]" >&2; exit 2 ;;
  esac
done
OUT=${OUT:-out/soak}
DOMAIN=${DOMAIN:-62}
SEED=${SEED:-1}
EVAL_EVERY=${EVAL_EVERY:-60}
CHECKPOINT_EVERY=40
if [ -z "${ANS:-}" ]; then
  scripts/install-deps.sh >/dev/null
  TARGETS="ans dds_peer" scripts/build.sh >/dev/null
  ANS=build/ans
fi
PEER=${PEER:-build/tests/dds/dds_peer}
RANDOM=$SEED
total_s=$((MINUTES * 60))
warm_s=$((total_s / 3))

rm -rf "$OUT"
mkdir -p "$OUT/logs"
shm_count() { find /dev/shm -maxdepth 1 \( -name 'fast*' -o -name 'sem.fast*' \) 2>/dev/null | wc -l; }
shm_before=$(shm_count)
[ -f "$OUT/data/val/manifest.json" ] || "$ANS" scenes generate --split val --count 3 --seed 5 --out "$OUT/data" >/dev/null
common=(--domain "$DOMAIN")

declare -A pid born   # role -> pid, role -> start time (s)
t0=$(date +%s)
now() { echo $(($(date +%s) - t0)); }
start() {  # role command...
  local role=$1
  shift
  "$@" >>"$OUT/logs/$role.log" 2>&1 &
  pid[$role]=$!
  born[$role]=$(now)
}
start server "$ANS" --log-level warn server --scenes "$OUT/data/val" --envs 20 --seed "$SEED" --max-steps 200 \
  --threads 1 "${common[@]}"
trainer_cmd=("$ANS" --log-level info trainer --arch tiny --run "$OUT/train" --seed "$SEED" --ppo-steps 4 --ppo-envs 2
  --memory-capacity 3000 --memory-gb 0.25 --checkpoint-every "$CHECKPOINT_EVERY" --broadcast-every-s 10
  --metrics-every-s 5 --threads 1 "${common[@]}")
start trainer "${trainer_cmd[@]}"
worker_cmd() {  # k
  if [ "$1" -le 4 ]; then
    echo "$ANS --log-level warn agent --policy ans --arch tiny --train --envs 2 --steps 100 --map-size 256 --threads 1 --seed $1 --domain $DOMAIN"
  else
    echo "$ANS --log-level warn agent --policy fbe --envs 2 --steps 100 --threads 1 --seed $1 --domain $DOMAIN"
  fi
}
for k in 1 2 3 4 5 6 7 8; do
  # shellcheck disable=SC2046
  start "worker$k" nice -n 5 $(worker_cmd $k)
done

stop_all() {
  for r in "${!pid[@]}"; do kill -INT "${pid[$r]}" 2>/dev/null || true; done
  for r in "${!pid[@]}"; do wait "${pid[$r]}" 2>/dev/null || true; done
}
trap stop_all EXIT

# The fault schedule: seeded times in [warm-up, end - 30 s].
span=$((total_s - 30 - warm_s))
[ "$span" -gt 10 ] || { echo "soak: --minutes too short for faults" >&2; exit 2; }
t_kill_worker=$((warm_s + RANDOM % span))
t_kill_trainer=$((warm_s + RANDOM % span))
t_stop_worker=$((warm_s + RANDOM % span))
t_garbage=$((warm_s + RANDOM % span))
victim=$((1 + RANDOM % 8))
sleeper=$((1 + RANDOM % 8))
[ "$sleeper" -ne "$victim" ] || sleeper=$((victim % 8 + 1))
echo "soak: $MINUTES min, warm-up $warm_s s; faults: kill -9 worker$victim at ${t_kill_worker}s, kill -9 trainer at" \
  "${t_kill_trainer}s, SIGSTOP worker$sleeper at ${t_stop_worker}s, malformed publisher at ${t_garbage}s"
echo "t_s,role,pid,rss_kb,fds,threads" >"$OUT/samples.csv"
sample() {
  local t
  t=$(now)
  for r in "${!pid[@]}"; do
    local p=${pid[$r]}
    [ -r "/proc/$p/status" ] || continue
    local rss threads fds
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$p/status")
    threads=$(awk '/^Threads:/ {print $2}' "/proc/$p/status")
    fds=$(find "/proc/$p/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l)
    echo "$t,$r,$p,${rss:-0},$fds,${threads:-0}" >>"$OUT/samples.csv"
  done
  echo "$t,shm,0,$(shm_count),0,0" >>"$OUT/samples.csv"
}

failures=()
sleeper_restarted=""
evals=0
trainer_loss=""
next_sample=0
next_eval=$EVAL_EVERY
while [ "$(now)" -lt "$total_s" ]; do
  t=$(now)
  if [ "$t" -ge "$next_sample" ]; then sample; next_sample=$((t + 10)); fi
  if [ "$t" -ge "$t_kill_worker" ]; then
    echo "soak: ${t}s kill -9 worker$victim"
    kill -9 "${pid[worker$victim]}" 2>/dev/null || true
    wait "${pid[worker$victim]}" 2>/dev/null || true
    # shellcheck disable=SC2046
    start "worker$victim" nice -n 5 $(worker_cmd $victim)
    t_kill_worker=999999
  fi
  if [ "$t" -ge "$t_kill_trainer" ]; then
    before=$(grep -o 'updates: [0-9]* SLAM ([^)]*), [0-9]* local, [0-9]* PPO' "$OUT/logs/trainer.log" | tail -1 |
      awk '{s=$2; l=$(NF-3); p=$(NF-1); print s + l + p}')
    echo "soak: ${t}s kill -9 trainer (last logged: ${before:-0} updates)"
    kill -9 "${pid[trainer]}" 2>/dev/null || true
    wait "${pid[trainer]}" 2>/dev/null || true
    start trainer "${trainer_cmd[@]}" --resume
    for _ in $(seq 1 300); do grep -q 'resumed\|error' "$OUT/logs/trainer.log" && break; sleep 0.2; done
    after=$(grep -o 'resumed .*: [0-9]* SLAM, [0-9]* local, [0-9]* PPO' "$OUT/logs/trainer.log" | tail -1 |
      sed 's/.*: \([0-9]*\) SLAM, \([0-9]*\) local, \([0-9]*\) PPO/\1 \2 \3/' | awk '{print $1 + $2 + $3}')
    if [ -z "$after" ]; then
      failures+=("the trainer did not resume (see $OUT/logs/trainer.log)")
    else
      trainer_loss=$(( ${before:-0} - after ))
      echo "soak: trainer resumed at $after updates (lost $trainer_loss; checkpoint every $CHECKPOINT_EVERY)"
      [ "$trainer_loss" -le "$CHECKPOINT_EVERY" ] ||
        failures+=("the resumed trainer lost $trainer_loss updates, more than one checkpoint interval")
    fi
    t_kill_trainer=999999
  fi
  if [ "$t" -ge "$t_stop_worker" ]; then
    echo "soak: ${t}s SIGSTOP worker$sleeper for 15 s"
    kill -STOP "${pid[worker$sleeper]}" 2>/dev/null || true
    ( sleep 15; kill -CONT "${pid[worker$sleeper]}" 2>/dev/null || true ) &
    t_stop_worker=999999
  fi
  if [ "$t" -ge "$t_garbage" ]; then
    echo "soak: ${t}s malformed publisher for 15 s"
    "$PEER" garbage "domain=$DOMAIN" >>"$OUT/logs/garbage.log" 2>&1 &
    g=$!
    ( sleep 15; kill -TERM "$g" 2>/dev/null || true ) &
    t_garbage=999999
  fi
  if [ "$t" -ge "$next_eval" ]; then
    evals=$((evals + 1))
    echo "soak: ${t}s eval $evals"
    if "$ANS" --log-level warn eval --policy fbe --scenes "$OUT/data/val" --episodes 2 --steps 100 --envs 2 \
      --seed "$evals" --report "$OUT/eval-$evals" "${common[@]}" >>"$OUT/logs/eval-$evals.log" 2>&1; then
      done_eps=$(grep -c '"episode_id"' "$OUT/eval-$evals/metrics.json" || true)
      [ "$done_eps" -eq 2 ] || failures+=("eval $evals: $done_eps of 2 episodes in its report")
    else
      failures+=("eval $evals failed (see $OUT/logs/eval-$evals.log)")
    fi
    next_eval=$(( $(now) + EVAL_EVERY ))
  fi
  for r in "${!pid[@]}"; do
    if ! kill -0 "${pid[$r]}" 2>/dev/null; then
      why=$(tail -1 "$OUT/logs/$r.log")
      if [ "$r" = "worker$sleeper" ] && [ "$t_stop_worker" -eq 999999 ] && [ -z "$sleeper_restarted" ]; then
        # Stopped past the 1.5 s liveliness lease, the server released its envs; until workers rejoin on their
        # own (issue 15) it exits with an error, and the soak restarts it as a supervisor would.
        echo "soak: $(now)s worker$sleeper exited after its SIGSTOP ($why); restarted"
        # shellcheck disable=SC2046
        start "worker$sleeper" nice -n 5 $(worker_cmd $sleeper)
        sleeper_restarted=1
      else
        failures+=("$r (pid ${pid[$r]}) exited at $(now)s: $why")
        unset "pid[$r]"
      fi
    fi
  done
  sleep 1
done
sample
end_s=$(now)
trap - EXIT
stop_all

# Growth from the end of the warm-up to the end, for processes alive all that time: sampled before the warm-up
# ended and in the last sampling round. (Not by clock tolerances: a loaded machine samples late, and a check that
# then lists no process would pass without checking anything; an empty list is a failure below.)
growth=$(awk -F, -v warm="$warm_s" '
  NR > 1 && $2 != "shm" {
    key = $2 "," $3
    if ($1 < warm) early[key] = 1
    if ($1 >= warm && !(key in first)) { first[key] = $4; ffd[key] = $5 }
    last[key] = $4; lfd[key] = $5; tl[key] = $1
    if ($1 > tmax) tmax = $1
  }
  END {
    for (k in first) if ((k in early) && tl[k] == tmax)
      printf "%s %.1f %d\n", k, 100 * (last[k] - first[k]) / first[k], lfd[k] - ffd[k]
  }' "$OUT/samples.csv" | sort)
echo "soak: RSS growth (%) and open-file growth after the warm-up, per process alive through the run:"
echo "$growth" | sed 's/^/  /'
while read -r key pct fdg; do
  [ -n "$key" ] || continue
  awk -v p="$pct" 'BEGIN { exit !(p >= 5.0) }' && failures+=("$key: RSS grew $pct% after the warm-up")
  [ "$fdg" -le 8 ] || failures+=("$key: $fdg more open files at the end than after the warm-up")
done <<<"$growth"
[ "$evals" -ge 1 ] || failures+=("no eval ran")
[ -n "$growth" ] || failures+=("no process was sampled both before the warm-up ended and at the end")

shm_after_exit=$(shm_count)
# What kill -9 left is swept by every ans process at its first participant (the restarted ones, each eval); what
# the last faults left, by the operator's command (docs/RELIABILITY.md "Shared memory"). Fast DDS's own
# `fastdds shm clean` keeps port segments and data-sharing pools.
"$ANS" shm clean | tail -1 | sed 's/^/soak: /'
shm_after_clean=$(shm_count)
echo "soak: /dev/shm entries before $shm_before, after the run $shm_after_exit, after ans shm clean $shm_after_clean"
[ "$shm_after_clean" -le "$shm_before" ] || failures+=("/dev/shm: $((shm_after_clean - shm_before)) entries left")

# The plot: RSS (MB) of each process against time, one polyline per process.
awk -F, -v T="$end_s" '
  NR > 1 && $2 != "shm" { k = $2 " (" $3 ")"; pts[k] = pts[k] sprintf("%.1f,%.1f ", 40 + 900 * $1 / T, 0); v[k, ++n[k]] = $4; t[k, n[k]] = $1; if ($4 > mx) mx = $4 }
  END {
    print "<!doctype html><meta charset=utf-8><title>ans soak</title><h1>RSS of each process (MB) against time (s)</h1>"
    printf "<svg width=1000 height=460 style=\"font:11px sans-serif\"><rect x=40 y=10 width=900 height=400 fill=none stroke=#999 />\n"
    printf "<text x=40 y=428>0 s</text><text x=900 y=428>%d s</text><text x=0 y=20>%.0f MB</text>\n", T, mx / 1024
    c = 0
    for (k in n) {
      col = sprintf("hsl(%d,70%%,40%%)", (c * 47) % 360); s = ""
      for (i = 1; i <= n[k]; ++i) s = s sprintf("%.1f,%.1f ", 40 + 900 * t[k, i] / T, 410 - 400 * v[k, i] / mx)
      printf "<polyline fill=none stroke=\"%s\" points=\"%s\"><title>%s</title></polyline>\n", col, s, k
      printf "<text x=950 y=%d fill=\"%s\">%s</text>\n", 20 + 12 * c, col, k
      ++c
    }
    print "</svg><p>Samples: samples.csv (t_s, role, pid, rss_kb, fds, threads; role shm = /dev/shm entries).</p>"
  }' "$OUT/samples.csv" >"$OUT/samples.html"

if [ ${#failures[@]} -gt 0 ]; then
  printf 'soak: FAIL: %s\n' "${failures[@]}" >&2
  exit 1
fi
echo "soak: pass ($MINUTES min, $evals evals, trainer lost ${trainer_loss:-?} updates; $OUT/samples.csv, $OUT/samples.html)"
