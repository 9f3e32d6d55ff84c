#!/usr/bin/env python3
"""PointNet and the fusion LSTM against PyTorch.

Runs <build-dir>/tests/dump_reference, which builds both models with a fixed
seed, runs forward, the weighted cross-entropy with an ignored label, backward
and one Adam step, and writes weights, inputs and results as HDF5. The same
weights and inputs go through the PyTorch models of torch_models.py in float32
and float64, and every tensor is compared by name:
    outputs (activations, logits, final LSTM state) and the loss,
    the gradient of every parameter,
    the parameters after one torch.optim.Adam step on our gradients (so the
    optimizer is checked on its own; the gradients are checked above), and
    that step alone (p' - p, about lr per element) against float64.
Error per tensor: max|ours - torch| / max(max|torch|, 1e-6); each must be at
most 1e-4 against every precision it is compared with.

    /usr/bin/python3 tests/python/test_torch_reference.py --build-dir build
Exit status: 0 all agree, 1 a mismatch, 77 skipped (no torch/h5py, or the
binary is not built).
"""
import argparse
import copy
import os
import subprocess
import sys
import tempfile

SKIP = 77
TOLERANCE = 1e-4
HERE = os.path.dirname(os.path.abspath(__file__))


def find_binary(build_dir):
    direct = os.path.join(build_dir, "tests", "dump_reference")
    if os.path.isfile(direct):
        return direct
    for root, _, files in os.walk(build_dir):
        if "dump_reference" in files and os.access(os.path.join(root, "dump_reference"), os.X_OK):
            return os.path.join(root, "dump_reference")
    return None


class Checker:
    """Compares our tensors with references in several precisions, one line each."""

    def __init__(self, tolerance):
        self.tolerance, self.passed, self.failed = tolerance, 0, 0
        self.worst = {}  # "model kind" -> (error, name)

    @staticmethod
    def rel_error(ours, ref):
        ours, ref = np.asarray(ours, dtype=np.float64), np.asarray(ref, dtype=np.float64)
        if ours.shape != ref.shape:
            return float("inf")
        if ref.size == 0:
            return 0.0
        return float(np.max(np.abs(ours - ref)) / max(np.max(np.abs(ref)), 1e-6))

    def check(self, model, name, ours, refs):
        """refs: {precision: tensor or ndarray}"""
        errors = {p: self.rel_error(ours, r.detach().double().numpy() if torch.is_tensor(r) else r)
                  for p, r in refs.items()}
        ok = all(e <= self.tolerance for e in errors.values())
        self.passed += ok
        self.failed += not ok
        worst = max(errors.values())
        kind = f"{model} {name.split()[0] if name.split()[0] in ('grad', 'adam') else 'outputs'}"
        if worst > self.worst.get(kind, (-1.0, ""))[0]:
            self.worst[kind] = (worst, name)
        cols = "  ".join(f"{p} {e:.2e}" for p, e in errors.items())
        shape = "x".join(str(s) for s in np.shape(ours)) or "1"
        print(f"  {'ok  ' if ok else 'FAIL'} {model + ':':<9} {name:<34} [{shape:>10}]  {cols}")


def adam_reference(model, grads, meta, dtype):
    """The model's parameters after one torch.optim.Adam step on our gradients."""
    a = meta["attributes"]
    params = dict(model.named_parameters())
    for key, p in params.items():
        p.grad = torch.from_numpy(grads[key.replace(".", "/")]).to(dtype)
    opt = torch.optim.Adam(params.values(), lr=float(a["adam_lr"]),
                           betas=(float(a["adam_beta1"]), float(a["adam_beta2"])), eps=float(a["adam_eps"]))
    opt.step()
    return {key.replace(".", "/"): p.detach().clone() for key, p in params.items()}


def check_params(checker, label, models, io, meta, initial):
    """Gradients of every parameter, then the Adam step."""
    for key in dict(models["f32"].named_parameters()):
        name = key.replace(".", "/")
        checker.check(label, "grad " + name, io["grads/" + name],
                      {p: dict(m.named_parameters())[key].grad for p, m in models.items()})
    grads = {k[len("grads/"):]: v for k, v in io.items() if k.startswith("grads/")}
    updated = {}
    for p, m in models.items():
        with torch.no_grad():
            for key, param in m.named_parameters():
                param.copy_(torch.from_numpy(initial[key.replace(".", "/")]))
        updated[p] = adam_reference(m, grads, meta, next(m.parameters()).dtype)
    for name in grads:
        checker.check(label, "adam " + name, io["adam/" + name], {p: u[name] for p, u in updated.items()})
        # The update alone, p' - p (about lr per element), against float64.
        step = io["adam/" + name].astype(np.float64) - initial[name]
        checker.check(label, "adam step " + name, step,
                      {"f64": updated["f64"][name].numpy() - initial[name].astype(np.float64)})


def load_models(path):
    """The model of a weight file in float32 and in float64."""
    m32 = tm.load_model(path)[0]
    return {"f32": m32, "f64": copy.deepcopy(m32).double()}


def load_io(path):
    """(tensors, meta) of a dump_reference result file."""
    return tm.read_tensors(path), tm.read_meta(path)


