#!/usr/bin/env bash
# The bad-input table of docs/bad-input.md, row by row, through the command
# line: each bad input must end the command with a non-zero exit, a message
# that names the file and the problem, and no partial output file.
#   bad_input.sh ROCTOMAP_BINARY [MAKE_TEST_BAG]   (with make_test_bag: the bag rows too)
set -uo pipefail
bin="$1"
make_bag="${2:-}"
py=/usr/bin/python3
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fails=0
export OMP_WAIT_POLICY=PASSIVE

# A tiny dataset and tiny trained networks to break.
"$bin" --threads 1 simulate --out "$work/good" --days 2 --scans-per-day 2 --azimuth-steps 128 --bev-days none >/dev/null 2>&1 \
  || { echo "setup: simulate failed"; exit 1; }
"$bin" --threads 1 train detector --out "$work/det" --epochs 1 --per-class 4 --max-points 32 --quiet >/dev/null 2>&1 \
  || { echo "setup: train detector failed"; exit 1; }
det="$work/det/detector.h5"

# row NAME EXPECTED_TEXT -- COMMAND...: the command must fail, print EXPECTED_TEXT
# (an extended regex naming the file and/or problem) and leave no temp file in $work.
row() {
  local name="$1" want="$2"
  shift 3
  local log="$work/log.txt"
  "$@" >"$log" 2>&1
  local rc=$?
  if [ $rc -eq 0 ]; then
    echo "FAIL  $name: exit 0"; fails=$((fails + 1)); return
  fi
  if ! grep -Eq "$want" "$log"; then
    echo "FAIL  $name: message does not match /$want/:"; tail -3 "$log"; fails=$((fails + 1)); return
  fi
  if find "$work" -name '.*.tmp.*' | grep -q .; then
    echo "FAIL  $name: left a temp file: $(find "$work" -name '.*.tmp.*')"; fails=$((fails + 1)); return
  fi
  echo "ok    $name (exit $rc): $(grep -Eo "$want" "$log" | head -1)"
}

# A fresh copy of the good dataset for one row.
fresh() { rm -rf "$work/d"; cp -r "$work/good" "$work/d"; rm -rf "$work/out"; }
infer() { "$bin" --threads 1 infer --data "$work/d" --days all --detector "${weights:-$det}" --fusion-type bayes --out "$work/out" --quiet "$@"; }
bin0="$work/d/sequences/01/velodyne/000000.bin"

fresh
row "unknown state precision" "state-precision.*fp8 not in" -- infer --state-precision fp8

fresh; truncate -s -5 "$bin0"
row "truncated .bin (size not a multiple of 16)" "000000\.bin.*multiple of 16" -- infer
fresh; $py -c "import numpy as n,sys; a=n.fromfile(sys.argv[1],n.float32); a[5]=n.nan; a.tofile(sys.argv[1])" "$bin0"
row "NaN coordinate" "000000\.bin.*(NaN|not finite)" -- infer
fresh; $py -c "import numpy as n,sys; a=n.fromfile(sys.argv[1],n.float32); a[0]=n.inf; a.tofile(sys.argv[1])" "$bin0"
row "infinite coordinate" "000000\.bin.*(inf|not finite)" -- infer
fresh; truncate -s -8 "$work/d/sequences/01/labels/000000.label"
row "label count not equal to point count" "000000\.label" -- infer
fresh; sed -i '$d' "$work/d/sequences/01/poses.txt"
row "pose count not equal to scan count" "poses\.txt.*(scan|pose)" -- infer
fresh; sed -i 's/^Tr: .*/Tr: 1 0 0 x 0 1/' "$work/d/sequences/01/calib.txt"
row "malformed calib line" "calib\.txt.*Tr" -- infer
fresh
row "missing sequence folder" "day 7" -- "$bin" infer --data "$work/d" --days 07 --detector "$det" --fusion-type bayes --out "$work/out"

