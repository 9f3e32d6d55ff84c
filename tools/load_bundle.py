#!/usr/bin/env python3
"""Loads a roctomap deployment bundle (roctomap export) into PyTorch.

Usage: tools/load_bundle.py BUNDLE.h5     prints what the bundle holds

As a module:
    import load_bundle
    b = load_bundle.load_bundle("bundle.h5")   # checks format, version, architectures, checksums
    probs, h, c = load_bundle.fusion_step(b.fusion, x, h, c)         # FusionLstm::step
    features, probs = load_bundle.detector_infer(b.detector, points, segment, num_clusters)  # PointNet::infer

The layout (docs/DESIGN.md, "Deployment bundle"):
    /            @format "roctomap bundle", @bundle_version, @class_names,
                 @class_map_yaml, @config (JSON)
    /class_colours      uint8 [K, 3]
    /detector, /fusion  @architecture, @checksum, params/<name> float32
/fusion is absent in a bayes-only bundle. Parameter names are PyTorch's
state_dict keys with "/" for ".", so the modules below load them strictly.
Needs h5py, numpy and torch (Debian: python3-h5py, python3-torch).
"""
import argparse
import json
import sys
from dataclasses import dataclass, field

try:
    import h5py
    import numpy as np
    import torch
    from torch import nn
except ImportError as e:  # pragma: no cover
    sys.exit(f"load_bundle: needs h5py, numpy and torch ({e})")

FORMAT = "roctomap bundle"
BUNDLE_VERSION = 1


class BundleError(ValueError):
    """A bundle this reader refuses; the message names the file."""


# ------------------------------------------------------------------ models

class PointNet(nn.Module):
    """Fig. 3: point MLP (ReLU after every layer), max-pool per cluster, object
    MLP (ReLU), linear classifier. Names as our weight files: point_mlp.K,
    object_mlp.K, classifier."""

    def __init__(self, point_sizes, object_sizes, num_classes):
        super().__init__()
        self.point_mlp = nn.ModuleList(nn.Linear(a, b) for a, b in zip(point_sizes, point_sizes[1:]))
        self.object_mlp = nn.ModuleList(nn.Linear(a, b) for a, b in zip(object_sizes, object_sizes[1:]))
        self.classifier = nn.Linear(object_sizes[-1], num_classes)
        self.sizes = (list(point_sizes), list(object_sizes), num_classes)

    @property
    def architecture(self):
        p, o, k = self.sizes
        return f"pointnet/{'-'.join(map(str, p))}/{'-'.join(map(str, o))}/{k}"

    def forward(self, points, segment, num_segments):
        """points [N, 3] per cluster in the detector's input frame (x, y
        centred on the cluster's mean; z measured from the ground under it
        where the bundle's config has detector.z_from_ground, centred
        otherwise), segment [N] in [0, S) (negative:
        skipped) -> features [S, 256], logits [S, classes]. An empty cluster
        pools to 0."""
        h = points
        for layer in self.point_mlp:
            h = torch.relu(layer(h))
        pooled = torch.zeros(num_segments, h.shape[1], dtype=h.dtype)
        for s in range(num_segments):
            rows = h[segment == s]
            if rows.shape[0]:
                pooled[s] = rows.max(dim=0).values
        f = pooled
        for layer in self.object_mlp:
            f = torch.relu(layer(f))
        return f, self.classifier(f)


class FusionLstm(nn.Module):
    """Sec. III-D: state_t = LSTM(state_{t-1}, o_t), prob = softmax(decoder(h_t))."""

    def __init__(self, input=256, hidden=128, num_layers=2, num_classes=4):
        super().__init__()
        self.lstm = nn.LSTM(input, hidden, num_layers)
        self.decoder = nn.Linear(hidden, num_classes)

    @property
    def architecture(self):
        l = self.lstm
        return f"lstm/{l.input_size}-{l.hidden_size}x{l.num_layers}/{self.decoder.out_features}"


def model_for(architecture):
    """An uninitialised module for one of our architecture strings."""
    kind, _, rest = architecture.partition("/")
    parts = rest.split("/")
    try:
        if kind == "pointnet" and len(parts) == 3:
            sizes = lambda s: [int(v) for v in s.split("-")]
            return PointNet(sizes(parts[0]), sizes(parts[1]), int(parts[2]))
        if kind == "lstm" and len(parts) == 2:
            io, _, layers = parts[0].partition("x")
            input, hidden = (int(v) for v in io.split("-"))
            return FusionLstm(input, hidden, int(layers), int(parts[1]))
    except ValueError:
        pass
    raise ValueError(f"unknown architecture '{architecture}'")


