#!/usr/bin/env bash
# Runs the engine benchmarks (bench_engine) and the same work in PyTorch
# (bench/torch_bench.py), and the mapping benchmarks (bench_mapping, whose
# reference is plain OctoMap / PCL in the same process), on 1 and 2 threads,
# and prints Markdown tables (or, with --json, one JSON object per row).
# Builds nothing: build bench_engine and bench_mapping first. See bench/README.md.
#
#   bench/run.sh [--build-dir DIR] [--json] [--threads "1 2"] [--rows "ROW ..."] [--state-precision P]
# (--state-precision: the cell states of map_scan_end_to_end, fp32, fp16 or bf16; default the map's.)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build_dir=build
json=0
threads="1 2"
all_rows="pointnet_train_step pointnet_infer_scan lstm_train_step lstm_infer_cells fusion_train_epoch map_insert_scan map_scan_end_to_end map_scan_loaded odometry_scan train_loaded"
rows="$all_rows"
precision_args=()
python=/usr/bin/python3  # Debian's python3-torch is installed for the system interpreter

usage() {
  sed -n '2,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
  exit "${1:-0}"
}

while [[ $# -gt 0 ]]; do
  case "$1" in
    --build-dir) [[ $# -ge 2 ]] || { echo "run.sh: --build-dir needs a directory" >&2; exit 2; }
                 build_dir="$2"; shift 2 ;;
    --build-dir=*) build_dir="${1#*=}"; shift ;;
    --json) json=1; shift ;;
    --threads) threads="$2"; shift 2 ;;
    --rows) rows="$2"; shift 2 ;;
    --state-precision) [[ $# -ge 2 ]] || { echo "run.sh: --state-precision needs fp32, fp16 or bf16" >&2; exit 2; }
                       precision_args=(--state-precision "$2"); shift 2 ;;
    -h|--help) usage 0 ;;
    *) echo "run.sh: unknown argument '$1'" >&2; usage 2 ;;
  esac
done

engine_rows=""
mapping_rows=""
for row in $rows; do
  case "$row" in
    map_*|odometry_*|train_loaded) mapping_rows="$mapping_rows $row" ;;
    *) engine_rows="$engine_rows $row" ;;
  esac
done

bench="$build_dir/bench/bench_engine"
bench_mapping="$build_dir/bench/bench_mapping"
if [[ -n "$mapping_rows" && ! -x "$bench_mapping" ]]; then
  echo "run.sh: $bench_mapping not found. Build it first:" >&2
  echo "  cmake -S . -B $build_dir -DCMAKE_BUILD_TYPE=Release && cmake --build $build_dir --target bench_mapping" >&2
  exit 1
fi
if [[ ( -n "$engine_rows" || " $mapping_rows " == *" train_loaded "* ) && ! -x "$bench" ]]; then
  echo "run.sh: $bench not found. Build it first:" >&2
  echo "  cmake -S . -B $build_dir -DCMAKE_BUILD_TYPE=Release && cmake --build $build_dir --target bench_engine" >&2
  exit 1
fi
if [[ -n "$engine_rows" ]] && ! "$python" -c 'import torch' 2>/dev/null; then
  echo "run.sh: $python cannot import torch (install python3-torch)" >&2
  exit 1
fi

# The PyTorch process's environment (that command only; ours keeps the
# environment as it is). Why each setting: bench/README.md.
openblas_dir=/usr/lib/x86_64-linux-gnu/openblas-openmp
jemalloc=/usr/lib/x86_64-linux-gnu/libjemalloc.so.2
malloc_conf="oversize_threshold:0,dirty_decay_ms:-1,muzzy_decay_ms:-1"
for f in ${engine_rows:+"$openblas_dir/libblas.so.3" "$jemalloc"}; do
  [[ -e "$f" ]] || { echo "run.sh: $f missing (apt-get install libopenblas0-openmp libjemalloc2)" >&2; exit 1; }
done

# OpenBLAS's AVX-512 kernels where the CPU has AVX-512 (an environment may pin
# Haswell's); elsewhere its own detection (SkylakeX kernels would fault).
coretype=""
grep -qw avx512f /proc/cpuinfo 2>/dev/null && coretype=SkylakeX

run_reference() {  # THREADS ROW [ARGS...]
  env -u OPENBLAS_L2_SIZE \
    ${coretype:+OPENBLAS_CORETYPE=$coretype} \
    OMP_NUM_THREADS="$1" OPENBLAS_NUM_THREADS="$1" \
    LD_LIBRARY_PATH="$openblas_dir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
    LD_PRELOAD="$jemalloc${LD_PRELOAD:+:$LD_PRELOAD}" \
    MALLOC_CONF="$malloc_conf" \
    "$python" "$here/torch_bench.py" --row "$2" --threads "$1" "${@:3}"
}

