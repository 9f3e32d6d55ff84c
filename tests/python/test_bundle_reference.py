#!/usr/bin/env python3
"""tools/load_bundle.py against the runtime.

Runs <build-dir>/tests/dump_bundle_reference, which writes a bundle of
randomly initialised models (write_bundle) and the runtime's outputs on it:
two consecutive FusionLstm::step calls on 300 cells (two of the step's cell
blocks) from given states, and PointNet::infer on three clusters. The bundle
is loaded with tools/load_bundle.py (format, version, architectures and
checksums checked) and the same inputs go through its PyTorch modules in
float32 and float64; probabilities, states and features must agree to a
relative error max|ours - torch| / max(max|torch|, 1e-6) of at most 1e-4.
Also checks the class names, colours and config, and that a bundle of
another version is refused.

    /usr/bin/python3 tests/python/test_bundle_reference.py --build-dir build
Exit status: 0 all agree, 1 a mismatch, 77 skipped (no torch/h5py, or the
binary is not built).
"""
import argparse
import copy
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile

SKIP = 77
TOLERANCE = 1e-4
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def find_binary(build_dir):
    direct = os.path.join(build_dir, "tests", "dump_bundle_reference")
    if os.path.isfile(direct):
        return direct
    for root, _, files in os.walk(build_dir):
        if "dump_bundle_reference" in files:
            return os.path.join(root, "dump_bundle_reference")
    return None


def rel_error(ours, ref):
    ours, ref = np.asarray(ours, dtype=np.float64), np.asarray(ref, dtype=np.float64)
    if ours.shape != ref.shape:
        return float("inf")
    return float(np.max(np.abs(ours - ref)) / max(np.max(np.abs(ref)), 1e-6))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build-dir", default="build")
    args = ap.parse_args()
    global np, torch, h5py
    try:
        import h5py
        import numpy as np
        import torch
    except ImportError as e:
        print(f"skipped: {e}")
        return SKIP
    binary = find_binary(args.build_dir)
    if binary is None:
        print(f"skipped: dump_bundle_reference not built in {args.build_dir}")
        return SKIP
    spec = importlib.util.spec_from_file_location("load_bundle", os.path.join(ROOT, "tools", "load_bundle.py"))
    lb = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lb)
    torch.set_num_threads(1)

    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([binary, "--out", tmp], check=True)
        bundle = lb.load_bundle(os.path.join(tmp, "bundle.h5"))
        with h5py.File(os.path.join(tmp, "io.h5"), "r") as f:
            io = {}
            f["params"].visititems(lambda n, o: io.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)

        def check(name, ours, refs):
            nonlocal failed
            errors = {p: rel_error(ours, r.detach().double().numpy()) for p, r in refs.items()}
            ok = all(e <= TOLERANCE for e in errors.values())
            failed += not ok
            cols = "  ".join(f"{p} {e:.2e}" for p, e in errors.items())
            print(f"  {'ok  ' if ok else 'FAIL'} {name:<20} {cols}")

        # Metadata
        meta_ok = (bundle.class_names == ["background", "car", "pedestrian", "cyclist"]
                   and bundle.class_colours.shape == (4, 3)
                   and bundle.config["map"]["mntd"] == "1d" and bundle.config["map"]["resolution"] == 0.4
                   and bundle.architectures == {"detector": "pointnet/3-64-64-64-128-1024/1024-512-256/4",
                                                "fusion": "lstm/256-128x2/4"}
                   and "learning_map" in bundle.class_map_yaml)
        print(f"  {'ok  ' if meta_ok else 'FAIL'} metadata             {bundle.architectures}")
        failed += not meta_ok

        # Fusion: two steps from the saved states, in float32 and float64.
        refs = {}
        for name, dtype in (("float32", torch.float32), ("float64", torch.float64)):
            model = copy.deepcopy(bundle.fusion).to(dtype)
            h, c = torch.from_numpy(io["fusion/h"]), torch.from_numpy(io["fusion/c"])
            p0, h, c = lb.fusion_step(model, io["fusion/x0"], h, c)
            p1, h, c = lb.fusion_step(model, io["fusion/x1"], h, c)
            refs[name] = {"probs0": p0, "probs1": p1, "h1": h, "c1": c}
        for key in ("probs0", "probs1", "h1", "c1"):
            check(f"fusion {key}", io["fusion/" + key], {p: r[key] for p, r in refs.items()})

        # Detector
        refs = {}
        for name, dtype in (("float32", torch.float32), ("float64", torch.float64)):
            model = copy.deepcopy(bundle.detector).to(dtype)
            features, probs = lb.detector_infer(model, io["detector/points"], io["detector/segment"].astype(np.int64),
                                                io["detector/probs"].shape[0])
            refs[name] = {"features": features, "probs": probs}
        for key in ("features", "probs"):
            check(f"detector {key}", io["detector/" + key], {p: r[key] for p, r in refs.items()})

        # Another version is refused, naming the file.
        other = os.path.join(tmp, "v2.h5")
        shutil.copy(os.path.join(tmp, "bundle.h5"), other)
        with h5py.File(other, "r+") as f:
            f.attrs["bundle_version"] = np.int32(2)
        try:
            lb.load_bundle(other, check_checksum=False)
            refused = False
        except lb.BundleError as e:
            refused = other in str(e) and "version 2" in str(e)
        print(f"  {'ok  ' if refused else 'FAIL'} version 2 refused")
        failed += not refused

    print("all agree" if not failed else f"{failed} mismatches")
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
