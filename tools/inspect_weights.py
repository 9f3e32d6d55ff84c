#!/usr/bin/env python3
"""Prints the contents of a roctomap weight file or checkpoint (HDF5).

Usage: tools/inspect_weights.py FILE [--values]

Lists the format version, architecture, class names and attributes, then every
parameter with its shape and a summary (mean, std, min, max), and the optimizer
state of a checkpoint. Needs h5py and numpy (Debian: python3-h5py).
"""
import argparse
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    sys.exit(f"inspect_weights: needs h5py and numpy ({e})")


def attr_text(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray) and v.dtype.kind in "OSU":
        return [x.decode() if isinstance(x, bytes) else str(x) for x in v]
    return v.item() if isinstance(v, np.generic) else v


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--values", action="store_true", help="print every value")
    args = ap.parse_args()
    try:
        f = h5py.File(args.file, "r")
    except OSError as e:
        sys.exit(f"{args.file}: not a readable HDF5 file ({e})")
    with f:
        for k, v in f.attrs.items():
            print(f"{k}: {attr_text(v)}")
        for group in ("meta", "extra"):
            if group in f:
                for k, v in f[group].attrs.items():
                    text = str(attr_text(v))
                    print(f"{group}/{k}: {text if len(text) < 200 else text[:200] + '...'}")
        total = 0
        for root in ("params", "optimizer"):
            if root not in f:
                continue
            print(f"\n/{root}")

            def show(name, obj):
                nonlocal total
                if isinstance(obj, h5py.Dataset):
                    a = obj[()]
                    if root == "params":
                        total += a.size
                    print(f"  {name:40s} {str(list(a.shape)):16s} mean {a.mean():+.4g} std {a.std():.4g} "
                          f"min {a.min():+.4g} max {a.max():+.4g}")
                    if args.values:
                        print(np.array2string(a, threshold=sys.maxsize))

            f[root].visititems(show)
        print(f"\n{total} parameters")


if __name__ == "__main__":
    main()