run_ours() {  # THREADS ROW [ARGS...]
  OMP_NUM_THREADS="$1" "$bench" --row "$2" --threads "$1" "${@:3}"
}

results="$(mktemp -d)"
trap 'rm -rf "$results"' EXIT

touch "$results/ours.jsonl" "$results/reference.jsonl" "$results/mapping.jsonl"
for t in $threads; do
  for row in ${engine_rows:+sgemm_1024 $engine_rows}; do
    echo "run.sh: $row, $t thread(s) ..." >&2
    if [[ "$row" == fusion_train_epoch ]]; then
      # The same sequences and batch plan on both sides: ours writes them.
      run_ours "$t" "$row" --sequences-out "$results/sequences.bin" >>"$results/ours.jsonl"
      # PyTorch both ways (padded segments, and PackedSequence as ours runs);
      # the faster is the reference.
      run_reference "$t" "$row" --sequences "$results/sequences.bin" >>"$results/reference.jsonl"
      run_reference "$t" "${row}_packed" --sequences "$results/sequences.bin" >>"$results/reference.jsonl"
    else
      run_ours "$t" "$row" >>"$results/ours.jsonl"
      run_reference "$t" "$row" >>"$results/reference.jsonl"
    fi
  done
  # Mapping rows: one process each, the reference (plain OctoMap, PCL) inside it.
  for row in $mapping_rows; do
    [[ "$row" == map_scan_loaded || "$row" == train_loaded ]] && continue
    echo "run.sh: $row, $t thread(s) ..." >&2
    extra=()
    [[ "$row" == map_scan_end_to_end ]] && extra=("${precision_args[@]}")
    OMP_NUM_THREADS="$t" "$bench_mapping" --row "$row" --threads "$t" "${extra[@]}" >>"$results/mapping.jsonl"
  done
done

# Rows beside one busy process (yes > /dev/null, started by start_busy): ROW of
# BIN run with the default thread choice (--adaptive: chosen per scan or step,
# up to all cores), all cores fixed and one thread fixed, each line renamed to
# NAME with its mode (and EXTRA, JSON fields ending in ", ") added.
start_busy() {
  yes >/dev/null &
  busy=$!
  trap 'kill $busy 2>/dev/null; rm -rf "$results"' EXIT
}
run_modes() {  # ROW NAME EXTRA BIN [ARGS...]
  local row="$1" name="$2" extra="$3" bin="$4" cores mode label t flag
  shift 4
  cores=$(nproc)
  for mode in "adaptive $cores --adaptive" "fixed $cores" "fixed 1"; do
    read -r label t flag <<<"$mode"
    OMP_NUM_THREADS="$t" "$bin" --row "$row" --threads "$t" "$@" ${flag:-} |
      sed "s/\"bench\": \"$row\"/\"bench\": \"$name\", ${extra}\"mode\": \"$label\"/" >>"$results/mapping.jsonl"
  done
}

# A shared computer: the end-to-end scan, means over 300 scans (half a minute
# of a day; the governor's probes and start included).
if [[ " $mapping_rows " == *" map_scan_loaded "* ]]; then
  echo "run.sh: map_scan_loaded (one busy process beside us) ..." >&2
  start_busy
  run_modes map_scan_end_to_end map_scan_loaded "" "$bench_mapping" --scans 300
  kill $busy 2>/dev/null || true
fi

# Both trainings: an epoch of each (bench_engine's detector_train_epoch and
# fusion_train_epoch; medians of 10 epochs after a warm-up epoch, in one run each).
if [[ " $mapping_rows " == *" train_loaded "* ]]; then
  echo "run.sh: train_loaded (one busy process beside us) ..." >&2
  start_busy
  for row in detector_train_epoch fusion_train_epoch; do
    run_modes "$row" train_loaded "\"row\": \"$row\", " "$bench" --reps 10 2>/dev/null
  done
  kill $busy 2>/dev/null || true
fi

"$python" - "$results/ours.jsonl" "$results/reference.jsonl" "$json" "$results/mapping.jsonl" <<'EOF'
import json
import sys

ours = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
ref = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
as_json = sys.argv[3] == "1"
mapping = [json.loads(l) for l in open(sys.argv[4]) if l.strip()]


