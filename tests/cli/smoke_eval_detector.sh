#!/usr/bin/env bash
# Fine-tuning the detector on mapping days and scoring it, end to end on a
# tiny simulated dataset (seconds): pretrain on simulated objects, fine-tune
# from those weights with the fine-tuning defaults (lr 0.001, 10 epochs),
# evaluate on a held-out day (table and JSON), and refuse bad input.
set -euo pipefail
bin="$1"
kitti="${2:-}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
run() { "$bin" --threads 1 "$@"; }

run simulate --out "$out/sim" --days 2 --scans-per-day 3 --azimuth-steps 128 --bev-days none >/dev/null
run train detector --out "$out/pre" --epochs 1 --per-class 8 --max-points 64 --quiet

# Fine-tuning: defaults become 10 epochs at lr 0.001 when --data is given.
run train detector --out "$out/ft" --data "$out/sim" --days 01 --val-days 02 --scan-stride 1 \
  --init "$out/pre/detector.h5" --max-points 64 --quiet
[ -s "$out/ft/detector.h5" ] || { echo "fine-tuning wrote no detector.h5"; exit 1; }
[ "$(wc -l < "$out/ft/metrics.csv")" -eq 11 ] || { echo "fine-tuning should default to 10 epochs"; exit 1; }
lr1="$(sed -n 2p "$out/ft/metrics.csv" | cut -d, -f2)"
awk -v lr="$lr1" 'BEGIN { exit !(lr > 0.00099 && lr < 0.00101) }' || { echo "first epoch lr $lr1, not 0.001"; exit 1; }
# --epochs given explicitly wins.
run train detector --out "$out/ft2" --data "$out/sim" --days 01 --epochs 2 --max-points 64 --quiet
[ "$(wc -l < "$out/ft2/metrics.csv")" -eq 3 ] || { echo "--epochs 2 was not honoured"; exit 1; }

# Evaluation on a day: table on stdout, JSON with the documented keys.
run eval detector --model "$out/ft/detector.h5" --data "$out/sim" --days 02 --json "$out/eval.json" > "$out/table.txt"
grep -q "precision" "$out/table.txt" || { echo "no table"; cat "$out/table.txt"; exit 1; }
grep -q "confusion" "$out/table.txt" || { echo "no confusion matrix"; exit 1; }
for key in overall_accuracy mean_accuracy per_class confusion classes precision recall support; do
  grep -q "\"$key\"" "$out/eval.json" || { echo "eval.json lacks $key"; exit 1; }
