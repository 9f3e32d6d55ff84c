"""Detector.detect on simulated scans, against PyTorch; bad input raises clear errors.

Reference: tools/load_bundle.py's PyTorch PointNet on the bundle of the
same weights, fed each cluster's network points (every point, or 64 at an
even stride) with x, y centred on their mean and z measured from the
cluster's ground level (the bundle's detector.z_from_ground; centred too
without it); probabilities and features must agree
to a relative error of 1e-4. Errors must carry the command line's message.
"""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAX_POINTS = 64  # DetectorConfig::max_points_per_cluster


@pytest.fixture(scope="module")
def day(rm, tiny):
    return rm.SemanticKittiSequence(tiny["data"], "01")


def test_detect_shapes_views_and_consistency(rm, tiny, day):
    det = rm.Detector(tiny["detector"])
    assert det.architecture.startswith("pointnet")
    scan = day[0]
    d = det.detect(scan)
    n, s = len(scan), d.num_clusters
    assert s > 0 and d.cluster_of.shape == (n,) and d.cluster_of.dtype == np.int32
    assert d.probs.shape == (s, 4) and d.features.shape == (s, 256) and d.probs.dtype == np.float32
    assert np.allclose(d.probs.sum(axis=1), 1.0, atol=1e-5)
    assert np.isclose(d.background_probs.sum(), 1.0, atol=1e-5) and np.isclose(d.background_probs[0], 0.97)
    assert d.ground.shape == (n,) and d.ground.dtype == np.bool_
    assert len(d.clusters) == s and d.centroids.shape == (s, 3) and d.boxes.shape == (s, 6)
    # Each point's cluster is the cluster that lists it; ground points are in none.
    expect = np.full(n, -1, np.int32)
    for k, idx in enumerate(d.clusters):
        assert np.all(np.diff(idx) > 0)
        expect[idx] = k
        assert np.allclose(d.centroids[k], scan.xyz[idx].mean(axis=0), atol=1e-3)
    assert np.array_equal(d.cluster_of, expect)
    assert not np.any(d.ground & (d.cluster_of >= 0))
    # Views, not copies: the arrays point into the detection's (and the scan's) memory.
    probs, xyz = d.probs, scan.xyz
    assert np.shares_memory(probs, d.probs) and np.shares_memory(d.cluster_of, d.cluster_of)
    assert np.shares_memory(xyz, scan.xyz) and not np.shares_memory(xyz, scan.points)
    # The same detection from the (N, 4) array of the same points.
    d2 = det.detect(scan.points)
    assert np.array_equal(d2.cluster_of, d.cluster_of)
    assert np.array_equal(d2.probs.view(np.uint32), d.probs.view(np.uint32))
    assert np.array_equal(d2.features.view(np.uint32), d.features.view(np.uint32))


