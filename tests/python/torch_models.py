"""PyTorch twins of the engine's models (src/nn/models), reading our HDF5 weight files.

The layout (docs/weights-format.md): every parameter is a float32 dataset at
/params/<name>, the name's slashes as nested groups, listed in order by the
`names` attribute of /params; the root holds format_version, architecture and
class_names, and /meta free-form string attributes. A parameter name maps to a
torch state_dict key by replacing '/' with '.': "point_mlp/0/weight" is
PointNet.point_mlp[0].weight, "lstm/weight_ih_l0" is FusionLstm.lstm.weight_ih_l0.

    model, meta = load_model("pointnet.h5")          # built from meta["architecture"]
    features, logits = model(points, segment, num_segments)

Semantics follow the engine exactly: segment_max as nn::segment_max (empty
segments pool to 0, negative ids are skipped), FusionLstm's step/reset masks as
nn::lstm_layer (Nap-LSTM).
"""
import warnings

import h5py
import numpy as np
import torch
from torch import nn

FORMAT_VERSION = 1


# --------------------------------------------------------------- HDF5 files

def _text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def read_meta(path):
    """The root attributes and /meta of a weight file, as a dict."""
    with h5py.File(path, "r") as f:
        meta = {
            "format_version": int(f.attrs["format_version"]),
            "architecture": _text(f.attrs["architecture"]),
            "class_names": [_text(c) for c in f.attrs.get("class_names", [])],
            "attributes": {k: _text(v) for k, v in f["meta"].attrs.items()} if "meta" in f else {},
        }
    return meta


def checksum(arrays):
    """64-bit FNV-1a over the little-endian float32 bytes of the arrays, in order
    (the root `checksum` attribute over /params in the order of its `names`)."""
    h, prime, mask = 0xCBF29CE484222325, 0x100000001B3, (1 << 64) - 1
    for a in arrays:
        for byte in np.ascontiguousarray(a, dtype="<f4").tobytes():
            h = ((h ^ byte) * prime) & mask
    return h


def read_tensors(path, group="params"):
    """{name: float32 ndarray} for every dataset of `group`, in file order."""
    with h5py.File(path, "r") as f:
        g = f[group]
        names = [_text(n) for n in g.attrs["names"]]
        return {n: np.asarray(g[n], dtype=np.float32) for n in names}


# ---------------------------------------------------------------- PointNet

def segment_max(x, segment, num_segments, rows=None):
    """y[s, c] = max over the rows r with segment[r] == s of x[r, c]; 0 for an
    empty segment; rows with a negative segment are skipped.

    With `rows` ([S, C] integer, -1 for empty) the pool takes x[rows[s, c], c]
    instead of searching, and the gradient goes to exactly those rows (for a
    reference that must route gradients as another implementation did)."""
    C = x.shape[1]
    if rows is not None:
        rows = rows.long()
        y = x.gather(0, rows.clamp(min=0))
        return y * (rows >= 0).to(x.dtype)
    keep = segment >= 0
    x, segment = x[keep], segment[keep].long()
    out = torch.zeros(num_segments, C, dtype=x.dtype, device=x.device)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "scatter_reduce() is in beta"
        return out.scatter_reduce(0, segment[:, None].expand(-1, C), x, "amax", include_self=False)


class PointNet(nn.Module):
    """points [N, 3] --point_mlp (ReLU)--> [N, 1024] --segment_max--> [S, 1024]
    --object_mlp (ReLU)--> features [S, 256] --classifier--> logits [S, classes]"""

    def __init__(self, point_mlp=(3, 64, 64, 64, 128, 1024), object_mlp=(1024, 512, 256), num_classes=4):
        super().__init__()
        self.point_sizes, self.object_sizes, self.num_classes = list(point_mlp), list(object_mlp), num_classes
        self.point_mlp = nn.ModuleList(nn.Linear(a, b) for a, b in zip(point_mlp[:-1], point_mlp[1:]))
        self.object_mlp = nn.ModuleList(nn.Linear(a, b) for a, b in zip(object_mlp[:-1], object_mlp[1:]))
        self.classifier = nn.Linear(object_mlp[-1], num_classes)

    @property
    def architecture(self):
        j = lambda v: "-".join(str(s) for s in v)
        return f"pointnet/{j(self.point_sizes)}/{j(self.object_sizes)}/{self.num_classes}"

    def point_features(self, points):
        h = points
        for layer in self.point_mlp:
            h = torch.relu(layer(h))
        return h

    def head(self, pooled):
        """pooled [S, 1024] -> (features [S, 256], logits [S, classes])"""
        h = pooled
        for layer in self.object_mlp:
            h = torch.relu(layer(h))
        return h, self.classifier(h)

    def forward(self, points, segment, num_segments, pool_rows=None):
        pooled = segment_max(self.point_features(points), segment, num_segments, pool_rows)
        return self.head(pooled)


