"""The module maps simulated days exactly as `roctomap infer` does.

Reference: `roctomap infer` on the same tiny lot with the same weights; its
saved map (OUT/map.h5) holds every cell with its payload. The module's map,
built scan by scan (integrate) or day by day (map_days), must have the same
cells bit for bit: keys, centres, labels, class probabilities, occupancy,
last times and frames, observation counts, and the LSTM states.
"""
import json

import numpy as np
import pytest

CELL_FIELDS = ["key", "centre", "label", "probs", "occupancy", "last_time", "last_frame", "observations"]


def assert_cells_identical(ours, ref, what):
    assert len(ours["label"]) > 0, f"{what}: the map has no cells"
    for f in CELL_FIELDS:
        a, b = ours[f], ref[f]
        assert a.dtype == b.dtype and a.shape == b.shape, f"{what}: {f} {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
        # Bitwise: the same bytes, so -0.0 / 0.0 or a NaN would show too.
        same = np.frombuffer(a.tobytes(), np.uint8) == np.frombuffer(b.tobytes(), np.uint8)
        assert same.all(), f"{what}: {f} differs in {np.count_nonzero(~same)} bytes"


def assert_states_identical(ours_map, ref_map, keys):
    for k in keys:
        a, b = ours_map.cell_state(tuple(int(x) for x in k)), ref_map.cell_state(tuple(int(x) for x in k))
        assert a is not None and b is not None
        for x, y in zip(a, b):
            assert x.shape == y.shape and np.array_equal(x.view(np.uint32), y.view(np.uint32)), f"state of cell {k}"


@pytest.fixture(scope="module")
def infer_nap(tiny, run_cli):
    out = tiny["dir"] / "infer_nap"
    run_cli("infer", "--data", tiny["data"], "--days", "all", "--detector", tiny["detector"], "--fusion",
            tiny["fusion"], "--fusion-type", "nap", "--mntd", "1d", "--out", str(out), "--quiet")
    return out


def map_scan_by_scan(rm, tiny, config, fusion, detector):
    m = rm.SemanticMap(config, fusion)
    previous = float("nan")
    for day in tiny["days"]:
        seq = rm.SemanticKittiSequence(tiny["data"], day)
        offset = rm.day_time_offset(tiny["data"], day, previous)
        previous = offset
        for i in range(len(seq)):
            det = m.integrate(seq[i], seq.pose(i), seq.time(i) + offset, detector=detector)
            assert det.cluster_of.shape == (len(seq[i]),)
    return m


