"""The dataset readers against the files read directly with numpy.

References: the raw bytes of velodyne/*.bin (float32 x, y, z, intensity)
and labels/*.label (uint32: semantic id | instance id << 16), poses.txt and
times.txt parsed with numpy, the KITTI object label files' lines; and
errors naming the file for a damaged or missing one.
"""
import os
import shutil

import numpy as np
import pytest

SHARED = os.environ.get("ROCTOMAP_SHARED_DATA_DIR", "")
KITTI = os.path.join(SHARED, "kitti_object", "training")


def test_semantickitti_day_against_the_files(rm, tiny):
    assert rm.list_sequences(tiny["data"]) == tiny["days"]
    seq = rm.SemanticKittiSequence(tiny["data"], "01")
    d = os.path.join(tiny["data"], "sequences", "01")
    assert len(seq) == 3 and seq.has_labels and seq.dir.endswith("01")
    times = np.loadtxt(os.path.join(d, "times.txt"), ndmin=1)
    assert np.array_equal(seq.times, times) and seq.time(1) == times[1]
    # Lidar poses: Tr^-1 * P * Tr (Tr of calib.txt), KITTI odometry's convention.
    P = np.loadtxt(os.path.join(d, "poses.txt"), ndmin=2).reshape(-1, 3, 4)
    P = np.concatenate([P, np.tile([[[0, 0, 0, 1.0]]], (len(P), 1, 1))], axis=1)
    Tr = seq.lidar_to_camera
    ref = np.linalg.inv(Tr) @ P @ Tr
    assert seq.poses.shape == (3, 4, 4) and np.allclose(seq.poses, ref, atol=1e-9)
    assert np.array_equal(seq.pose(2), seq.poses[2]) and np.array_equal(seq.pose(-1), seq.poses[2])
    for i in range(len(seq)):
        scan = seq[i]
        raw = np.fromfile(os.path.join(d, "velodyne", f"{i:06d}.bin"), np.float32).reshape(-1, 4)
        assert np.array_equal(scan.points.view(np.uint32), raw.view(np.uint32))
        assert np.array_equal(scan.xyz, raw[:, :3]) and np.array_equal(scan.intensity, raw[:, 3])
        lab = np.fromfile(os.path.join(d, "labels", f"{i:06d}.label"), np.uint32)
        assert np.array_equal(scan.semantic, (lab & 0xFFFF).astype(np.uint16))
        assert np.array_equal(scan.instance, lab >> 16)
        assert scan.labels.dtype == np.int32 and set(np.unique(scan.labels)) <= {-1, 0, 1, 2, 3}
        assert scan.time == seq.time(i) and scan.index == i
        assert np.array_equal(rm.read_velodyne_bin(os.path.join(d, "velodyne", f"{i:06d}.bin")).points, raw)
    with pytest.raises(IndexError):
        seq[3]


def test_a_scan_from_numpy(rm):
    pts = np.arange(24, dtype=np.float32).reshape(6, 4)
    s = rm.Scan(pts, time=2.5, index=7)
    assert len(s) == 6 and s.time == 2.5 and s.index == 7
    assert np.array_equal(s.points, pts) and s.labels is None
    s3 = rm.Scan(pts[:, :3])
    assert s3.intensity is None and np.array_equal(s3.points[:, 3], np.zeros(6, np.float32))
    with pytest.raises(rm.InvalidArgument, match=r"got shape \(6, 2\)"):
        rm.Scan(pts[:, :2])


def test_damaged_days_raise_data_error(rm, tiny, tmp_path):
    root = tmp_path / "data"
    shutil.copytree(tiny["data"], root)
    with pytest.raises(rm.DataError, match="sequences"):
        rm.list_sequences(str(tmp_path / "nowhere"))
    poses = root / "sequences" / "01" / "poses.txt"
    poses.write_text(poses.read_text().splitlines()[0] + "\n")  # one pose for three scans
    with pytest.raises(rm.DataError) as e:
        rm.SemanticKittiSequence(str(root), "01")
    assert str(poses) in str(e.value)
    label = root / "sequences" / "02" / "labels" / "000001.label"
    label.write_bytes(label.read_bytes()[:-4])  # one label short
    seq = rm.SemanticKittiSequence(str(root), "02")
    with pytest.raises(rm.DataError) as e:
        seq[1]
    assert str(label) in str(e.value)


@pytest.mark.skipif(not os.path.isdir(KITTI), reason="the shared KITTI samples are absent")
def test_kitti_object_frame(rm):
    frames = rm.list_kitti_object_frames(KITTI)
    assert frames[0] == 0 and len(frames) == 30
    assert rm.list_labelled_kitti_frames(KITTI) == frames
    f = rm.read_kitti_object_frame(KITTI, 0)
    raw = np.fromfile(os.path.join(KITTI, "velodyne", "000000.bin"), np.float32).reshape(-1, 4)
    assert np.array_equal(f.scan.points, raw)
    lines = [l.split() for l in open(os.path.join(KITTI, "label_2", "000000.txt")) if l.strip()]
    assert [l["type"] for l in f.labels] == [l[0] for l in lines]
    assert f.boxes.shape == (len(lines), 7) and f.box_class.shape == (len(lines),)
    for label, box, line in zip(f.labels, f.boxes, lines):
        h, w, l = map(float, line[8:11])
        assert label["dimensions"] == (h, w, l)
        if label["type"] != "DontCare":
            assert np.allclose(box[3:6], [l, w, h])
    assert set(f.calib) == {"velo_to_cam", "R0_rect", "P2"} and f.calib["P2"].shape == (3, 4)
    labels = f.point_labels()
    assert labels.shape == (len(raw),) and set(np.unique(labels)) <= {-1, 0, 1, 2, 3}
    if np.any(f.box_class == 1):
        assert np.any(labels == 1)
    with pytest.raises(rm.DataError, match="999999"):
        rm.read_kitti_object_frame(KITTI, 999999)
