#!/usr/bin/python3
"""The map page in a real browser: `roctomap view` on a two-day infer folder of
known cells (make_view_fixture) with the robot's path of a tiny simulated lot,
opened from disk in headless Chromium (software WebGL) and driven through the
DevTools protocol. Fails on any console error or uncaught exception; checks in
screenshots that each class's colour appears where the map has cells of that
class, that unticking a class's box on the page removes its colour and leaves
the others, that a click on a cell shows its label, probabilities and
observation count, and that the day slider shows the other day's map.

  browser_view.py ROCTOMAP FIXTURE_TOOL [--keep DIR]
Exit code 77 (skipped) when Chromium is not installed.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cdp  # noqa: E402

WIDTH, HEIGHT = 960, 640
COLOURS = {"background": (150, 150, 150), "car": (20, 70, 220), "pedestrian": (200, 0, 0), "cyclist": (190, 0, 190)}
TOLERANCE = 10  # per channel: colour management rounds


def near(rgb, colour):
    return all(abs(a - b) <= TOLERANCE for a, b in zip(rgb, colour))


def count(img, colour, area, step=2):
    """Pixels of the colour in the area (x0, y0, x1, y1), every step-th row and column."""
    n = 0
    for y in range(int(area[1]) + 2, min(int(area[3]), img.height), step):
        for x in range(int(area[0]) + 2, min(int(area[2]), img.width), step):
            if near(img.rgb(x, y), colour):
                n += 1
    return n


def matches(img, points, colour):
    """Fraction of the projected points whose pixel has the colour."""
    hits = 0
    for x, y in points:
        xi, yi = int(round(x)), int(round(y))
        if 0 <= xi < img.width and 0 <= yi < img.height and near(img.rgb(xi, yi), colour):
            hits += 1
    return hits / max(len(points), 1)


def main():
    roctomap, fixture_tool = sys.argv[1], sys.argv[2]
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("SKIP: chromium is not installed (scripts/setup.sh installs it)")
        return 77
    work = tempfile.mkdtemp(prefix="browser_view_")
    failures = []
    browser = None
    try:
        subprocess.run([roctomap, "simulate", "--out", f"{work}/sim", "--days", "2", "--scans-per-day", "3",
                        "--azimuth-steps", "64"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        subprocess.run([fixture_tool, f"{work}/infer"], check=True)
        subprocess.run([roctomap, "view", f"{work}/infer", "--data", f"{work}/sim", "--out", f"{work}/page.html"],
                       check=True)
        fixture = json.load(open(f"{work}/infer/fixture.json"))

        browser = cdp.Chromium(chromium, f"{work}/profile", WIDTH, HEIGHT, f"{work}/chromium.log")
        browser.attach_page()
        for domain in ("Runtime", "Log", "Page"):
            browser.call(f"{domain}.enable")
        browser.call("Emulation.setDeviceMetricsOverride",
                     {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})
        browser.call("Page.navigate", {"url": "file://" + os.path.abspath(f"{work}/page.html")})
        ready = browser.evaluate("""new Promise((resolve) => {
            const t0 = Date.now();
            (function poll() {
              if (window.roctomapView && window.roctomapView.ready) resolve(true);
              else if (Date.now() - t0 > 60000) resolve(false);
              else setTimeout(poll, 50);
            })();
          })""", timeout=90)
        if not ready:
            print("FAIL: the page did not get ready in 60 s")
            return 1

        def project(points):
            return browser.evaluate(f"{json.dumps(points)}.map(p => window.roctomapView.project(0, p[0], p[1], p[2]))")

        area = browser.evaluate("(() => { const r = document.getElementById('views').getBoundingClientRect();"
                                " return [r.left, r.top, r.right, r.bottom]; })()")
        day1 = fixture["days"]["01"]["top"]
        shots = {}
        shots["all"] = browser.screenshot()
        img = shots["all"]
        for name, colour in COLOURS.items():
            pts = [(p[0], p[1]) for p in project(day1[name])]
            frac = matches(img, pts, colour)
            print(f"{name}: {frac:.0%} of {len(pts)} cells on top show its colour")
            if frac < (0.7 if name == "background" else 0.9):
                failures.append(f"{name}: only {frac:.0%} of its cells show its colour")
        n_all = {name: count(img, c, area) for name, c in COLOURS.items()}
        print("pixels per class colour:", n_all)
        if count(img, (255, 255, 255), area) == 0:
            failures.append("no white background around the map")

        # Untick "car" with a real click on its box.
        box = browser.evaluate("""(() => { const r = document.querySelector('input[data-class-name="car"]')
                                  .getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()""")
        browser.click(*box)
        shots["no_car"] = browser.screenshot()
        img = shots["no_car"]
        n_hidden = {name: count(img, c, area) for name, c in COLOURS.items()}
        print("after hiding car:", n_hidden)
        car_pts = [(p[0], p[1]) for p in project(day1["car"])]
        if matches(img, car_pts, COLOURS["car"]) > 0.0 or n_hidden["car"] > 0.01 * n_all["car"]:
            failures.append(f"car still drawn after unticking it: {n_hidden['car']} pixels (before {n_all['car']})")
        for name in ("pedestrian", "cyclist"):
            if abs(n_hidden[name] - n_all[name]) > 0.05 * n_all[name]:
                failures.append(f"hiding car changed {name}: {n_all[name]} -> {n_hidden[name]} pixels")
        browser.click(*box)  # car back

        # A click on a pedestrian cell shows what the map holds for it.
        px, py, _ = project([day1["pedestrian"][0]])[0]
        browser.click(px, py)
        info = browser.evaluate("document.getElementById('info').hidden ? '' : document.getElementById('info').textContent")
        print("clicked cell:", info.replace("\n", " | "))
        for want in ("label    pedestrian", "P(pedestrian)   85.1 %", "observations", "last seen", "day 01"):
            if want not in info:
                failures.append(f"the clicked cell's info lacks '{want}': {info!r}")

        # The day slider: day 02 has its car elsewhere.
        browser.evaluate("(() => { const s = document.getElementById('day'); s.value = '1';"
                         " s.dispatchEvent(new Event('input')); })()")
        shots["day2"] = browser.screenshot()
        img = shots["day2"]
        day2 = fixture["days"]["02"]["top"]
        car2 = matches(img, [(p[0], p[1]) for p in project(day2["car"])], COLOURS["car"])
        car1 = matches(img, car_pts, COLOURS["car"])
        print(f"day 02: {car2:.0%} of its car cells blue, {car1:.0%} of day 01's")
        if car2 < 0.9 or car1 > 0.1:
            failures.append(f"day slider: day 02's car {car2:.0%} shown, day 01's {car1:.0%}")
        path = browser.evaluate("document.getElementById('show-path').parentElement.hidden")
        if path:
            failures.append("no robot path offered although --data was given")

        # Any console error or uncaught exception fails the test.
        while not browser.events.empty():
            e = browser.events.get()
            m, p = e.get("method"), e.get("params", {})
            if m == "Runtime.exceptionThrown":
                failures.append("uncaught exception: " + json.dumps(p["exceptionDetails"])[:500])
            elif m == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                failures.append("console error: " + " ".join(str(a.get("value", a.get("description")))
                                                             for a in p.get("args", [])))
            elif m == "Log.entryAdded" and p["entry"].get("level") == "error":
                failures.append("console error: " + p["entry"].get("text", ""))
            elif m == "Runtime.consoleAPICalled":
                print("console", p.get("type"), [a.get("value") for a in p.get("args", [])])
        if keep:
            os.makedirs(keep, exist_ok=True)
            shutil.copy(f"{work}/page.html", keep)
            for name, shot in shots.items():
                write_png(f"{keep}/{name}.png", shot)
    finally:
        if browser:
            browser.close()
        shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print("browser view: ok")
    return 1 if failures else 0


def write_png(path, img):
    import struct
    import zlib
    stride = img.width * img.channels
    raw = b"".join(b"\0" + bytes(img.pixels[y * stride:(y + 1) * stride]) for y in range(img.height))

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    ihdr = struct.pack(">IIBBBBB", img.width, img.height, 8, 2 if img.channels == 3 else 6, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


if __name__ == "__main__":
    sys.exit(main())
