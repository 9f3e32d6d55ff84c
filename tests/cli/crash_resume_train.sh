#!/usr/bin/env bash
# Crash-safe training: a run killed with SIGKILL at a random moment and then
# resumed ends with exactly the weights of an uninterrupted run (same seed,
# same thread count), whatever the kill interrupted (an epoch, a checkpoint
# write). Repeated for several kill times. MODEL is detector (the default) or
# fusion (the Nap-LSTM, on two tiny simulated days; the observation cache is
# recorded once, before the timed runs, so the kills land in training).
#   crash_resume_train.sh ROCTOMAP_BINARY [TRIALS] [MODEL]
set -euo pipefail
bin="$1"
trials="${2:-3}"
model="${3:-detector}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
case "$model" in
  detector)
    args=(--threads 1 train detector --epochs 6 --steps 8 --per-class 12 --max-points 64 --quiet --seed 3) ;;
  fusion)
    "$bin" --threads 1 simulate --out "$out/data" --days 2 --scans-per-day 4 --azimuth-steps 256 --bev-days none >/dev/null
    "$bin" --threads 1 train detector --out "$out/det" --epochs 1 --per-class 4 --max-points 32 --quiet >/dev/null
    base=(--threads 1 train fusion --data "$out/data" --days 01-02 --detector "$out/det/detector.h5"
          --cache "$out/observations.h5" --batch 32 --segment 4 --patience 0 --quiet --seed 3)
    "$bin" "${base[@]}" --epochs 1 --out "$out/record" >/dev/null
    args=("${base[@]}" --epochs 12) ;;
  *) echo "crash_resume_train.sh: MODEL is detector or fusion, not '$model'" >&2; exit 2 ;;
esac

params_of() {  # the /params checksum and every parameter's bytes, as one digest
  /usr/bin/python3 - "$1" <<'PY'
import hashlib, sys, h5py
h = hashlib.sha256()
with h5py.File(sys.argv[1], "r") as f:
    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            h.update(name.encode()); h.update(obj[()].tobytes())
    f["params"].visititems(visit)
print(h.hexdigest())
PY
}

t0=$(date +%s%N)
"$bin" "${args[@]}" --out "$out/full"
t1=$(date +%s%N)
full_ms=$(( (t1 - t0) / 1000000 ))
# The saved model and the last checkpoint (the fusion model is the best
# epoch's, the checkpoint the last one's).
digest() { for f in "$1/$model.h5" "$1/checkpoint.h5"; do if [ -f "$f" ]; then params_of "$f"; fi; done; }
want=$(digest "$out/full")

for trial in $(seq 1 "$trials"); do
  run="$out/killed$trial"
  delay_ms=$(( full_ms * (15 + RANDOM % 75) / 100 ))
  "$bin" "${args[@]}" --out "$run" &
  pid=$!
  sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  # No temp file survives as a finished file; the checkpoint is whole or absent.
  if ls "$run"/*.tmp.* >/dev/null 2>&1; then echo "note: a temp file of the killed write is left: $(ls "$run"/*.tmp.*)"; fi
  "$bin" "${args[@]}" --out "$run" --resume
  got=$(digest "$run")
  if [ "$got" != "$want" ]; then
    echo "trial $trial (killed after $delay_ms of $full_ms ms): resumed weights differ from the uninterrupted run"
    exit 1
  fi
  echo "trial $trial: killed after $delay_ms of $full_ms ms, resumed to identical weights"
done
echo "crash resume ($model): ok"