# KITTI object frames with a malformed label_2 line.
mkdir -p "$work/k/velodyne" "$work/k/label_2" "$work/k/calib"
cp "$work/good/sequences/01/velodyne/000000.bin" "$work/k/velodyne/000000.bin"
printf 'P0: 1 0 0 0 0 1 0 0 0 0 1 0\nP1: 1 0 0 0 0 1 0 0 0 0 1 0\nP2: 700 0 600 0 0 700 180 0 0 0 1 0\nP3: 1 0 0 0 0 1 0 0 0 0 1 0\nR0_rect: 1 0 0 0 1 0 0 0 1\nTr_velo_to_cam: 0 -1 0 0 0 0 -1 0 1 0 0 0\nTr_imu_to_velo: 1 0 0 0 0 1 0 0 0 0 1 0\n' > "$work/k/calib/000000.txt"
echo "Car 0.00 0 -1.58 587.01 173.33 614.12 200.12 1.65 1.67 3.64 -0.65 1.71" > "$work/k/label_2/000000.txt"
row "malformed label_2 line" "000000\.txt.*line 1" -- "$bin" eval detector --model "$det" --kitti "$work/k"
echo "Car 0.00 0 -1.58 587.01 173.33 614.12 200.12 1.65 1.67 3.64 -0.65 1.71 46.70 -1.59" > "$work/k/label_2/000000.txt"
sed -i 's/^R0_rect: .*/R0_rect: 1 0 0 0 1/' "$work/k/calib/000000.txt"
row "malformed KITTI calib line" "000000\.txt.*R0_rect" -- "$bin" eval detector --model "$det" --kitti "$work/k"
sed -i 's/^R0_rect: .*/R0_rect: 1 0 0 0 1 0 0 0 1/' "$work/k/calib/000000.txt"
echo "Car 0.00 0 -1.58 587.01 173.33 614.12 200.12 1.65 nan 3.64 -0.65 1.71 46.70 -1.59" > "$work/k/label_2/000000.txt"
row "KITTI box with a NaN size" "000000\.txt.*line 1.*field 10" -- "$bin" eval detector --model "$det" --kitti "$work/k"
echo "Bus 0.00 0 -1.58 587.01 173.33 614.12 200.12 1.65 1.67 3.64 -0.65 1.71 46.70 -1.59" > "$work/k/label_2/000000.txt"
row "KITTI unknown class name" "000000\.txt.*line 1.*Bus" -- "$bin" train detector --kitti "$work/k" --out "$work/kt" --epochs 1 --quiet
echo "Car 0.00 0 -1.58 587.01 173.33 614.12 200.12 1.65 1.67 3.64 -0.65 1.71 46.70 -1.59" > "$work/k/label_2/000000.txt"
cp "$work/k/label_2/000000.txt" "$work/k/label_2/000005.txt"
row "KITTI labels for a frame without a scan" "label_2/000005\.txt.*no scan" -- "$bin" eval detector --model "$det" --kitti "$work/k"
rm "$work/k/label_2/000005.txt"; cp "$work/k/velodyne/000000.bin" "$work/k/velodyne/000002.bin"; cp "$work/k/calib/000000.txt" "$work/k/calib/000002.txt"
row "KITTI scan without a label file" "label_2/000002\.txt.*no label file" -- "$bin" train detector --kitti "$work/k" --out "$work/kt" --epochs 1 --quiet
mv "$work/k/label_2" "$work/k/labels_elsewhere"
row "KITTI scans but no label folder" "label_2.*label folder not found" -- "$bin" eval detector --model "$det" --kitti "$work/k"

# Weight files: a missing dataset, a wrong shape, another format version, another architecture.
h5edit() {  # h5edit SRC DST PYTHON-STATEMENTS-ON-f
  cp "$1" "$2"
  $py -c "import h5py,numpy as np,sys
f=h5py.File(sys.argv[1],'r+')
$3
f.close()" "$2"
}
fresh
h5edit "$det" "$work/w_missing.h5" "del f['params/classifier/weight']"
row "weight file: missing dataset" "w_missing\.h5.*classifier/weight" -- env weights="$work/w_missing.h5" bash -c "$(declare -f infer); bin='$bin' work='$work' det='$det' infer"
h5edit "$det" "$work/w_shape.h5" "del f['params/classifier/bias']; f['params/classifier/bias']=np.zeros(5,np.float32)"
row "weight file: wrong shape" "w_shape\.h5.*classifier/bias" -- env weights="$work/w_shape.h5" bash -c "$(declare -f infer); bin='$bin' work='$work' det='$det' infer"
h5edit "$det" "$work/w_version.h5" "f.attrs['format_version']=np.int32(99)"
row "weight file: wrong format version" "w_version\.h5.*(version|99)" -- env weights="$work/w_version.h5" bash -c "$(declare -f infer); bin='$bin' work='$work' det='$det' infer"
h5edit "$det" "$work/w_arch.h5" "f.attrs['architecture']='pointnet/3-64-1024/1024-256/4'"
row "weight file: different architecture" "w_arch\.h5.*architecture" -- env weights="$work/w_arch.h5" bash -c "$(declare -f infer); bin='$bin' work='$work' det='$det' infer"

