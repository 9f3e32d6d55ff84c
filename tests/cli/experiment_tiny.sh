#!/usr/bin/env bash
# The experiment end to end on a tiny simulated lot (4 days of 6 scans, short
# training), run twice: every output exists and is well-formed, every metric
# is a fraction, the fused map is not worse than the Bayesian baseline by more
# than a margin, and the second run reuses every stage.
#   experiment_tiny.sh ROCTOMAP_BINARY
set -euo pipefail
bin="$1"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
args=(experiment --out "$out/exp" --days 4 --scans-per-day 6 --azimuth-steps 256 --train-days 01-02 --test-days 03-04
      --fusion-epochs 3 --detector-epochs 3 --finetune-epochs 2 --per-class 30 --quiet)
"$bin" "${args[@]}" > "$out/first.log" 2>&1 || { tail -30 "$out/first.log"; exit 1; }

for f in report.md report.json report.html mntd.png bev_day03_nap.png bev_day03_lstm.png bev_day03_bayes.png \
         detector/detector.h5 fusion/fusion.h5 fusion/observations.h5 fusion/metrics.csv fusion/loss.png \
         maps/nap/map.h5 maps/nap/map.ot maps/nap/map.ply maps/nap/timing.csv maps/nap/days/04/cells.ply \
         maps/nap/days/04/bev.png maps/lstm/days/03/cells.ply maps/bayes/days/04/cells.ply groundtruth/03.ply; do
  [ -s "$out/exp/$f" ] || { echo "missing output $f"; exit 1; }
done
grep -q "Semantic mapping (Table I)" "$out/exp/report.md" || { echo "report.md has no Table I"; exit 1; }
grep -q "Semantic mapping (Table I)" "$out/exp/report.html" || { echo "report.html has no Table I"; exit 1; }

/usr/bin/python3 - "$out/exp/report.json" <<'PY'
import json, math, sys
r = json.load(open(sys.argv[1]))
def fractions(x, where):
    if isinstance(x, dict):
        for k, v in x.items():
            if k in ("overall_accuracy", "mean_accuracy", "mean_iou", "accuracy", "iou", "precision", "recall"):
                assert v is None or (isinstance(v, (int, float)) and 0.0 <= v <= 1.0), f"{where}.{k} = {v}"
            fractions(v, f"{where}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            fractions(v, f"{where}[{i}]")
fractions(r, "report")
for m in ("nap", "lstm", "bayes"):
    assert set(r["methods"][m]["per_day"]) == {"03", "04"}, m
    for k in ("overall_accuracy", "mean_accuracy", "mean_iou"):
        assert r["methods"][m]["mean"][k] is not None, (m, k)
assert [e["mntd"] for e in r["mntd_sweep"]] == ["1f", "10f", "100f", "200f", "500f", "1000f", "1d"]
for k in ("overall_accuracy", "mean_accuracy", "per_class", "confusion"):
    assert k in r["detector"], k
nap, bayes = r["methods"]["nap"]["mean"], r["methods"]["bayes"]["mean"]
# Margins: three epochs of fusion training on two tiny days, with class
# weights in the loss, trade overall accuracy (mostly background cells) for
# the objects; the class-balanced metric must not be worse than the Bayesian
# update's by more than 5 points, the overall accuracy by more than 20. A
# broken fusion path (states not carried, wrong cells) loses far more.
assert nap["mean_iou"] >= bayes["mean_iou"] - 0.05, (nap, bayes)
assert nap["overall_accuracy"] >= bayes["overall_accuracy"] - 0.20, (nap, bayes)
# Not one class everywhere: a constant prediction has mean accuracy 1 / classes present.
assert nap["mean_accuracy"] > 0.30, nap
print("report.json: well-formed; nap %.3f / %.3f / %.3f, bayes %.3f / %.3f / %.3f" % (
    nap["overall_accuracy"], nap["mean_accuracy"], nap["mean_iou"],
    bayes["overall_accuracy"], bayes["mean_accuracy"], bayes["mean_iou"]))
PY

# A second run with the same settings reuses every stage.
"$bin" "${args[@]}" > "$out/second.log" 2>&1 || { tail -30 "$out/second.log"; exit 1; }
for s in simulate "pretrain detector" "fine-tune detector" "ground truth" "train fusion" "map test days"; do
  grep -q "\[$s\] up to date" "$out/second.log" || { echo "second run did not reuse stage '$s'"; cat "$out/second.log"; exit 1; }
done
echo "experiment tiny: ok"
