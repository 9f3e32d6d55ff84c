#!/usr/bin/python3
"""Load time and frame time of the map page (roctomap view) in headless
Chromium (software WebGL, SwiftShader), against a reference page in the same
browser: bare three.js drawing the same number of points from arrays made in
JavaScript (no embedded data to decode, one draw call, one colour). Load: from
navigation until the page is drawn and ready. Frames: the mean of --frames
frames while the camera turns, each waited for (one pixel read back); full
frames, and frames as while dragging (the page's level of detail). Prints one
Markdown row per size, with the page's size per million cells.

  bench/view_page.py [--build-dir build] [--cells 1000000] [--frames 20]
Needs chromium (scripts/setup.sh) and the targets roctomap and bench_view_cells.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "tests", "browser"))
import cdp  # noqa: E402

REFERENCE = """<!DOCTYPE html><html><head><meta charset="utf-8"><link rel="icon" href="data:,"></head>
<body style="margin:0;overflow:hidden"><canvas id="c" style="width:100%;height:100%;display:block"></canvas>
<script type="text/plain" id="three-src">THREE_SRC</script>
<script type="module">
const THREE = await import(URL.createObjectURL(new Blob([document.getElementById('three-src').textContent],
                                                        {type: 'text/javascript'})));
const n = N_CELLS, side = Math.ceil(Math.sqrt(n)), pos = new Float32Array(3 * n);
for (let i = 0; i < n; ++i) { pos[3 * i] = (i % side) * 0.4; pos[3 * i + 1] = Math.floor(i / side) * 0.4; pos[3 * i + 2] = 0; }
const renderer = new THREE.WebGLRenderer({canvas: document.getElementById('c'), preserveDrawingBuffer: true});
renderer.setSize(innerWidth, innerHeight, false);
const scene = new THREE.Scene(), g = new THREE.BufferGeometry();
g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
scene.add(new THREE.Points(g, new THREE.PointsMaterial({size: 1, color: 0x888888})));
const camera = new THREE.PerspectiveCamera(45, innerWidth / innerHeight, 0.1, 5000);
camera.up.set(0, 0, 1);
const c = side * 0.2;
camera.position.set(c + side * 0.3, c - side * 0.4, side * 0.45);
camera.lookAt(c, c, 0);
renderer.render(scene, camera);
window.roctomapView = {
  loadMs: performance.now(), ready: true,
  frameMs(k) {
    const gl = renderer.getContext(), px = new Uint8Array(4), t = performance.now();
    for (let i = 0; i < k; ++i) {
      camera.position.applyAxisAngle(new THREE.Vector3(0, 0, 1), 0.01); camera.lookAt(c, c, 0);
      renderer.render(scene, camera); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    }
    return (performance.now() - t) / k;
  },
};
</script></body></html>"""


def measure(browser, page, frames):
    start = time.time()
    browser.call("Page.navigate", {"url": "file://" + os.path.abspath(page)})
    ok = browser.evaluate("""new Promise((resolve) => { const t0 = Date.now(); (function poll() {
        if (window.roctomapView && window.roctomapView.ready) resolve(true);
        else if (Date.now() - t0 > 300000) resolve(false); else setTimeout(poll, 20); })(); })""", timeout=320)
    wall = time.time() - start
    if not ok:
        raise RuntimeError(f"{page} did not get ready")
    load = browser.evaluate("window.roctomapView.loadMs")
    frame = browser.evaluate(f"window.roctomapView.frameMs({frames})", timeout=600)
    moving = browser.evaluate(f"window.roctomapView.frameMs({frames}, true)", timeout=600)
    points = browser.evaluate("window.roctomapView.lod ? window.roctomapView.lod.movingPoints : null")
    return load, frame, wall, moving, points


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build-dir", default="build")
    ap.add_argument("--cells", type=int, nargs="+", default=[1000000])
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--size", default="1280,800")
    a = ap.parse_args()
    chromium = shutil.which("chromium")
    if not chromium:
        sys.exit("view_page.py: chromium is not installed (scripts/setup.sh)")
    w, h = (int(v) for v in a.size.split(","))
    three = open(os.path.join(here, "..", "third_party", "three", "three.module.min.js")).read()
    work = tempfile.mkdtemp(prefix="view_bench_")
    print("| cells | page MB | MB per 1M cells | load ms (ours / three.js only / ratio) "
          "| full frame ms (ours / three.js only / ratio) | frame ms while moving (points drawn) |")
    print("|---:|---:|---:|---|---|---|")
    try:
        for n in a.cells:
            subprocess.run([os.path.join(a.build_dir, "bench", "bench_view_cells"), f"{work}/in{n}", str(n)], check=True,
                           stdout=subprocess.DEVNULL)
            subprocess.run([os.path.join(a.build_dir, "roctomap"), "view", f"{work}/in{n}", "--out", f"{work}/page{n}.html"],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            with open(f"{work}/ref{n}.html", "w") as f:
                f.write(REFERENCE.replace("THREE_SRC", three).replace("N_CELLS", str(n)))
            mb = os.path.getsize(f"{work}/page{n}.html") / 1e6
            browser = cdp.Chromium(chromium, f"{work}/profile{n}", w, h, f"{work}/chromium{n}.log")
            try:
                browser.attach_page()
                browser.call("Page.enable")
                browser.call("Emulation.setDeviceMetricsOverride", {"width": w, "height": h, "deviceScaleFactor": 1,
                                                                    "mobile": False})
                ref = measure(browser, f"{work}/ref{n}.html", a.frames)
                ours = measure(browser, f"{work}/page{n}.html", a.frames)
            finally:
                browser.close()
            print(f"| {n:,} | {mb:.1f} | {mb * 1e6 / n:.1f} | {ours[0]:.0f} / {ref[0]:.0f} / {ours[0] / ref[0]:.2f}x "
                  f"| {ours[1]:.1f} / {ref[1]:.1f} / {ours[1] / ref[1]:.2f}x "
                  f"| {ours[3]:.1f} ({'all' if ours[4] is None else f'{ours[4]:,}'}) |", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