# Map files: truncated, and not a map.
fresh
infer >/dev/null 2>&1 || { echo "setup: infer on good data failed"; exit 1; }
cp "$work/out/map.h5" "$work/map_trunc.h5"; truncate -s $(( $(stat -c %s "$work/map_trunc.h5") / 2 )) "$work/map_trunc.h5"
rm -rf "$work/out"
row "truncated map file" "map_trunc\.h5" -- infer --load-map "$work/map_trunc.h5"
row "foreign map file (a weight file)" "detector\.h5.*(map|format)" -- infer --load-map "$det"

# Odometry: a day that already has poses (not replaced unasked), and a map with nothing to align to.
fresh
row "odometry: the day already has poses.txt" "01/poses\.txt exists; --force" -- "$bin" --threads 1 odometry --data "$work/d" --day 01
rm "$work/d/sequences/01/poses.txt"
row "odometry: --map without a registration map" "detector\.h5: the map holds no registration map" -- "$bin" --threads 1 odometry --data "$work/d" --day 01 --map "$det"

# The map page (roctomap view): missing input, a folder that is not an infer
# output, a file that is not a map, a truncated map, a truncated day map.
view() { "$bin" view "$@" --out "$work/page.html"; }
row "view: missing input" "nothing\.h5: no such file or folder" -- view "$work/nothing.h5"
row "view: not an infer output folder" "good: not an output folder of roctomap infer" -- view "$work/good"
row "view: not a map (a weight file)" "detector\.h5.*not a semantic map" -- view "$det"
row "view: truncated map file" "map_trunc\.h5" -- view "$work/map_trunc.h5"
fresh
infer >/dev/null 2>&1 || { echo "setup: infer on good data failed"; exit 1; }
truncate -s -7 "$work/out/days/01/cells.ply"
row "view: truncated day map" "days/01/cells\.ply" -- view "$work/out"
[ -e "$work/page.html" ] && { echo "FAIL  view: a page was written for bad input"; fails=$((fails + 1)); }

# Output folders: unwritable (under a regular file), and a full disk (a file
# size limit: writes fail with EFBIG as on a full disk).
fresh
row "unwritable output folder" "out/x|Not a directory|cannot create" -- "$bin" --threads 1 infer --data "$work/d" --days all --detector "$det" --fusion-type bayes --out "$work/good/summary.json/x" --quiet
fresh
row "full disk (file size limit)" "map\.h5|cells\.ply|timing\.csv|write|File too large|space" -- bash -c 'trap "" XFSZ; ulimit -f 16; "$0" --threads 1 infer --data "$1" --days all --detector "$2" --fusion-type bayes --out "$3" --quiet' "$bin" "$work/d" "$det" "$work/out"

# Accepted inputs that could crash a careless reader: an empty scan and a one-point scan.
fresh; : > "$bin0"; : > "$work/d/sequences/01/labels/000000.label"
if infer >/dev/null 2>&1; then echo "ok    empty scan: mapped (no observations)"; else echo "FAIL  empty scan was refused"; fails=$((fails + 1)); fi
fresh; $py -c "import numpy as n,sys; n.array([3,1,0.5,0],n.float32).tofile(sys.argv[1]); n.array([10],n.uint32).tofile(sys.argv[2])" "$bin0" "$work/d/sequences/01/labels/000000.label"
if infer >/dev/null 2>&1; then echo "ok    one-point scan: mapped"; else echo "FAIL  one-point scan was refused"; fails=$((fails + 1)); fi