def test_detect_against_pytorch(rm, tiny, day):
    torch = pytest.importorskip("torch")
    pytest.importorskip("h5py")
    spec = importlib.util.spec_from_file_location("load_bundle", os.path.join(ROOT, "tools", "load_bundle.py"))
    lb = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lb)
    bundle = lb.load_bundle(tiny["bundle"])
    model = bundle.detector.double()
    det = rm.load_bundle(tiny["bundle"])["detector"]
    for i in range(len(day)):
        scan = day[i]
        d = det.detect(scan)
        points, segment = [], []
        for k, idx in enumerate(d.clusters):
            if len(idx) > MAX_POINTS:
                idx = idx[(np.arange(MAX_POINTS) * len(idx)) // MAX_POINTS]
            p = scan.xyz[idx]
            mean = p.astype(np.float64).mean(axis=0).astype(np.float32)
            if bundle.config["detector"]["z_from_ground"]:
                mean[2] = d.ground_levels[k]
            points.append(p - mean)
            segment.append(np.full(len(idx), k))
        with torch.no_grad():
            features, probs = lb.detector_infer(model, np.concatenate(points), np.concatenate(segment), d.num_clusters)
        for ours, ref, what in [(d.probs, probs, "probs"), (d.features, features, "features")]:
            ref = ref.numpy()
            err = np.max(np.abs(ours - ref)) / max(np.max(np.abs(ref)), 1e-6)
            assert err <= 1e-4, f"scan {i}: {what} differ from PyTorch by {err:.2e}"


def test_bad_scan_shapes(rm, tiny):
    det = rm.Detector(tiny["detector"])
    for bad in [np.zeros((10, 5), np.float32), np.zeros(12, np.float32), np.zeros((2, 3, 4), np.float32)]:
        with pytest.raises(rm.InvalidArgument, match=r"expected an \(N, 4\) float32 array") as e:
            det.detect(bad)
        assert isinstance(e.value, ValueError) and isinstance(e.value, rm.Error)
    m = rm.SemanticMap(rm.MapConfig(fusion="bayes"))
    pts = np.random.default_rng(1).normal(size=(100, 4)).astype(np.float32)
    with pytest.raises(rm.InvalidArgument, match="4 x 4"):
        m.integrate(pts, np.eye(3), 0.0, detector=det)
    not_rigid = np.eye(4)
    not_rigid[0, 0] = 2.0
    with pytest.raises(rm.InvalidArgument, match="rotation"):
        m.integrate(pts, not_rigid, 0.0, detector=det)
    with pytest.raises(rm.InvalidArgument, match="detector"):
        m.integrate(pts, np.eye(4), 0.0)
    other = det.detect(pts[:50])
    with pytest.raises(rm.InvalidArgument, match="does not match the scan"):
        m.integrate(pts, np.eye(4), 0.0, detection=other)
    assert len(m) == 0
    m.integrate(pts, np.eye(4), 0.0, detector=det)  # a scan of float64 converts
    with pytest.raises(rm.InvalidArgument, match="needs a fusion LSTM"):
        rm.SemanticMap(rm.MapConfig(fusion="nap"))
    with pytest.raises(rm.InvalidArgument, match="oops"):
        rm.MapConfig(mntd="oops")
    with pytest.raises(rm.InvalidArgument, match="resolution"):
        rm.MapConfig(resolution=-1)
    c = rm.MapConfig(mntd="100f", retention=0)
    c.fusion, c.mntd, c.resolution = "lstm", "30s", 0.2
    assert (c.fusion, c.mntd, c.resolution, c.retention) == ("lstm", "30s", 0.2, 0.0)
    with pytest.raises(rm.InvalidArgument, match="max_range"):
        c.max_range = 0
    assert c.max_range == 60.0


def damaged_copy(src, dst, keep=0.5):
    data = open(src, "rb").read()
    open(dst, "wb").write(data[: int(len(data) * keep)])
    return str(dst)


def cli_error(run_cli, *args):
    r = run_cli(*args, check=False)
    assert r.returncode != 0
    return r.stdout + r.stderr  # spdlog's error line


def test_damaged_files_raise_the_command_lines_message(rm, tiny, run_cli, tmp_path):
    data = tiny["data"]
    # Detector weights, truncated.
    bad = damaged_copy(tiny["detector"], tmp_path / "detector.h5")
    with pytest.raises(rm.WeightsError) as e:
        rm.Detector(bad)
    assert bad in str(e.value) and isinstance(e.value, rm.DataError) and isinstance(e.value, OSError)
    assert str(e.value) in cli_error(run_cli, "infer", "--data", data, "--detector", bad, "--fusion-type", "bayes",
                                     "--out", str(tmp_path / "o1"), "--quiet")
    # Fusion weights where detector weights belong: another architecture.
    with pytest.raises(rm.WeightsError, match="architecture"):
        rm.Detector(tiny["fusion"])
    # A damaged bundle.
    bad = damaged_copy(tiny["bundle"], tmp_path / "bundle.h5")
    with pytest.raises(rm.DataError) as e:
        rm.load_bundle(bad)
    assert bad in str(e.value)
    assert str(e.value) in cli_error(run_cli, "infer", "--data", data, "--model", bad, "--out", str(tmp_path / "o2"),
                                     "--quiet")
    # A damaged saved map.
    out = tmp_path / "map"
    run_cli("infer", "--data", data, "--days", "01", "--detector", tiny["detector"], "--fusion-type", "bayes", "--out",
            str(out), "--quiet", "--no-exports")
    bad = damaged_copy(out / "map.h5", tmp_path / "map.h5", keep=0.7)
    with pytest.raises(rm.DataError) as e:
        rm.SemanticMap.load(bad)
    assert bad in str(e.value)
    assert str(e.value) in cli_error(run_cli, "infer", "--data", data, "--days", "02", "--detector", tiny["detector"],
                                     "--fusion-type", "bayes", "--load-map", bad, "--out", str(tmp_path / "o3"),
                                     "--quiet")
    # A missing file.
    with pytest.raises(rm.Error, match="nothing.h5"):
        rm.FusionLstm(str(tmp_path / "nothing.h5"))