done
if [ -n "$kitti" ] && [ -d "$kitti" ]; then
  run eval detector --model "$out/pre/detector.h5" --kitti "$kitti" --kitti-frames 1 --json "$out/kitti.json" >/dev/null
  grep -q '"overall_accuracy"' "$out/kitti.json" || { echo "kitti.json lacks overall_accuracy"; exit 1; }
  grep -q '"frame_bootstrap"' "$out/kitti.json" || { echo "kitti.json lacks the bootstrap interval"; exit 1; }
  # Each frame seen from above, and every scored cluster.
  run eval detector --model "$out/pre/detector.h5" --kitti "$kitti" --kitti-frames 2 --images "$out/img" >/dev/null
  [ -s "$out/img/000000.png" ] && [ -s "$out/img/000001.png" ] || { echo "--images wrote no frame images"; exit 1; }
  head -1 "$out/img/clusters.csv" | grep -q '^frame,truth,predicted,confidence' || { echo "clusters.csv header"; exit 1; }
  [ "$(wc -l < "$out/img/clusters.csv")" -gt 5 ] || { echo "clusters.csv has too few clusters"; exit 1; }
  if run eval detector --model "$out/pre/detector.h5" --data "$out/sim" --images "$out/img2" 2>/dev/null; then
    echo "accepted --images without --kitti"; exit 1
  fi
  # A KITTI raw drive's tracklets as more training samples.
  raw="$kitti/../../kitti_raw/2011_09_26/2011_09_26_drive_0001_sync"
  if [ -d "$raw" ]; then
    run train detector --out "$out/raw" --kitti "$kitti" --kitti-frames 2 --kitti-raw "$raw" --kitti-raw-stride 25 \
      --epochs 1 --steps 2 --quiet > "$out/raw.log" 2>&1 || { cat "$out/raw.log"; exit 1; }
    grep -q "KITTI raw .*: 2 scans" "$out/raw.log" || { echo "no raw drive samples"; cat "$out/raw.log"; exit 1; }
    # Each training scan is converted three times by default, once with --kitti-ring-phases 1.
    grep -q "KITTI .*: 2 frames (HDL-32E rings, 3 ring phases)" "$out/raw.log" || { echo "no ring phases"; cat "$out/raw.log"; exit 1; }
    run train detector --out "$out/rp1" --kitti "$kitti" --kitti-frames 2 --kitti-ring-phases 1 --epochs 1 --steps 2 \
      --quiet > "$out/rp1.log" 2>&1 || { cat "$out/rp1.log"; exit 1; }
    grep -q "KITTI .*: 2 frames (HDL-32E rings) ->" "$out/rp1.log" || { echo "--kitti-ring-phases 1 ignored"; cat "$out/rp1.log"; exit 1; }
    if run train detector --out "$out/rp0" --kitti "$kitti" --kitti-ring-phases 0 --quiet 2>/dev/null; then
      echo "accepted --kitti-ring-phases 0"; exit 1
    fi
    # Scoring on a raw drive's scans, labelled by its tracklets; the interval over blocks of scans.
    run eval detector --model "$out/pre/detector.h5" --kitti-raw "$raw" --kitti-raw-stride 10 --json "$out/raw.json" \
      > "$out/raw_eval.txt" || { cat "$out/raw_eval.txt"; exit 1; }
    grep -q "KITTI raw .*(5 scans, 1 in 10" "$out/raw_eval.txt" || { echo "raw drive not scored"; cat "$out/raw_eval.txt"; exit 1; }
    grep -q "intervals over blocks of 10 scans" "$out/raw_eval.txt" || { echo "no interval over blocks"; cat "$out/raw_eval.txt"; exit 1; }
    grep -q '"frame_bootstrap"' "$out/raw.json" || { echo "raw.json lacks the bootstrap interval"; exit 1; }
    if run eval detector --model "$out/pre/detector.h5" --kitti-raw "$raw" --kitti "$kitti" 2>/dev/null; then
      echo "accepted --kitti-raw with --kitti"; exit 1
    fi
    if run eval detector --model "$out/pre/detector.h5" --kitti-raw "$out" > "$out/err.txt" 2>&1; then
      echo "scored a folder that is no drive"; exit 1
    fi
    grep -q "$(basename "$out")" "$out/err.txt" || { echo "eval error does not name the drive"; cat "$out/err.txt"; exit 1; }
    if run train detector --out "$out/raw2" --kitti "$kitti" --kitti-raw "$out" --quiet > "$out/err.txt" 2>&1; then
      echo "accepted a folder that is no drive"; exit 1
    fi
    grep -q "$(basename "$out")" "$out/err.txt" || { echo "error does not name the drive"; cat "$out/err.txt"; exit 1; }
  fi
fi
if run train detector --out "$out/raw3" --kitti-raw "$out" --quiet 2>/dev/null; then echo "accepted --kitti-raw without --kitti"; exit 1; fi

# Bad input: no source, two sources, a weight file that is not one, a day that does not exist.
if run eval detector --model "$out/ft/detector.h5" 2>/dev/null; then echo "accepted no --kitti/--data"; exit 1; fi
if run eval detector --model "$out/ft/detector.h5" --data "$out/sim" --kitti "$out/sim" 2>/dev/null; then
  echo "accepted --kitti with --data"; exit 1
fi
echo "not hdf5" > "$out/bad.h5"
if run eval detector --model "$out/bad.h5" --data "$out/sim" > "$out/err.txt" 2>&1; then echo "accepted a bad model"; exit 1; fi
grep -q "bad.h5" "$out/err.txt" || { echo "error does not name the model file"; cat "$out/err.txt"; exit 1; }
if run train detector --out "$out/x" --data "$out/sim" --init "$out/bad.h5" --quiet > "$out/err.txt" 2>&1; then
  echo "accepted a bad --init"; exit 1
fi
grep -q "bad.h5" "$out/err.txt" || { echo "error does not name the --init file"; cat "$out/err.txt"; exit 1; }
if run train detector --out "$out/x" --data "$out/sim" --days 07 --quiet 2>/dev/null; then echo "accepted day 07"; exit 1; fi
echo "cli smoke eval detector: ok"
