#!/usr/bin/env bash
# Crash-safe training: a run killed with SIGKILL at a random moment and then
# resumed ends with exactly the weights of an uninterrupted run (same seed,
# same thread count), whatever the kill interrupted (an epoch, a checkpoint
# write). Repeated for several kill times.
#   crash_resume_train.sh ROCTOMAP_BINARY [TRIALS]
set -euo pipefail
bin="$1"
trials="${2:-3}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
args=(--threads 1 train detector --epochs 6 --per-class 12 --max-points 64 --quiet --seed 3)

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
want=$(params_of "$out/full/detector.h5")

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
  got=$(params_of "$run/detector.h5")
  if [ "$got" != "$want" ]; then
    echo "trial $trial (killed after $delay_ms of $full_ms ms): resumed weights differ from the uninterrupted run"
    exit 1
  fi
  echo "trial $trial: killed after $delay_ms of $full_ms ms, resumed to identical weights"
done
echo "crash resume: ok"