def test_scan_by_scan_equals_infer(rm, tiny, infer_nap):
    fusion = rm.FusionLstm(tiny["fusion"])
    m = map_scan_by_scan(rm, tiny, rm.MapConfig(fusion="nap", mntd="1d"), fusion, rm.Detector(tiny["detector"]))
    ref = rm.SemanticMap.load(str(infer_nap / "map.h5"), fusion)
    assert ref.config.fusion == "nap" and ref.config.mntd == "1d"
    ours, theirs = m.cells(), ref.cells()
    assert_cells_identical(ours, theirs, "integrate vs roctomap infer")
    assert len(m) == len(ref) and m.next_frame == ref.next_frame == 6
    assert_states_identical(m, ref, ours["key"][:: max(1, len(ours["key"]) // 50)])
    # Every day's predicted map: the cells observed that day.
    day2 = rm.day_time_offset(tiny["data"], "02", rm.day_time_offset(tiny["data"], "01"))
    assert 0 < len(m.cells(since=day2)["label"]) < len(ours["label"])
    assert np.all(m.cells(since=day2)["last_time"] >= day2)


def test_map_days_and_bundle_equal_infer(rm, tiny, infer_nap):
    b = rm.load_bundle(tiny["bundle"])
    assert b["class_names"] == ["background", "car", "pedestrian", "cyclist"]
    assert b["class_colours"].shape == (4, 3) and b["class_colours"].dtype == np.uint8
    assert b["map_config"].fusion == "nap" and b["map_config"].resolution == 0.4
    m = rm.SemanticMap(b["map_config"], b["fusion"])
    seen = []
    days = m.map_days(tiny["data"], "all", detector=b["detector"], progress=lambda d, i, n: seen.append((d, i, n)))
    assert [d["name"] for d in days] == tiny["days"] and [d["scans"] for d in days] == [3, 3]
    assert seen == [(d, i, 3) for d in tiny["days"] for i in range(3)]
    ref = rm.SemanticMap.load(str(infer_nap / "map.h5"), b["fusion"])
    assert_cells_identical(m.cells(), ref.cells(), "map_days (bundle) vs roctomap infer")


def test_bayes_continued_map_equals_infer(rm, tiny, run_cli):
    # Day 01 by the command line, day 02 by the module on the loaded map; and the
    # other way round: the same map as both days by the command line.
    out = tiny["dir"] / "infer_bayes"
    run_cli("infer", "--data", tiny["data"], "--days", "all", "--detector", tiny["detector"], "--fusion-type", "bayes",
            "--out", str(out), "--quiet", "--no-exports")
    first = tiny["dir"] / "infer_bayes_01"
    run_cli("infer", "--data", tiny["data"], "--days", "01", "--detector", tiny["detector"], "--fusion-type", "bayes",
            "--out", str(first), "--quiet", "--no-exports")
    m = rm.SemanticMap.load(str(first / "map.h5"))
    assert m.config.fusion == "bayes" and m.next_frame == 3
    m.map_days(tiny["data"], ["02"], detector=rm.Detector(tiny["detector"]), progress=False)
    assert_cells_identical(m.cells(), rm.SemanticMap.load(str(out / "map.h5")).cells(), "bayes, continued")
    assert m.cell_state(tuple(int(x) for x in m.cells()["key"][0])) is None  # bayes keeps no state


def test_save_load_and_occupancy(rm, tiny, tmp_path):
    fusion = rm.FusionLstm(tiny["fusion"])
    m = rm.SemanticMap(rm.MapConfig(resolution=0.4, fusion="lstm", retention=0.0), fusion)
    m.map_days(tiny["data"], "01", detector=rm.Detector(tiny["detector"]), progress=False)
    path = str(tmp_path / "map.h5")
    m.save(path)
    back = rm.SemanticMap.load(path, fusion)
    assert back.config.fusion == "lstm" and back.config.retention == 0.0
    assert_cells_identical(back.cells(), m.cells(), "saved and loaded")
    cells = m.cells()
    # Cell centres from the keys by OctoMap's rule (keyToCoord, 16-bit keys; float32 coordinates).
    assert np.allclose(cells["centre"], (cells["key"].astype(np.int64) - 32768 + 0.5) * 0.4, rtol=0, atol=1e-5)
    occ = m.occupancy(occupied_only=True)
    assert occ["centre"].shape[1] == 3 and np.all(occ["occupancy"] > 0.5) and np.all(occ["size"] >= 0.4 - 1e-9)
    everything = m.occupancy()
    assert len(everything["size"]) > len(occ["size"])
    occupied = cells["centre"][cells["occupancy"] > 0.5]
    assert len(occupied) > 0
    lo = occ["centre"] - occ["size"][:, None] / 2
    hi = occ["centre"] + occ["size"][:, None] / 2
    for c in occupied[:: max(1, len(occupied) // 100)]:
        assert np.any(np.all((lo <= c) & (c <= hi), axis=1)), f"occupied cell {c} is in no occupied leaf"


def test_evaluate_matches_cli(rm, tiny, infer_nap, run_cli, tmp_path):
    js = tmp_path / "eval.json"
    run_cli("eval", "--pred", str(infer_nap), "--data", tiny["data"], "--json", str(js))
    cli = json.loads(js.read_text())
    r = rm.evaluate(str(infer_nap), data=tiny["data"])
    assert r["name"] == "infer_nap" and "infer_nap" in r["table"]
    assert r["scores"]["per_day"] == cli["per_day"] and r["scores"]["mean"] == cli["mean"]
    # The in-memory map, scored at the end of each day, as the command line's per-day files.
    m = rm.SemanticMap(rm.MapConfig(fusion="nap", mntd="1d"), rm.FusionLstm(tiny["fusion"]))
    detector = rm.Detector(tiny["detector"])
    for day in tiny["days"]:
        (info,) = m.map_days(tiny["data"], [day], detector=detector, progress=False)
        gt = rm.ground_truth(day, data=tiny["data"], resolution=m.resolution)
        assert len(gt) > 0 and gt.cells()["key"].shape == (len(gt), 3)
        assert rm.evaluate_day(m, gt, since=info["offset"]) == cli["per_day"][day], f"day {day}"