def print_mapping():
    """The mapping rows: ours against plain OctoMap (map_insert_scan) or PCL's
    clustering (map_scan_end_to_end), both measured in the same process."""
    if not mapping:
        return
    if as_json:
        for r in mapping:
            print(json.dumps(r))
        return
    print()
    print("Mapping (reference in the same process: plain OctoMap insertPointCloud, or PCL's clustering):")
    print()
    print("| work | threads | ours ms | reference ms | ratio (ours/reference) | details |")
    print("|---|---:|---:|---:|---:|---|")
    for r in mapping:
        if r["bench"] == "map_insert_scan":
            details = (f"ray casting {r['raycast_ms']:.1f} ms, updates {r['update_ms']:.1f} ms; with 300 s retention "
                       f"{r['ms_retention_300s']:.1f} ms; identical tree: {r['identical']}; "
                       f"{r['tree_bytes_per_leaf']:.1f} B per leaf (tree), {r['ours_bytes_per_leaf']:.1f} with retention")
            print(f"| map_insert_scan | {r['threads']} | {r['ms']:.1f} | {r['reference_ms']:.1f} | {r['ratio']:.2f} | {details} |")
        elif r["bench"] == "map_scan_end_to_end":
            details = (f"ground {r['ground_ms']:.1f}, clustering {r['cluster_ms']:.1f}, network {r['network_ms']:.1f}, "
                       f"transform {r['transform_ms']:.1f}, insertion {r['insert_ms']:.1f}, pooling {r['pooling_ms']:.1f}, "
                       f"fusion {r['fusion_ms']:.1f} ms; {r['clusters']:.0f} clusters (PCL {r['reference_clusters']:.0f}); "
                       f"{r['state_precision']} states, {r['payload_bytes_per_cell']} B per cell, fusion "
                       f"{r['fusion_ratio_vs_fp32']:.2f} x the fp32 states' ({r['fusion_fp32_ms']:.1f} ms)")
            print(f"| map_scan_end_to_end (reference: clustering only) | {r['threads']} | {r['ms']:.1f} | "
                  f"{r['reference_ms']:.1f} | {r['cluster_ratio']:.2f} (clustering) | {details} |")
        elif r["bench"] == "odometry_scan":
            details = (f"{r['points']:.0f} points, {r['source_points']:.0f} registered, {r['icp_iterations']:.0f} ICP "
                       f"iterations; end-point error {r['end_point_error_m']:.2f} m over the scans")
            print(f"| odometry_scan (reference: the mapper end to end, same scans) | {r['threads']} | {r['ms']:.1f} | "
                  f"{r['reference_ms']:.1f} | {r['ratio']:.2f} | {details} |")
    loaded = {(r["mode"], r["threads"]): r for r in mapping if r["bench"] == "map_scan_loaded"}
    if loaded:
        one = loaded.get(("fixed", 1))
        for (mode, t), r in loaded.items():
            if (mode, t) == ("fixed", 1):
                continue
            what = "default (chosen per scan)" if mode == "adaptive" else f"{t} threads fixed"
            extra = f"; {r['one_thread_scans']:.0f} of {r['scans']} scans on one thread" if mode == "adaptive" else ""
            print(f"| map_scan_loaded, {what}, one busy process (reference: 1 thread fixed) | {t} | "
                  f"{r['mean_ms']:.1f} | {one['mean_ms']:.1f} | {r['mean_ms'] / one['mean_ms']:.2f} | "
                  f"means over {r['scans']} scans{extra} |")
    trained = {(r["row"], r["mode"], r["threads"]): r for r in mapping if r["bench"] == "train_loaded"}
    for (row, mode, t), r in trained.items():
        if (mode, t) == ("fixed", 1):
            continue
        one = trained[(row, "fixed", 1)]
        what = "default (chosen per step)" if mode == "adaptive" else f"{t} threads fixed"
        print(f"| train_loaded {row}, {what}, one busy process (reference: 1 thread fixed) | {t} | "
              f"{r['ms']:.1f} | {one['ms']:.1f} | {r['ms'] / one['ms']:.2f} | medians of {r['reps']} epochs |")


if not ours:
    print_mapping()
    sys.exit(0)
key = lambda r: (r["bench"], r["threads"])
O = {key(r): r for r in ours}
R = {key(r): r for r in ref}
# fusion_train_epoch: PyTorch padded and packed; the reference is the faster.
for (b, t), r in list(R.items()):
    if b == "fusion_train_epoch" and ("fusion_train_epoch_packed", t) in R:
        p = R.pop(("fusion_train_epoch_packed", t))
        best = dict(p if p["ms"] < r["ms"] else r)
        best.update(bench="fusion_train_epoch", padded_ms=r["ms"], packed_ms=p["ms"],
                    way="packed" if p["ms"] < r["ms"] else "padded")
        R[(b, t)] = best
threads = sorted({r["threads"] for r in ours})
order = [b for b in dict.fromkeys(r["bench"] for r in ours) if b != "sgemm_1024"]
GEMM_HEAVY = ("pointnet_train_step", "pointnet_infer_scan")
MIN_REF_SGEMM_1T = 150.0  # GFLOP/s: below this the reference is misconfigured

def sgemm(side, t):
    r = side.get(("sgemm_1024", t))
    return r["gflops"] if r else None

