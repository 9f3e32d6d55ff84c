#!/usr/bin/env bash
# roctomap import kitti-raw, then groundtruth, infer and eval on the imported
# days: the real KITTI drive imported twice (days 01 and 02, one world frame),
# a few scans each, tiny detector weights.
# With make_test_bag (built with the ROS libraries), also a bag of the drive
# imported with the lidar's mounting from /tf_static and given on the command
# line: the same poses.
#   import_map.sh ROCTOMAP_BINARY KITTI_RAW_DRIVE_DIR [MAKE_TEST_BAG]
set -euo pipefail
bin="$1"
drive="$2"
make_bag="${3:-}"
if [ ! -d "$drive" ]; then echo "no KITTI raw drive at $drive: skipped"; exit 77; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export OMP_WAIT_POLICY=PASSIVE

"$bin" --threads 2 import kitti-raw "$drive" --out "$work/data" --day 01 --max-scans 2
"$bin" --threads 2 import kitti-raw "$drive" --out "$work/data" --day 02 --max-scans 2 --quiet
test -s "$work/data/world_frame.yaml"
cmp "$work/data/sequences/01/poses.txt" "$work/data/sequences/02/poses.txt"
test "$(ls "$work/data/sequences/01/labels" | wc -l)" = 2

"$bin" --threads 2 groundtruth --data "$work/data" --day 01 --out "$work/gt01.ply" | tee "$work/gt.log"
grep -Eq "car [1-9]" "$work/gt.log" || { echo "the imported day's ground truth has no car cell"; exit 1; }
"$bin" --threads 1 train detector --out "$work/det" --epochs 1 --per-class 4 --max-points 32 --quiet >/dev/null
"$bin" --threads 2 infer --data "$work/data" --days 01-02 --detector "$work/det/detector.h5" --fusion-type bayes \
  --max-range 30 --out "$work/out" --quiet --no-exports
test -s "$work/out/days/02/cells.ply"
"$bin" --threads 2 eval --pred "$work/out" --data "$work/data" --json "$work/scores.json" | tee "$work/eval.log"
test -s "$work/scores.json"

if [ -n "$make_bag" ]; then
  "$make_bag" "$work/rec.bag" "$(dirname "$drive")" "$(basename "$drive")" 3
  "$bin" import bag "$work/rec.bag" --cloud-topic /velodyne_points --odom-topic /odom --out "$work/bags" --day 01 --quiet
  # The mounting base_link -> velodyne (the IMU -> lidar calibration inverted) as x y z yaw pitch roll.
  mount=$(/usr/bin/python3 - "$(dirname "$drive")/calib_imu_to_velo.txt" <<'PY'
import sys, numpy as np
c = {l.split(':')[0]: l.split(':')[1] for l in open(sys.argv[1]) if ':' in l}
R = np.array(c['R'].split(), float).reshape(3, 3); t = np.array(c['T'].split(), float)
u, _, vt = np.linalg.svd(R); R = u @ vt
Ri, ti = R.T, -R.T @ t
print(*ti, np.arctan2(Ri[1, 0], Ri[0, 0]), -np.arcsin(Ri[2, 0]), np.arctan2(Ri[2, 1], Ri[2, 2]))
PY
)
  # shellcheck disable=SC2086
  "$bin" import bag "$work/rec.bag" --cloud-topic /velodyne_points --odom-topic /odom --lidar-mount $mount \
    --out "$work/bags" --day 02 --quiet
  /usr/bin/python3 -c "import numpy as n,sys; a,b=(n.loadtxt(f) for f in sys.argv[1:]); d=abs(a-b).max(); print('bag poses, mounting from tf_static vs --lidar-mount: max difference', d); sys.exit(int(d > 1e-6))" \
    "$work/bags/sequences/01/poses.txt" "$work/bags/sequences/02/poses.txt"
  test ! -e "$work/bags/world_frame.yaml"
fi
echo "import, groundtruth, infer, eval on imported days: ok"
