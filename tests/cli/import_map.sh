#!/usr/bin/env bash
# roctomap import kitti-raw, then groundtruth, infer and eval on the imported
# days: the real KITTI drive imported twice (days 01 and 02, one world frame),
# a few scans each, tiny detector weights.
#   import_map.sh ROCTOMAP_BINARY KITTI_RAW_DRIVE_DIR
set -euo pipefail
bin="$1"
drive="$2"
if [ ! -d "$drive" ]; then echo "no KITTI raw drive at $drive: skipped"; exit 77; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export OMP_WAIT_POLICY=PASSIVE

"$bin" --threads 2 import kitti-raw "$drive" --out "$work/data" --day 01 --max-scans 3
"$bin" --threads 2 import kitti-raw "$drive" --out "$work/data" --day 02 --max-scans 3 --quiet
test -s "$work/data/world_frame.yaml"
cmp "$work/data/sequences/01/poses.txt" "$work/data/sequences/02/poses.txt"
test "$(ls "$work/data/sequences/01/labels" | wc -l)" = 3

"$bin" --threads 2 groundtruth --data "$work/data" --day 01 --out "$work/gt01.ply" | tee "$work/gt.log"
grep -Eq "car [1-9]" "$work/gt.log" || { echo "the imported day's ground truth has no car cell"; exit 1; }
"$bin" --threads 1 train detector --out "$work/det" --epochs 1 --per-class 4 --max-points 32 --quiet >/dev/null
"$bin" --threads 2 infer --data "$work/data" --days 01-02 --detector "$work/det/detector.h5" --fusion-type bayes \
  --max-range 30 --out "$work/out" --quiet --no-exports
test -s "$work/out/days/02/cells.ply"
"$bin" --threads 2 eval --pred "$work/out" --data "$work/data" --json "$work/scores.json" | tee "$work/eval.log"
test -s "$work/scores.json"
echo "import, groundtruth, infer, eval on imported days: ok"
