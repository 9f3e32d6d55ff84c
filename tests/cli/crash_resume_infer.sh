#!/usr/bin/env bash
# Crash-safe mapping: `roctomap infer` killed with SIGKILL at a random moment
# and rerun with --resume ends with exactly the outputs of an uninterrupted
# run: the map is saved atomically after every day, and a resumed run starts
# again at the first day the saved map does not hold, so no observation is
# counted twice.
#   crash_resume_infer.sh ROCTOMAP_BINARY [TRIALS]
set -euo pipefail
bin="$1"
trials="${2:-3}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$bin" --threads 1 simulate --out "$work/data" --days 4 --scans-per-day 4 --azimuth-steps 256 --bev-days none >/dev/null 2>&1
"$bin" --threads 1 train detector --out "$work/det" --epochs 1 --per-class 4 --max-points 32 --quiet >/dev/null 2>&1
args=(--threads 1 infer --data "$work/data" --days all --detector "$work/det/detector.h5" --fusion-type bayes --quiet
      --no-exports)

t0=$(date +%s%N)
"$bin" "${args[@]}" --out "$work/full" >/dev/null 2>&1
full_ms=$(( ($(date +%s%N) - t0) / 1000000 ))

for trial in $(seq 1 "$trials"); do
  out="$work/killed$trial"
  delay_ms=$(( full_ms * (20 + RANDOM % 70) / 100 ))
  "$bin" "${args[@]}" --out "$out" >/dev/null 2>&1 &
  pid=$!
  sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  done_days=$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['days_done']))" "$out/progress.json" 2>/dev/null || echo 0)
  "$bin" "${args[@]}" --out "$out" --resume >/dev/null 2>&1
  for d in 01 02 03 04; do
    cmp -s "$work/full/days/$d/cells.ply" "$out/days/$d/cells.ply" \
      || { echo "trial $trial (killed after $delay_ms of $full_ms ms, $done_days days saved): day $d differs"; exit 1; }
  done
  cmp -s <(sed 1d "$work/full/timing.csv" | cut -d, -f1-5) <(sed 1d "$out/timing.csv" | cut -d, -f1-5) \
    || { echo "trial $trial: timing.csv does not list each scan once"; exit 1; }
  echo "trial $trial: killed after $delay_ms of $full_ms ms with $done_days day(s) saved; resumed to identical maps"
done
echo "crash resume infer: ok"
