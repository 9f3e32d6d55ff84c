#!/usr/bin/python3
"""The PyTorch side of the engine benchmarks: the same work as bench_engine.

    torch_bench.py --row NAME --threads T [--warmup W] [--reps R]

Runs one row per invocation and prints one JSON line (median time, peak RSS of
this process, and the BLAS / allocator the process actually runs with). The
shapes, the cluster sizes and the FLOP counts follow bench/bench_engine.cpp;
the values are random (not the same numbers as ours). bench/run.sh starts this
script with the environment described in bench/README.md (OpenMP OpenBLAS,
SkylakeX kernels, jemalloc); run alone it measures whatever it is given.
"""
import argparse
import ctypes
import json
import os
import resource
import sys
import time

import warnings

import torch
import torch.nn as tnn
import torch.nn.functional as F

# --- shapes shared with bench_engine.cpp ---
GEMM_N = 1024
TRAIN_OBJECTS, TRAIN_POINTS_PER_OBJECT = 32, 512
SCAN_POINTS, SCAN_CLUSTERS = 70000, 40
SEQ_LEN, SEQ_BATCH = 100, 32
CELLS = 200000
CLASSES = 4
POINT_MLP = [3, 64, 64, 64, 128, 1024]
OBJECT_MLP = [1024, 512, 256]
LSTM_INPUT, LSTM_HIDDEN, LSTM_LAYERS = 256, 128, 2

ROWS = ["sgemm_1024", "pointnet_train_step", "pointnet_infer_scan", "lstm_train_step",
        "lstm_infer_cells", "fusion_train_epoch", "fusion_train_epoch_packed"]


def read_sequences(path):
    """The sequences and batch plan bench_engine --sequences-out writes (fusion_epoch_row.cpp)."""
    import numpy as np
    raw = open(path, "rb").read()
    if raw[:8] != b"RFSEQ001":
        raise SystemExit(f"torch_bench.py: {path} is not a bench sequence file")
    pos = 8
    def take(dtype, n):
        nonlocal pos
        a = np.frombuffer(raw, dtype=dtype, count=n, offset=pos)
        pos += a.nbytes
        return a
    S, D, batch, segment, nb = (int(v) for v in take("<i8", 5))
    clip = float(take("<f4", 1)[0])
    offsets = take("<i8", S + 1)
    n = int(offsets[-1])
    features = torch.from_numpy(take("<f4", n * D).reshape(n, D).copy())
    targets = torch.from_numpy(take("<i4", n).astype(np.int64))
    batches = []
    for _ in range(nb):
        b = int(take("<i8", 1)[0])
        seqs, starts = take("<i8", b), take("<i8", b)
        first = offsets[seqs] + starts               # rows longest first
        remaining = offsets[seqs + 1] - first
        batches.append((first, remaining))
    return features, targets, batches, segment, clip