def check_pointnet(checker, out):
    models = load_models(os.path.join(out, "pointnet.h5"))
    initial = tm.read_tensors(os.path.join(out, "pointnet.h5"))
    io, meta = load_io(os.path.join(out, "pointnet_io.h5"))
    ignore = int(meta["attributes"]["ignore_index"])
    segment = torch.from_numpy(io["inputs/segment"]).long()
    targets = torch.from_numpy(io["inputs/targets"]).long()
    rows = torch.from_numpy(io["outputs/pool_argmax"]).long()
    S = targets.shape[0]
    res = {}
    for p, m in models.items():
        dtype = m.classifier.weight.dtype
        points = torch.from_numpy(io["inputs/points"]).to(dtype)
        weight = torch.from_numpy(io["inputs/class_weights"]).to(dtype)
        pf = m.point_features(points)
        # Pool at our arg-max rows (near-ties within rounding may order either
        # way), and check on its own that those rows hold the maximum.
        pooled = tm.segment_max(pf, segment, S, rows)
        own = tm.segment_max(pf.detach(), segment, S)
        features, logits = m.head(pooled)
        loss = torch.nn.functional.cross_entropy(logits, targets, weight=weight, ignore_index=ignore)
        loss.backward()
        res[p] = dict(pf=pf, pooled=pooled, own=own, features=features, logits=logits, loss=loss)
        moved = int((own != pooled.detach()).sum())
        print(f"  pointnet: {p}: in {moved} of {rows.numel()} pooled channels PyTorch finds the maximum "
              "in another row (a near-tie)")
    checker.check("pointnet", "point features", io["outputs/point_features"], {p: r["pf"] for p, r in res.items()})
    for p, r in res.items():
        checker.check("pointnet", f"pool at our rows ({p})", r["pooled"].detach().numpy(), {p: r["own"]})
    checker.check("pointnet", "features", io["outputs/features"], {p: r["features"] for p, r in res.items()})
    checker.check("pointnet", "logits", io["outputs/logits"], {p: r["logits"] for p, r in res.items()})
    checker.check("pointnet", "loss", io["outputs/loss"], {p: r["loss"].reshape(1) for p, r in res.items()})
    check_params(checker, "pointnet", models, io, meta, initial)


def check_lstm(checker, out):
    models = load_models(os.path.join(out, "lstm.h5"))
    initial = tm.read_tensors(os.path.join(out, "lstm.h5"))
    io, meta = load_io(os.path.join(out, "lstm_io.h5"))
    ignore = int(meta["attributes"]["ignore_index"])
    step = torch.from_numpy(io["inputs/step"]) != 0
    reset = torch.from_numpy(io["inputs/reset"]) != 0
    targets = torch.from_numpy(io["inputs/targets"]).long()
    res = {}
    for p, m in models.items():
        dtype = m.decoder.weight.dtype
        t = lambda name: torch.from_numpy(io[name]).to(dtype)
        logits, hidden, (h, c) = m(t("inputs/x"), (t("inputs/h0"), t("inputs/c0")), step, reset)
        loss = torch.nn.functional.cross_entropy(logits, targets, weight=t("inputs/class_weights"),
                                                 ignore_index=ignore)
        loss.backward()
        res[p] = dict(hidden=hidden, h=h, c=c, logits=logits, loss=loss)
    checker.check("lstm", "hidden (top layer h)", io["outputs/hidden"], {p: r["hidden"] for p, r in res.items()})
    checker.check("lstm", "final h", io["outputs/h_last"], {p: r["h"] for p, r in res.items()})
    checker.check("lstm", "final c", io["outputs/c_last"], {p: r["c"] for p, r in res.items()})
    checker.check("lstm", "logits", io["outputs/logits"], {p: r["logits"] for p, r in res.items()})
    checker.check("lstm", "loss", io["outputs/loss"], {p: r["loss"].reshape(1) for p, r in res.items()})
    check_params(checker, "lstm", models, io, meta, initial)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build-dir", required=True)
    args = ap.parse_args()

    global np, torch, tm
    try:
        import numpy as np
        import torch
        import h5py  # noqa: F401  (torch_models reads the files)
        sys.path.insert(0, HERE)
        import torch_models as tm
    except ImportError as e:
        print(f"SKIP: PyTorch reference needs torch, numpy and h5py ({e})")
        return SKIP
    binary = find_binary(args.build_dir)
    if binary is None:
        print(f"SKIP: dump_reference is not built under {args.build_dir} (target dump_reference)")
        return SKIP

    torch.manual_seed(0)
    checker = Checker(TOLERANCE)
    with tempfile.TemporaryDirectory(prefix="torch_reference_") as out:
        subprocess.run([binary, "--out", out], check=True)
        check_pointnet(checker, out)
        check_lstm(checker, out)
    for kind, (err, name) in checker.worst.items():
        print(f"worst {kind:<16} {err:.2e}  ({name})")
    print(f"{checker.passed} passed, {checker.failed} failed (tolerance {TOLERANCE:g})")
    return 0 if checker.failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
