#!/usr/bin/env python3
"""Maps days of a dataset with the roctomap Python module and plots the last one.

Usage:
    PYTHONPATH=build/python /usr/bin/python3 tools/map_day.py --data runs/experiment/data --days 08 \
        --model bundle.h5 --out day08.png
    ... --detector detector.h5 --fusion fusion.h5 --fusion-type nap --mntd 1d

Every scan of the days goes through the detector and into one semantic map,
scan by scan (SemanticMap.integrate, the loop a notebook would write); the
last day's predicted map (its cells observed that day) is drawn from above
in the class colours, beside the occupancy, with matplotlib. With --save-map
the map is written as map.h5 (loadable by `roctomap infer --load-map`).
"""
import argparse
import math
import sys
import time

import numpy as np

try:
    import roctomap
except ImportError as e:  # pragma: no cover
    sys.exit(f"map_day: cannot import roctomap ({e}); build it and set PYTHONPATH=BUILD/python")


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="SemanticKITTI-layout dataset root")
    ap.add_argument("--days", default="all", help="days in order: 08, 08-10, 01,03, all")
    ap.add_argument("--model", help="deployment bundle (roctomap export)")
    ap.add_argument("--detector", help="detector weights (instead of --model)")
    ap.add_argument("--fusion", help="fusion weights (with --detector; none for bayes)")
    ap.add_argument("--fusion-type", choices=["nap", "lstm", "bayes"], help="default: the bundle's, else nap")
    ap.add_argument("--mntd", help="maximum napping time: 100f, 30s, 2h, 1d, inf (default: the bundle's, else 1d)")
    ap.add_argument("--threads", type=int, default=0, help="OpenMP threads (default: all cores)")
    ap.add_argument("--save-map", help="write the map (HDF5) here")
    ap.add_argument("--out", required=True, help="PNG of the last day's map")
    return ap.parse_args()


def load_models(a):
    if a.model:
        b = roctomap.load_bundle(a.model)
        c = b["map_config"]  # the bundle's settings, unless given here
        if a.fusion_type:
            c.fusion = a.fusion_type
        if a.mntd:
            c.mntd = a.mntd
        return b["detector"], b["fusion"], c
    if not a.detector:
        sys.exit("map_day: give --model BUNDLE or --detector WEIGHTS")
    fusion = roctomap.FusionLstm(a.fusion) if a.fusion and a.fusion != "none" else None
    kind = a.fusion_type or ("nap" if fusion else "bayes")
    return roctomap.Detector(a.detector), fusion, roctomap.MapConfig(fusion=kind, mntd=a.mntd or "1d")


def plot(cells, occupancy, resolution, title, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = roctomap.class_colours / 255.0
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(14, 7), sharex=True, sharey=True)
    c = cells["centre"]
    order = np.argsort(cells["label"] > 0, kind="stable")  # objects drawn on top
    ax1.scatter(c[order, 0], c[order, 1], s=2, marker="s", c=colours[cells["label"][order]], linewidths=0)
    for k, name in enumerate(roctomap.class_names):
        ax1.scatter([], [], s=30, marker="s", color=colours[k], label=f"{name} ({np.count_nonzero(cells['label'] == k)})")
    ax1.legend(loc="upper right", fontsize=8)
    ax1.set_title(f"{title}: {len(c)} cells by class")
    occ = occupancy["centre"]
    sc = ax2.scatter(occ[:, 0], occ[:, 1], s=2, marker="s", c=occupancy["occupancy"], cmap="viridis", vmin=0.5,
                     vmax=1.0, linewidths=0)
    fig.colorbar(sc, ax=ax2, fraction=0.04, label="occupancy probability")
    ax2.set_title(f"occupied leaves ({len(occ)}), {resolution} m cells")
    for ax in (ax1, ax2):
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
    ax1.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    a = parse_args()
    if a.threads > 0:
        roctomap.set_threads(a.threads)
    detector, fusion, config = load_models(a)
    m = roctomap.SemanticMap(config, fusion)
    days = roctomap.parse_day_list(a.days, roctomap.list_sequences(a.data))
    previous = math.nan
    start = time.time()
    for day in days:
        seq = roctomap.SemanticKittiSequence(a.data, day)
        offset = roctomap.day_time_offset(a.data, day, previous)
        previous = offset
        for i in range(len(seq)):
            d = m.integrate(seq[i], seq.pose(i), seq.time(i) + offset, detector=detector)
            print(f"\rday {day}: scan {i + 1}/{len(seq)}, {d.num_clusters} clusters, {len(m)} cells", end="",
                  file=sys.stderr, flush=True)
        print(file=sys.stderr)
    print(f"mapped {len(days)} day(s) in {time.time() - start:.1f} s: {len(m)} cells ({config})", file=sys.stderr)
    if a.save_map:
        m.save(a.save_map)
    plot(m.cells(since=previous), m.occupancy(occupied_only=True), config.resolution, f"day {days[-1]}", a.out)
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    try:
        main()
    except roctomap.Error as e:
        sys.exit(f"map_day: {e}")
