#!/usr/bin/env bash
# The roctomap command end to end on a tiny run: trains, writes every output,
# resumes, and refuses bad options with a non-zero exit.
set -euo pipefail
bin="$1"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

"$bin" --threads 1 train detector --out "$out/run" --epochs 2 --per-class 8 --max-points 64 --quiet
for f in detector.h5 checkpoint.h5 metrics.csv summary.json loss.png accuracy.png; do
  [ -s "$out/run/$f" ] || { echo "missing output $f"; exit 1; }
done
[ "$(wc -l < "$out/run/metrics.csv")" -eq 3 ] || { echo "metrics.csv should have a header and 2 rows"; exit 1; }
grep -q '"overall_accuracy"' "$out/run/summary.json" || { echo "summary.json lacks overall_accuracy"; exit 1; }

# Resuming a finished run trains nothing more and keeps the history.
"$bin" --threads 1 train detector --out "$out/run" --epochs 3 --per-class 8 --max-points 64 --quiet --resume
[ "$(wc -l < "$out/run/metrics.csv")" -eq 4 ] || { echo "resume should add exactly one epoch"; exit 1; }

# Bad input: a non-numeric option and a missing required option fail cleanly.
if "$bin" train detector --out "$out/x" --epochs many 2>/dev/null; then echo "accepted --epochs many"; exit 1; fi
if "$bin" train detector 2>/dev/null; then echo "accepted a missing --out"; exit 1; fi
echo "cli smoke: ok"