# roctomap import: bad recordings name the file (and topic or line) and leave
# no day (nor its hidden temp folder) behind.
raw="$(cd "$(dirname "$0")/../../.." && pwd)/shared/data/kitti_raw/2011_09_26"
drive=2011_09_26_drive_0001_sync
noday() {  # the row's day must not exist
  if [ -e "$work/imp/sequences/01" ]; then echo "FAIL  $1: left a partial day"; fails=$((fails + 1)); fi
}
import_raw() { "$bin" --threads 1 import kitti-raw "$work/raw/$drive" --out "$work/imp" --day 01 --quiet; }
fresh_raw() {  # a copy of the drive with 2 scans
  rm -rf "$work/raw" "$work/imp"; mkdir -p "$work/raw/$drive/velodyne_points/data"
  cp "$raw"/calib_*.txt "$work/raw/"; cp -r "$raw/$drive/oxts" "$raw/$drive/tracklet_labels.xml" "$work/raw/$drive/"
  cp "$raw/$drive/velodyne_points/timestamps.txt" "$work/raw/$drive/velodyne_points/"
  cp "$raw/$drive/velodyne_points/data/000000000"[01].bin "$work/raw/$drive/velodyne_points/data/"
}
if [ -d "$raw/$drive" ]; then
  fresh_raw; rm -rf "$work/raw/$drive/oxts"
  row "import kitti-raw: oxts missing" "oxts/data: oxts folder does not exist" -- import_raw; noday "oxts missing"
  fresh_raw; echo "49.0 8.4 116.4" > "$work/raw/$drive/oxts/data/0000000001.txt"
  row "import kitti-raw: short oxts record" "0000000001\.txt: expected 30 values, got 3" -- import_raw; noday "short oxts"
  fresh_raw; rm "$work/raw/$drive/oxts/data/00000000"{5,6,7,8,9}?.txt "$work/raw/$drive/oxts/data/00000001"??.txt
  row "import kitti-raw: tracklets for frames that do not exist" "tracklet_labels\.xml: tracklet [0-9]+ .*the drive has only 50 frames" -- import_raw; noday "tracklets"
  fresh_raw; sed -i '1{h;d};2{G}' "$work/raw/$drive/velodyne_points/timestamps.txt"
  row "import kitti-raw: times going backwards" "timestamps\.txt: line 2: time goes backwards" -- import_raw; noday "times backwards"
  fresh_raw; import_raw >/dev/null 2>&1
  row "import: day already exists" "sequences/01: day already exists" -- import_raw
else
  echo "skip  import kitti-raw rows: no KITTI raw drive at $raw"
fi

# import folder: times going backwards, and a times file that does not match the scans.
rm -rf "$work/imp" "$work/scans"; mkdir -p "$work/scans"
cp "$work/good/sequences/01/velodyne/"*.bin "$work/scans/"
printf '1.0\n0.5\n' > "$work/times.txt"
row "import folder: times going backwards" "times\.txt: line 2: time goes backwards" -- "$bin" import folder "$work/scans" --times "$work/times.txt" --out "$work/imp" --day 01
printf '1.0\n' > "$work/times.txt"
row "import folder: fewer times than scans" "times\.txt: has 1 times for 2 scans" -- "$bin" import folder "$work/scans" --times "$work/times.txt" --out "$work/imp" --day 01
noday "import folder"

# import bag (bags written with the rosbag API by make_test_bag).
if [ -n "$make_bag" ] && [ -d "$raw/$drive" ]; then
  import_bag() { "$bin" --threads 1 import bag "$work/rec.bag" --out "$work/imp" --day 01 --quiet "$@"; }
  rm -rf "$work/imp"; "$make_bag" "$work/rec.bag" "$raw" "$drive" 2
  row "import bag: topic not in the bag" "rec\.bag: topic /points is not in the bag \(topics: /odom" -- import_bag --cloud-topic /points
  row "import bag: odometry topic of another type" "rec\.bag: topic /tf_static has type tf2_msgs/TFMessage, not nav_msgs/Odometry" -- import_bag --cloud-topic /velodyne_points --odom-topic /tf_static
  "$make_bag" "$work/rec.bag" "$raw" "$drive" 2 no-z
  row "import bag: cloud without x, y, z" "rec\.bag: topic /velodyne_points, message 1: point cloud has no x, y, z fields" -- import_bag --cloud-topic /velodyne_points
  "$make_bag" "$work/rec.bag" "$raw" "$drive" 2 empty
  row "import bag: empty cloud" "rec\.bag: topic /velodyne_points, message 1: empty cloud" -- import_bag --cloud-topic /velodyne_points --odom-topic /odom
  "$make_bag" "$work/rec.bag" "$raw" "$drive" 2 backwards
  row "import bag: times going backwards" "rec\.bag: topic /velodyne_points, message 1: stamp .* times go backwards" -- import_bag --cloud-topic /velodyne_points
  noday "import bag"
else
  echo "skip  import bag rows: no make_test_bag (built with the ROS libraries) or no KITTI raw drive"
fi

[ $fails -eq 0 ] && echo "bad input: all rows ok" || echo "bad input: $fails row(s) failed"
exit $fails