def scan_cluster_sizes():
    """Unequal, deterministic cluster sizes summing to SCAN_POINTS (as bench_engine.cpp)."""
    w = [1 + (7 * k) % 13 for k in range(SCAN_CLUSTERS)]
    total = sum(w)
    sizes = [SCAN_POINTS * w[k] // total for k in range(SCAN_CLUSTERS - 1)]
    sizes.append(SCAN_POINTS - sum(sizes))
    return sizes


def linear_flops(sizes, rows):
    return sum(2.0 * rows * a * b for a, b in zip(sizes[:-1], sizes[1:]))


def pointnet_flops(n, s):
    """Forward, input-gradient and weight-gradient FLOPs of the linear layers (the
    first layer's input gradient is not computed: the points are constants)."""
    fwd = linear_flops(POINT_MLP, n) + linear_flops(OBJECT_MLP, s) + linear_flops([OBJECT_MLP[-1], CLASSES], s)
    return fwd, fwd - 2.0 * n * POINT_MLP[0] * POINT_MLP[1], fwd


def mlp(sizes):
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [tnn.Linear(a, b), tnn.ReLU(inplace=True)]
    return tnn.Sequential(*layers)


class PointNet(tnn.Module):
    def __init__(self):
        super().__init__()
        self.point_mlp = mlp(POINT_MLP)
        self.object_mlp = mlp(OBJECT_MLP)
        self.classifier = tnn.Linear(OBJECT_MLP[-1], CLASSES)

    def head(self, pooled):
        return self.classifier(self.object_mlp(pooled))


class FusionLstm(tnn.Module):
    def __init__(self):
        super().__init__()
        self.lstm = tnn.LSTM(LSTM_INPUT, LSTM_HIDDEN, LSTM_LAYERS)
        self.decoder = tnn.Linear(LSTM_HIDDEN, CLASSES)


def fusion_epoch(path, packed):
    """One training epoch over the batches of the file: per batch, segments of
    `segment` steps on the rows still running (a prefix: rows longest first),
    padded past a row's end (ignored targets) or, with `packed`, as a
    PackedSequence of the rows still running at each step (what ours runs;
    pack_padded_sequence, the state after each row's last step carried), the
    state carried detached, one Adam step per segment after clipping the
    gradient norm."""
    features, targets, batches, segment, clip = read_sequences(path)
    net = FusionLstm()
    opt = torch.optim.Adam(net.parameters(), lr=0.001)
    pack = tnn.utils.rnn.pack_padded_sequence

    def run():
        for first, remaining in batches:
            T = int(remaining[0])
            first_t, remaining_t = torch.from_numpy(first.copy()), torch.from_numpy(remaining.copy())
            state = None
            for t0 in range(0, T, segment):
                n = int((remaining_t > t0).sum())
                t1 = min(T, t0 + segment)
                steps = torch.arange(t0, t1).unsqueeze(1)                   # [T, 1]
                valid = steps < remaining_t[:n].unsqueeze(0)               # [T, n]
                index = (first_t[:n].unsqueeze(0) + steps).clamp(max=features.shape[0] - 1)
                x = features[index] * valid.unsqueeze(2)                   # [T, n, D], 0 past the end
                y = torch.where(valid, targets[index], torch.full_like(index, -100))
                if state is not None:
                    state = (state[0][:, :n].contiguous(), state[1][:, :n].contiguous())
                if packed:
                    lengths = (remaining_t[:n] - t0).clamp(max=t1 - t0)        # non-increasing
                    out, (h, c) = net.lstm(pack(x, lengths), state)
                    logits = net.decoder(out.data)
                    y = pack(y, lengths).data
                else:
                    out, (h, c) = net.lstm(x, state)
                    logits = net.decoder(out.reshape(-1, LSTM_HIDDEN))
                loss = F.cross_entropy(logits, y.reshape(-1), ignore_index=-100)
                loss.backward()
                torch.nn.utils.clip_grad_norm_(net.parameters(), clip)
                opt.step()
                opt.zero_grad(set_to_none=True)
                state = (h.detach(), c.detach())
    return run


def setup(row, sequences=None):
    """Returns (run, flops per run, warmup, reps)."""
    if row == "fusion_train_epoch":
        if not sequences:
            raise SystemExit("torch_bench.py: fusion_train_epoch needs --sequences FILE (bench_engine --sequences-out)")
        return fusion_epoch(sequences, packed=False), 0.0, 1, 3
    if row == "fusion_train_epoch_packed":
        if not sequences:
            raise SystemExit("torch_bench.py: fusion_train_epoch_packed needs --sequences FILE")
        return fusion_epoch(sequences, packed=True), 0.0, 1, 3

    if row == "sgemm_1024":
        a, b = torch.randn(GEMM_N, GEMM_N), torch.randn(GEMM_N, GEMM_N)
        c = torch.empty(GEMM_N, GEMM_N)
        return (lambda: torch.mm(a, b, out=c)), 2.0 * GEMM_N ** 3, 3, 15

    if row == "pointnet_train_step":
        net = PointNet()
        opt = torch.optim.Adam(net.parameters())
        s, per = TRAIN_OBJECTS, TRAIN_POINTS_PER_OBJECT
        points = torch.randn(s * per, 3)
        targets = torch.randint(0, CLASSES, (s,))

        def run():
            f = net.point_mlp(points)                              # [N, 1024]
            pooled = f.view(s, per, -1).max(dim=1).values          # segments are blocks of 512
            loss = F.cross_entropy(net.head(pooled), targets)
            loss.backward()
            opt.step()
            opt.zero_grad(set_to_none=True)
        return run, sum(pointnet_flops(s * per, s)), 3, 10

    if row == "pointnet_infer_scan":
        net = PointNet().eval()
        points = torch.randn(SCAN_POINTS, 3)
        sizes = scan_cluster_sizes()
        segment = torch.repeat_interleave(torch.arange(SCAN_CLUSTERS), torch.tensor(sizes))
        neg_inf = torch.full((SCAN_CLUSTERS, POINT_MLP[-1]), float("-inf"))

        def run():
            with torch.inference_mode():
                f = net.point_mlp(points)                          # [N, 1024]
                # Segment max by cluster id (no cluster is empty): the fastest
                # of index_reduce_, split + amax and segment_reduce here.
                pooled = neg_inf.clone().index_reduce_(0, segment, f, "amax")
                features = net.object_mlp(pooled)
                probs = torch.softmax(net.classifier(features), dim=-1)
            return features, probs
        return run, pointnet_flops(SCAN_POINTS, SCAN_CLUSTERS)[0], 3, 10

    if row == "lstm_train_step":
        net = FusionLstm()
        opt = torch.optim.Adam(net.parameters())
        x = torch.randn(SEQ_LEN, SEQ_BATCH, LSTM_INPUT)
        targets = torch.randint(0, CLASSES, (SEQ_LEN * SEQ_BATCH,))
        state = [(torch.zeros(LSTM_LAYERS, SEQ_BATCH, LSTM_HIDDEN),
                  torch.zeros(LSTM_LAYERS, SEQ_BATCH, LSTM_HIDDEN))]

        def run():
            out, (h, c) = net.lstm(x, state[0])                    # carried, detached state
            logits = net.decoder(out.reshape(-1, LSTM_HIDDEN))
            loss = F.cross_entropy(logits, targets)
            loss.backward()
            opt.step()
            opt.zero_grad(set_to_none=True)
            state[0] = (h.detach(), c.detach())
        return run, 0.0, 3, 10

    if row == "lstm_infer_cells":
        net = FusionLstm().eval()
        x = torch.randn(1, CELLS, LSTM_INPUT)
        state = [(torch.randn(LSTM_LAYERS, CELLS, LSTM_HIDDEN),
                  torch.randn(LSTM_LAYERS, CELLS, LSTM_HIDDEN))]

        def run():
            with torch.inference_mode():
                out, state[0] = net.lstm(x, state[0])              # states updated
                return torch.softmax(net.decoder(out[0]), dim=-1)
        return run, 0.0, 1, 3

    raise SystemExit(f"torch_bench.py: unknown row {row} (rows: {' '.join(ROWS)})")


def median_of(values):
    s = sorted(values)
    n = len(s)
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def sgemm_gflops():
    """1024^3 torch.mm: 3 warm-up + 10 timed runs, median GFLOP/s."""
    a, b = torch.randn(GEMM_N, GEMM_N), torch.randn(GEMM_N, GEMM_N)
    c = torch.empty(GEMM_N, GEMM_N)
    ms = []
    for i in range(13):
        t0 = time.perf_counter()
        torch.mm(a, b, out=c)
        if i >= 3:
            ms.append((time.perf_counter() - t0) * 1e3)
    return 2.0 * GEMM_N ** 3 / (median_of(ms) * 1e6)


def loaded_libraries(*needles):
    libs = []
    with open("/proc/self/maps") as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 6 and any(n in os.path.basename(parts[5]) for n in needles) and parts[5] not in libs:
                libs.append(parts[5])
    return libs


def blas_info():
    """The BLAS the process has loaded, and OpenBLAS's kernel core type and threads."""
    libs = loaded_libraries("libblas", "libopenblas", "libmkl", "libblis")
    info = {"blas": ",".join(libs) or "none found"}
    for lib in libs:
        try:
            handle = ctypes.CDLL(lib)
            corename = handle.openblas_get_corename
        except (OSError, AttributeError):
            continue
        corename.restype = ctypes.c_char_p
        handle.openblas_get_config.restype = ctypes.c_char_p
        info["blas_core"] = corename().decode()
        info["blas_config"] = handle.openblas_get_config().decode().strip()
        info["blas_threads"] = handle.openblas_get_num_threads()
        break
    return info


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--row", required=True, choices=ROWS)
    ap.add_argument("--threads", type=int, required=True)
    ap.add_argument("--warmup", type=int, default=-1)
    ap.add_argument("--reps", type=int, default=-1)
    ap.add_argument("--sequences", help="fusion_train_epoch: the file bench_engine --sequences-out wrote")
    args = ap.parse_args()

    warnings.filterwarnings("ignore", message=".*index_reduce.*")  # "in beta" notice
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    run, flops, warmup, reps = setup(args.row, args.sequences)
    if args.warmup >= 0:
        warmup = args.warmup
    if args.reps > 0:
        reps = args.reps

    for _ in range(warmup):
        run()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        run()
        times.append((time.perf_counter() - t0) * 1e3)
    s = sorted(times)
    median = median_of(times)

    out = {"bench": args.row, "side": "reference", "threads": args.threads,
           "torch_threads": torch.get_num_threads(), "ms": round(median, 3),
           "min_ms": round(s[0], 3), "max_ms": round(s[-1], 3), "warmup": warmup, "reps": reps,
           "flops": flops}
    if flops > 0:
        out["gflops"] = round(flops / (median * 1e6), 2)
    # The peak RSS before the sgemm below adds its buffers; the GEMM-heavy rows
    # measure the sgemm peak in this process, right after the row.
    out["peak_rss_mib"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)
    if flops > 0 and args.row != "sgemm_1024":
        out["sgemm_gflops"] = round(sgemm_gflops(), 2)
    out["torch"] = torch.__version__
    out.update(blas_info())
    out["allocator"] = "jemalloc" if loaded_libraries("libjemalloc") else "glibc malloc"
    out["malloc_conf"] = os.environ.get("MALLOC_CONF", "")
    out["openblas_coretype_env"] = os.environ.get("OPENBLAS_CORETYPE", "")
    out["omp_num_threads_env"] = os.environ.get("OMP_NUM_THREADS", "")
    print(json.dumps(out))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