# ------------------------------------------------------------------ inference

@torch.no_grad()
def fusion_step(model, x, h, c):
    """One map update of N cells, as FusionLstm::step: x [N, In], h and c
    [layers, N, H] -> (probs [N, classes], h', c')."""
    x, h, c = (torch.as_tensor(v, dtype=model.decoder.weight.dtype) for v in (x, h, c))
    out, (h, c) = model.lstm(x[None], (h, c))
    return torch.softmax(model.decoder(out[0]), dim=1), h, c


@torch.no_grad()
def detector_infer(model, points, segment, num_segments):
    """PointNet::infer: points [N, 3], segment [N] -> (features [S, 256], probs [S, classes])."""
    dtype = model.classifier.weight.dtype
    points = torch.as_tensor(points, dtype=dtype)
    segment = torch.as_tensor(np.asarray(segment), dtype=torch.int64)
    features, logits = model(points, segment, int(num_segments))
    return features, torch.softmax(logits, dim=1)


# ------------------------------------------------------------------ reading

def _text(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray):
        return [_text(x) for x in v.tolist()]
    return v if isinstance(v, str) else str(v)


def _checksum(arrays):
    """64-bit FNV-1a over the float32 little-endian bytes (docs/weights-format.md)."""
    h = 0xCBF29CE484222325
    for a in arrays:
        for byte in np.ascontiguousarray(a, dtype="<f4").tobytes():
            h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def _read_model(path, f, group, check_checksum):
    g = f[group]
    arch = _text(g.attrs["architecture"])
    try:
        model = model_for(arch)
    except ValueError as e:
        raise BundleError(f"{path}: /{group}: {e}") from None
    names = _text(g["params"].attrs["names"])
    arrays = [np.asarray(g["params/" + n][()], dtype=np.float32) for n in names]
    if check_checksum and _checksum(arrays) != int(g.attrs["checksum"]):
        raise BundleError(f"{path}: /{group}: checksum mismatch: file is corrupt")
    state = {n.replace("/", "."): torch.from_numpy(a) for n, a in zip(names, arrays)}
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as e:
        raise BundleError(f"{path}: /{group} does not fit {arch}: {e}") from None
    return model


@dataclass
class Bundle:
    version: int
    class_names: list
    class_colours: np.ndarray  # [K, 3] uint8
    class_map_yaml: str
    config: dict
    detector: PointNet
    fusion: FusionLstm = None  # None in a bayes-only bundle
    path: str = ""
    architectures: dict = field(default_factory=dict)


def load_bundle(path, check_checksum=True):
    """Reads a bundle; BundleError for a foreign file or another version.
    check_checksum=False skips the (pure Python, a few seconds for the
    detector) FNV-1a check."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise BundleError(f"{path}: not a readable HDF5 file ({e})") from None
    with f:
        if _text(f.attrs.get("format", b"")) != FORMAT:
            raise BundleError(f"{path}: not a roctomap bundle")
        version = int(f.attrs["bundle_version"])
        if version != BUNDLE_VERSION:
            raise BundleError(f"{path}: bundle format version {version}, this reader reads version {BUNDLE_VERSION}")
        detector = _read_model(path, f, "detector", check_checksum)
        fusion = _read_model(path, f, "fusion", check_checksum) if "fusion" in f else None
        b = Bundle(version=version,
                   class_names=_text(f.attrs["class_names"]),
                   class_colours=np.asarray(f["class_colours"][()], dtype=np.uint8),
                   class_map_yaml=_text(f.attrs["class_map_yaml"]),
                   config=json.loads(_text(f.attrs["config"])),
                   detector=detector, fusion=fusion, path=path)
    b.architectures = {"detector": detector.architecture, "fusion": fusion.architecture if fusion else None}
    detector.eval()
    if fusion is not None:
        fusion.eval()
    return b


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bundle")
    ap.add_argument("--no-checksum", action="store_true", help="skip the checksum check")
    args = ap.parse_args()
    try:
        b = load_bundle(args.bundle, check_checksum=not args.no_checksum)
    except BundleError as e:
        sys.exit(str(e))
    print(f"bundle version {b.version}")
    print(f"detector: {b.architectures['detector']}")
    print(f"fusion:   {b.architectures['fusion'] or 'none (bayes only)'}")
    for name, col in zip(b.class_names, b.class_colours):
        print(f"class {name}: rgb {tuple(int(v) for v in col)}")
    print("config:")
    print(json.dumps(b.config, indent=2))
    print("class map:")
    print(b.class_map_yaml)


if __name__ == "__main__":
    main()
