#!/usr/bin/env python3
"""Copies a KITTI object folder keeping only the lidar points in the left
colour camera's view: x > 0 and P2 * R0_rect * Tr_velo_to_cam inside the
1242 x 375 image with a 5-pixel margin (the usual "velodyne_reduced", how the
camera-view crops in shared/data were made). Labels and calibration are copied
unchanged: KITTI labels only cover that view, so nothing labelled is lost and
the copy is about a sixth of the size.

    tools/kitti_camera_crop.py SRC_TRAINING_DIR DST_TRAINING_DIR
"""
import pathlib
import shutil
import sys

import numpy as np

WIDTH, HEIGHT, MARGIN = 1242, 375, 5


def read_calib(path):
    values = {}
    for line in path.read_text().splitlines():
        if ":" in line:
            key, rest = line.split(":", 1)
            values[key.strip()] = np.array([float(v) for v in rest.split()])
    p2 = values["P2"].reshape(3, 4)
    r0 = np.eye(4)
    r0[:3, :3] = values["R0_rect"].reshape(3, 3)
    tr = np.eye(4)
    tr[:3, :] = values["Tr_velo_to_cam"].reshape(3, 4)
    return p2 @ r0 @ tr


def crop(points, proj):
    xyz1 = np.c_[points[:, :3].astype(np.float64), np.ones(len(points))]
    q = xyz1 @ proj.T
    depth = q[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = q[:, 0] / depth, q[:, 1] / depth
    keep = (points[:, 0] > 0) & (depth > 0)
    keep &= (u >= -MARGIN) & (u < WIDTH + MARGIN) & (v >= -MARGIN) & (v < HEIGHT + MARGIN)
    return points[keep]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, dst = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    for sub in ("velodyne", "label_2", "calib"):
        (dst / sub).mkdir(parents=True, exist_ok=True)
    total_in = total_out = 0
    for scan in sorted((src / "velodyne").glob("*.bin")):
        stem = scan.stem
        points = np.fromfile(scan, dtype=np.float32).reshape(-1, 4)
        kept = crop(points, read_calib(src / "calib" / f"{stem}.txt"))
        kept.tofile(dst / "velodyne" / scan.name)
        shutil.copyfile(src / "label_2" / f"{stem}.txt", dst / "label_2" / f"{stem}.txt")
        shutil.copyfile(src / "calib" / f"{stem}.txt", dst / "calib" / f"{stem}.txt")
        total_in += len(points)
        total_out += len(kept)
        print(f"{stem}: {len(points)} -> {len(kept)} points")
    print(f"kept {total_out} of {total_in} points")


if __name__ == "__main__":
    main()