# ------------------------------------------------------------- fusion LSTM

class FusionLstm(nn.Module):
    """state_t = LSTM(state_{t-1}, o_t), logits = decoder(h_t) (Sec. III-D)."""

    def __init__(self, input=256, hidden=128, num_layers=2, num_classes=4):
        super().__init__()
        self.lstm = nn.LSTM(input, hidden, num_layers)
        self.decoder = nn.Linear(hidden, num_classes)

    @property
    def architecture(self):
        l = self.lstm
        return f"lstm/{l.input_size}-{l.hidden_size}x{l.num_layers}/{self.decoder.out_features}"

    def zero_state(self, batch, dtype=None):
        l = self.lstm
        z = torch.zeros(l.num_layers, batch, l.hidden_size, dtype=dtype or self.decoder.weight.dtype)
        return z, z.clone()

    def forward(self, x, state=None, step=None, reset=None):
        """x [T, B, In]; state (h, c) [layers, B, H] or None (zeros); step, reset
        [T, B] bool or None, as nn::lstm_layer: step False = the row naps (state
        and output keep the values entering the step), reset True = the row's
        state is zeroed before the step (in every layer).

        Returns logits [T*B, classes], the top layer's h [T, B, H] and the final
        state (h, c)."""
        T, B = x.shape[0], x.shape[1]
        h, c = state if state is not None else self.zero_state(B, x.dtype)
        if step is None and reset is None:
            out, (h, c) = self.lstm(x, (h, c))
        else:
            step = torch.ones(T, B, dtype=torch.bool) if step is None else step.bool()
            reset = torch.zeros(T, B, dtype=torch.bool) if reset is None else reset.bool()
            outs = []
            for t in range(T):
                keep = (~reset[t]).to(x.dtype)[None, :, None]
                h, c = h * keep, c * keep
                _, (h_new, c_new) = self.lstm(x[t:t + 1], (h, c))
                # Rows are independent in every layer, so selecting per row after
                # the whole stack equals napping in each layer.
                steps = step[t][None, :, None]
                h, c = torch.where(steps, h_new, h), torch.where(steps, c_new, c)
                outs.append(h[-1])
            out = torch.stack(outs)
        logits = self.decoder(out.reshape(T * B, out.shape[-1]))
        return logits, out, (h, c)


# ------------------------------------------------------------------ loading

def model_for(architecture):
    """An uninitialised model for an architecture string of our weight files."""
    kind, _, rest = architecture.partition("/")
    parts = rest.split("/")
    if kind == "pointnet" and len(parts) == 3:
        sizes = lambda s: [int(v) for v in s.split("-")]
        return PointNet(sizes(parts[0]), sizes(parts[1]), int(parts[2]))
    if kind == "lstm" and len(parts) == 2:
        io, _, layers = parts[0].partition("x")
        input, hidden = (int(v) for v in io.split("-"))
        return FusionLstm(input, hidden, int(layers), int(parts[1]))
    raise ValueError(f"unknown architecture '{architecture}'")


def load_state(model, path):
    """Copies every parameter of a weight file into `model` (names and shapes
    must match exactly, the checksum must hold) and returns the file's meta."""
    meta = read_meta(path)
    if meta["format_version"] != FORMAT_VERSION:
        raise ValueError(f"{path}: format version {meta['format_version']}, expected {FORMAT_VERSION}")
    params = read_tensors(path)
    with h5py.File(path, "r") as f:
        stored = int(f.attrs["checksum"])
    if checksum(params.values()) != stored:
        raise ValueError(f"{path}: checksum mismatch, the file is corrupt")
    state = {name.replace("/", "."): torch.from_numpy(v) for name, v in params.items()}
    model.load_state_dict(state, strict=True)
    return meta


def load_model(path, dtype=torch.float32):
    """(model, meta) for a weight file, the model built from its architecture."""
    meta = read_meta(path)
    model = model_for(meta["architecture"])
    if model.architecture != meta["architecture"]:
        raise ValueError(f"{path}: architecture '{meta['architecture']}' read back as '{model.architecture}'")
    load_state(model, path)
    return model.to(dtype), meta