ref_1t = sgemm(R, 1)
if ref_1t is not None and ref_1t < MIN_REF_SGEMM_1T:
    print(f"run.sh: WARNING: PyTorch's 1-thread sgemm reached {ref_1t:.0f} GFLOP/s (< {MIN_REF_SGEMM_1T:.0f}): "
          "the reference BLAS is misconfigured or the machine is busy", file=sys.stderr)

def config(t):
    r = R[("sgemm_1024", t)]
    return (f"PyTorch {r['torch']}, BLAS {r['blas']} (OpenBLAS core {r.get('blas_core', '?')}, "
            f"BLAS threads {r.get('blas_threads', '?')}, {r.get('blas_config', '')}), "
            f"torch threads {r['torch_threads']} (OMP_NUM_THREADS={r['omp_num_threads_env']}), "
            f"allocator {r['allocator']} (MALLOC_CONF={r['malloc_conf']})")

rows = []
for t in threads:
    for b in ["sgemm_1024"] + order:
        o, r = O[(b, t)], R[(b, t)]
        row = {"bench": b, "threads": t, "ours_ms": o["ms"], "reference_ms": r["ms"],
               "speedup": round(r["ms"] / o["ms"], 3),
               "ours_peak_rss_mib": o["peak_rss_mib"], "reference_peak_rss_mib": r["peak_rss_mib"]}
        if b == "sgemm_1024" or b in GEMM_HEAVY:
            row["gflop_per_run"] = round(o["flops"] / 1e9, 3)
            row["ours_gflops"] = o["gflops"]
            row["reference_gflops"] = r["gflops"]
        if b in GEMM_HEAVY:
            # The peak: the sgemm measured in the row's own process, right
            # after the row (the sgemm_1024 row's figure if absent).
            row["ours_sgemm_gflops"] = o.get("sgemm_gflops", sgemm(O, t))
            row["reference_sgemm_gflops"] = r.get("sgemm_gflops", sgemm(R, t))
            row["ours_fraction_of_sgemm"] = round(o["gflops"] / row["ours_sgemm_gflops"], 3)
            row["reference_fraction_of_sgemm"] = round(r["gflops"] / row["reference_sgemm_gflops"], 3)
        if "padded_ms" in r:
            row["reference_padded_ms"], row["reference_packed_ms"] = r["padded_ms"], r["packed_ms"]
        row["reference_blas"] = r["blas"]
        row["reference_blas_core"] = r.get("blas_core", "")
        row["reference_allocator"] = r["allocator"]
        rows.append(row)

if as_json:
    for row in rows:
        print(json.dumps(row))
    print_mapping()
    sys.exit(0)

print("| work | threads | ours ms | PyTorch ms | speedup (PyTorch/ours) | ours peak RSS MiB | PyTorch peak RSS MiB |")
print("|---|---:|---:|---:|---:|---:|---:|")
for row in rows:
    if row["bench"] == "sgemm_1024":
        continue
    print(f"| {row['bench']} | {row['threads']} | {row['ours_ms']:.1f} | {row['reference_ms']:.1f} | "
          f"{row['speedup']:.2f}x | {row['ours_peak_rss_mib']:.0f} | {row['reference_peak_rss_mib']:.0f} |")

print()
print("sgemm 1024^3 (own process per side and thread count):")
print()
print("| threads | ours nn::gemm GFLOP/s | PyTorch torch.mm GFLOP/s |")
print("|---:|---:|---:|")
for t in threads:
    print(f"| {t} | {sgemm(O, t):.1f} | {sgemm(R, t):.1f} |")

heavy = [row for row in rows if row["bench"] in GEMM_HEAVY]
if heavy:
    print()
    print("Linear-layer GFLOP/s of the GEMM-heavy rows, and as a fraction of the same side's sgemm peak "
          "(a 1024^3 sgemm measured in the row's process right after the row):")
    print()
    print("| work | threads | GFLOP per run | ours GFLOP/s | ours / our peak | PyTorch GFLOP/s | PyTorch / its peak |")
    print("|---|---:|---:|---:|---:|---:|---:|")
for row in heavy:
    print(f"| {row['bench']} | {row['threads']} | {row['gflop_per_run']:.2f} | {row['ours_gflops']:.1f} | "
          f"{100 * row['ours_fraction_of_sgemm']:.0f}% of {row['ours_sgemm_gflops']:.0f} | "
          f"{row['reference_gflops']:.1f} | "
          f"{100 * row['reference_fraction_of_sgemm']:.0f}% of {row['reference_sgemm_gflops']:.0f} |")

print()
for t in threads:
    print(f"Reference ({t} thread{'s' if t > 1 else ''}): {config(t)}")

print_mapping()
EOF
