#!/usr/bin/env bash
# Builds the image, runs docker/compose.yaml (discovery server, server, 2 workers, eval client on one network) until
# the eval client exits, checks its report and tears the stack down. Works with `docker compose` or podman-compose:
#   docker/check.sh            # from anywhere; ENGINE=podman to force podman
set -euo pipefail
cd "$(dirname "$0")/.."

engine=${ENGINE:-}
if [[ -z "$engine" ]]; then
  if command -v docker >/dev/null && docker compose version >/dev/null 2>&1; then engine=docker
  elif command -v podman-compose >/dev/null; then engine=podman
  else echo "docker/check.sh: needs docker with the compose plugin, or podman-compose" >&2; exit 2; fi
fi
if [[ "$engine" == docker ]]; then compose=(docker compose -p ans-check -f docker/compose.yaml); cli=docker
else compose=(podman-compose -p ans-check -f docker/compose.yaml); cli=podman; fi

out=${OUT:-out/docker-check}
rm -rf "$out" && mkdir -p "$out"
cleanup() { "${compose[@]}" down -v >/dev/null 2>&1 || true; }
trap cleanup EXIT

"$cli" build -f docker/Dockerfile -t ans:latest .
"${compose[@]}" up -d

# The eval container's name differs between engines; find it by its compose service label.
eval_id=""
for _ in $(seq 1 60); do
  eval_id=$("$cli" ps -a -q --filter label=com.docker.compose.service=eval --filter label=com.docker.compose.project=ans-check | head -1)
  [[ -n "$eval_id" ]] && break
  sleep 1
done
[[ -n "$eval_id" ]] || { echo "docker/check.sh: no eval container" >&2; exit 1; }
status=$(timeout 900 "$cli" wait "$eval_id")
"$cli" logs "$eval_id" 2>&1 | tail -3
[[ "$status" == 0 ]] || { echo "docker/check.sh: eval exited with $status" >&2; exit 1; }

"$cli" cp "$eval_id":/reports/eval "$out/eval"
for f in index.html metrics.json episodes.csv; do
  [[ -s "$out/eval/$f" ]] || { echo "docker/check.sh: the report has no $f" >&2; exit 1; }
done
grep -q '"episodes"' "$out/eval/metrics.json" || { echo "docker/check.sh: metrics.json names no episodes" >&2; exit 1; }

# SIGTERM must end every long-running service cleanly (exit 0, well before the engine's 10 s kill).
start=$(date +%s)
"${compose[@]}" stop >/dev/null 2>&1
for svc in discovery server worker-1 worker-2; do
  id=$("$cli" ps -a -q --filter label=com.docker.compose.service=$svc --filter label=com.docker.compose.project=ans-check | head -1)
  code=$("$cli" inspect -f '{{.State.ExitCode}}' "$id")
  [[ "$code" == 0 ]] || { echo "docker/check.sh: $svc exited with $code after SIGTERM" >&2; exit 1; }
done
echo "docker/check.sh: ok ($engine): report in $out/eval, stack stopped in $(( $(date +%s) - start )) s"
