"""tools/map_day.py maps a day through the module and plots it; its map is
the one `roctomap infer` builds with the same bundle."""
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_map_day_plots_the_map_of_infer(rm, tiny, run_cli, tmp_path):
    png, saved = tmp_path / "day02.png", tmp_path / "map.h5"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "map_day.py"), "--data", tiny["data"], "--days",
                        "all", "--model", tiny["bundle"], "--threads", "1", "--save-map", str(saved), "--out", str(png)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10000
    import matplotlib.image

    img = matplotlib.image.imread(str(png))
    assert img.shape[0] > 500 and img.shape[1] > 1000 and img[..., :3].std() > 0.01  # not blank
    out = tmp_path / "infer"
    run_cli("infer", "--data", tiny["data"], "--model", tiny["bundle"], "--out", str(out), "--quiet", "--no-exports")
    fusion = rm.load_bundle(tiny["bundle"])["fusion"]
    ours, ref = rm.SemanticMap.load(str(saved), fusion).cells(), rm.SemanticMap.load(str(out / "map.h5"), fusion).cells()
    for k in ours:
        assert np.array_equal(ours[k], ref[k]), k
    # A bad day list: the command line's message, a non-zero exit.
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "map_day.py"), "--data", tiny["data"], "--days",
                        "07", "--model", tiny["bundle"], "--out", str(tmp_path / "x.png")], capture_output=True, text=True)
    assert r.returncode != 0 and "07" in r.stderr and not (tmp_path / "x.png").exists()
