// bench_engine: one engine workload per invocation, one JSON line on stdout.
//
//   bench_engine --row NAME --threads T [--warmup W] [--reps R]
//
// Rows (bench/README.md describes each; bench/torch_bench.py runs the same
// work in PyTorch):
//   sgemm_1024           C = A B, 1024 x 1024 x 1024 (nn::gemm)
//   pointnet_train_step  PointNet forward on a tape, cross-entropy, backward,
//                        Adam step, zero grads; 32 objects x 512 points
//   pointnet_infer_scan  nn::PointNet::infer on a 70,000-point scan, 40 clusters
//   lstm_train_step      nn::FusionLstm::forward on a tape (T=100, B=32),
//                        cross-entropy over all steps, backward, Adam step
//   lstm_infer_cells     nn::FusionLstm::step for 200,000 cells at once
//   fusion_train_epoch   one epoch of train_fusion_epoch over 4,000 cell
//                        sequences with the small preset's lengths (or those of
//                        --observations FILE); --sequences-out FILE writes them
//                        and the batch plan for torch_bench.py; --pool P the
//                        length-bucketing pool (0: none); --padded the padded
//                        segments instead of the packed ones
//   detector_train_epoch an epoch of train_detector (40 mini-batches of 32
//                        simulated clusters of up to 64 points, augmented,
//                        Adam, a checkpoint), the epochs of one run, with the training's own thread
//                        choice when --adaptive is given (bench/run.sh's
//                        train_loaded rows run it beside a busy process)
//   --adaptive           fusion_train_epoch and detector_train_epoch choose
//                        each step's thread count (up to T) as the trainings
//                        do by default; otherwise every step runs T threads
//
// Each run is timed on its own; the median of the timed runs is reported. The
// peak RSS (getrusage) is the whole process's, so one row per process.
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/thread_governor.hpp"
#include "fusion_epoch_row.hpp"
#include "nn/gemm.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/models/pointnet.hpp"
#include "nn/optim.hpp"
#include "train/detector_training.hpp"
#include "train/synthetic_objects.hpp"

namespace nn = roctomap::nn;

namespace {

// --- shapes shared with torch_bench.py ---
constexpr int64_t kGemmN = 1024;
constexpr int64_t kTrainObjects = 32, kTrainPointsPerObject = 512;
constexpr int64_t kScanPoints = 70000, kScanClusters = 40;
constexpr int64_t kSeqLen = 100, kSeqBatch = 32;
constexpr int64_t kCells = 200000;
constexpr int64_t kClasses = 4;

// Cluster sizes of the inference scan: unequal, deterministic, summing to
// kScanPoints (weights 1 + (7k mod 13); the last cluster takes the remainder).
std::vector<int64_t> scan_cluster_sizes() {
  std::vector<int64_t> w(kScanClusters);
  int64_t total = 0;
  for (int64_t k = 0; k < kScanClusters; ++k) total += (w[k] = 1 + (7 * k) % 13);
  std::vector<int64_t> sizes(kScanClusters);
  int64_t used = 0;
  for (int64_t k = 0; k + 1 < kScanClusters; ++k) used += (sizes[k] = kScanPoints * w[k] / total);
  sizes.back() = kScanPoints - used;
  return sizes;
}

// FLOPs of the linear layers: 2 * rows * in * out per product.
double linear_flops(const std::vector<int64_t>& sizes, int64_t rows) {
  double f = 0;
  for (size_t i = 0; i + 1 < sizes.size(); ++i) f += 2.0 * rows * sizes[i] * sizes[i + 1];
  return f;
}

struct PointNetFlops {
  double forward = 0, input_grad = 0, weight_grad = 0;
};
// Forward, input-gradient and weight-gradient products of PointNet on N points
// in S segments. The first layer's input gradient is not computed (the points
// are constants on both sides).
PointNetFlops pointnet_flops(const nn::PointNetConfig& c, int64_t N, int64_t S) {
  const std::vector<int64_t> cls{c.object_mlp.back(), c.num_classes};
  PointNetFlops f;
  f.forward = linear_flops(c.point_mlp, N) + linear_flops(c.object_mlp, S) + linear_flops(cls, S);
  f.weight_grad = f.forward;
  f.input_grad = f.forward - 2.0 * N * c.point_mlp[0] * c.point_mlp[1];
  return f;
}

void fill_uniform(nn::Tensor& t, nn::Rng& rng) {
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = rng.uniform(-1.0f, 1.0f);
}

std::vector<int32_t> random_targets(int64_t n, nn::Rng& rng) {
  std::vector<int32_t> t(n);
  for (auto& v : t) v = static_cast<int32_t>(rng.below(kClasses));
  return t;
}

struct Workload {
  std::function<void()> run;
  // Instead of run: one run of that many epochs, returning each epoch's ms.
  std::function<std::vector<double>(int)> epochs;
  double flops = 0;  // per run; 0 when not counted
  int warmup = 3, reps = 10;
  std::string note;
};

double now_ms() {
  using namespace std::chrono;
  return duration<double, std::milli>(steady_clock::now().time_since_epoch()).count();
}

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// 1024^3 sgemm through nn::gemm: 3 warm-up + 10 timed runs, median GFLOP/s.
double sgemm_gflops() {
  const int64_t n = kGemmN;
  std::vector<float> a(n * n), b(n * n), c(n * n);
  nn::Rng rng(7);
  for (auto* v : {&a, &b})
    for (float& x : *v) x = rng.uniform(-1.0f, 1.0f);
  std::vector<double> ms;
  for (int i = 0; i < 13; ++i) {
    const double t0 = now_ms();
    nn::gemm(false, false, n, n, n, 1.0f, a.data(), n, b.data(), n, 0.0f, c.data(), n);
    if (i >= 3) ms.push_back(now_ms() - t0);
  }
  return 2.0 * n * n * n / (median_of(ms) * 1e6);
}

[[noreturn]] void usage(const char* msg) {
  std::fprintf(stderr,
               "bench_engine: %s\n"
               "usage: bench_engine --row NAME --threads T [--warmup W] [--reps R]\n"
               "       [--observations FILE] [--sequences-out FILE] [--pool P] [--padded]  (fusion_train_epoch)\n"
               "       [--adaptive]  (fusion_train_epoch, detector_train_epoch)\n"
               "rows: sgemm_1024 pointnet_train_step pointnet_infer_scan lstm_train_step lstm_infer_cells\n"
               "      fusion_train_epoch detector_train_epoch\n",
               msg);
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  roctomap::core::set_adaptive_threads(false);  // rows run at the thread count they name
  std::string row;
  int threads = 0, warmup = -1, reps = -1, pool = -1;
  bool padded = false, adaptive = false;
  std::string observations, sequences_out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--row") row = value();
    else if (a == "--threads") threads = std::stoi(value());
    else if (a == "--warmup") warmup = std::stoi(value());
    else if (a == "--reps") reps = std::stoi(value());
    else if (a == "--observations") observations = value();
    else if (a == "--sequences-out") sequences_out = value();
    else if (a == "--pool") pool = std::stoi(value());
    else if (a == "--padded") padded = true;
    else if (a == "--adaptive") adaptive = true;
    else if (a == "-h" || a == "--help") usage("help");
    else usage(("unknown argument " + a).c_str());
  }
  if (row.empty()) usage("--row is required");
  if (adaptive && row != "fusion_train_epoch" && row != "detector_train_epoch")
    usage("--adaptive applies to fusion_train_epoch and detector_train_epoch");
  // The trainings' configs take their thread choice from this switch.
  roctomap::core::set_adaptive_threads(adaptive);
  // The driver sets OMP_NUM_THREADS=T; --threads makes it explicit. Eigen's
  // products follow OpenMP's thread count.
  if (threads > 0) omp_set_num_threads(threads);

  nn::Rng rng(12345);
  Workload w;

  // State that lives across the runs of a workload.
  nn::ParamStore store;
  std::unique_ptr<nn::PointNet> pointnet;
  std::unique_ptr<nn::FusionLstm> lstm;
  std::unique_ptr<nn::Adam> adam;
  nn::Tensor A, B, C, x, h, c, probs, features;
  std::vector<int32_t> segment, targets;
  nn::Lstm::State state;
  nn::Tape tape;
  std::unique_ptr<fusion_bench::Row, fusion_bench::RowDeleter> fusion_row;
  std::vector<roctomap::ObjectSample> objects;
  roctomap::DetectorTrainConfig detector_cfg;
  std::filesystem::path scratch;

  if (row == "sgemm_1024") {
    const int64_t n = kGemmN;
    A = nn::Tensor::empty(nn::Shape{n, n});
    B = nn::Tensor::empty(nn::Shape{n, n});
    C = nn::Tensor::zeros(nn::Shape{n, n});
    fill_uniform(A, rng);
    fill_uniform(B, rng);
    w.run = [&] { nn::gemm(false, false, n, n, n, 1.0f, A.data(), n, B.data(), n, 0.0f, C.data(), n); };
    w.flops = 2.0 * n * n * n;
    w.warmup = 3;
    w.reps = 15;
  } else if (row == "pointnet_train_step") {
    pointnet = std::make_unique<nn::PointNet>(store);
    pointnet->init(rng);
    adam = std::make_unique<nn::Adam>(store, nn::AdamOptions{});
    const int64_t S = kTrainObjects, N = S * kTrainPointsPerObject;
    x = nn::Tensor::empty(nn::Shape{N, 3});
    fill_uniform(x, rng);
    segment.resize(N);
    for (int64_t r = 0; r < N; ++r) segment[r] = static_cast<int32_t>(r / kTrainPointsPerObject);
    targets = random_targets(S, rng);
    w.run = [&, S] {
      auto out = pointnet->forward(&tape, x, segment, S);
      nn::Var loss = nn::cross_entropy(out.logits, targets);
      tape.backward(loss);
      adam->step();
      store.zero_grad();
      tape.clear();
    };
    const PointNetFlops f = pointnet_flops(pointnet->config(), N, S);
    w.flops = f.forward + f.input_grad + f.weight_grad;
  } else if (row == "pointnet_infer_scan") {
    pointnet = std::make_unique<nn::PointNet>(store);
    pointnet->init(rng);
    const int64_t N = kScanPoints, S = kScanClusters;
    x = nn::Tensor::empty(nn::Shape{N, 3});
    fill_uniform(x, rng);
    segment.reserve(N);
    const std::vector<int64_t> sizes = scan_cluster_sizes();
    for (int64_t k = 0; k < S; ++k) segment.insert(segment.end(), sizes[k], static_cast<int32_t>(k));
    w.run = [&, S] { pointnet->infer(x, segment, S, &features, &probs); };
    w.flops = pointnet_flops(pointnet->config(), N, S).forward;
  } else if (row == "lstm_train_step") {
    lstm = std::make_unique<nn::FusionLstm>(store);
    lstm->init(rng);
    adam = std::make_unique<nn::Adam>(store, nn::AdamOptions{});
    const auto& cfg = lstm->config();
    x = nn::Tensor::empty(nn::Shape{kSeqLen, kSeqBatch, cfg.input});
    fill_uniform(x, rng);
    targets = random_targets(kSeqLen * kSeqBatch, rng);
    state = lstm->lstm().zero_state(kSeqBatch);
    w.run = [&] {
      // `state` is the carried, detached state of truncated BPTT.
      nn::Var logits = lstm->forward(&tape, x, state);
      nn::Var loss = nn::cross_entropy(logits, targets);
      tape.backward(loss);
      adam->step();
      store.zero_grad();
      tape.clear();
    };
  } else if (row == "lstm_infer_cells") {
    lstm = std::make_unique<nn::FusionLstm>(store);
    lstm->init(rng);
    const auto& cfg = lstm->config();
    x = nn::Tensor::empty(nn::Shape{kCells, cfg.input});
    h = nn::Tensor::empty(nn::Shape{cfg.num_layers, kCells, cfg.hidden});
    c = nn::Tensor::empty(nn::Shape{cfg.num_layers, kCells, cfg.hidden});
    probs = nn::Tensor::empty(nn::Shape{kCells, cfg.num_classes});
    fill_uniform(x, rng);
    fill_uniform(h, rng);
    fill_uniform(c, rng);
    w.run = [&] { lstm->step(x, h, c, probs); };
    w.warmup = 1;
    w.reps = 3;
  } else if (row == "fusion_train_epoch") {
    fusion_row = fusion_bench::make_row(observations, sequences_out, pool, !padded);
    std::fprintf(stderr, "%s\n", fusion_bench::describe(*fusion_row).c_str());
    w.run = [&] { fusion_bench::run_epoch(*fusion_row); };
    w.warmup = 1;
    w.reps = 3;
  } else if (row == "detector_train_epoch") {
    objects = roctomap::simulate_object_set(64, roctomap::SyntheticObjectConfig{}, /*seed=*/7);
    scratch = std::filesystem::temp_directory_path() / ("bench_detector_train_" + std::to_string(getpid()));
    detector_cfg.progress = false;
    detector_cfg.out_dir = scratch.string();
    // One run of warmup + reps epochs (the thread choice carries over from
    // epoch to epoch as in a real training); the times are its epochs'.
    w.epochs = [&](int epochs) {
      nn::ParamStore det_store;
      nn::PointNet model(det_store);
      nn::Rng init(3);
      model.init(init);
      detector_cfg.epochs = epochs;
      std::vector<double> ms;
      for (const roctomap::DetectorEpoch& e : roctomap::train_detector(model, objects, {}, detector_cfg))
        ms.push_back(1000.0 * e.seconds);
      return ms;
    };
    w.warmup = 1;
    w.reps = 3;
  } else {
    usage(("unknown row " + row).c_str());
  }
  if (warmup >= 0) w.warmup = warmup;
  if (reps > 0) w.reps = reps;

  std::vector<double> times;
  if (w.epochs) {
    const std::vector<double> all = w.epochs(w.warmup + w.reps);
    times.assign(all.begin() + std::min<size_t>(all.size(), w.warmup), all.end());
  } else {
    for (int i = 0; i < w.warmup; ++i) w.run();
    for (int i = 0; i < w.reps; ++i) {
      const double t0 = now_ms();
      w.run();
      times.push_back(now_ms() - t0);
    }
  }
  if (times.empty()) usage("no timed runs");
  if (!scratch.empty()) std::filesystem::remove_all(scratch);
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  const double median = median_of(times);
  const double rss = peak_rss_mib();  // before the sgemm below adds its buffers
  // The GEMM-heavy rows also measure the sgemm peak in this process, right
  // after the row, so that the fraction of peak sees the same machine state.
  const double peak = w.flops > 0 && row != "sgemm_1024" ? sgemm_gflops() : 0.0;

  std::printf("{\"bench\": \"%s\", \"side\": \"ours\", \"threads\": %d, \"omp_threads\": %d, "
              "\"eigen_threads\": %d, \"ms\": %.3f, \"min_ms\": %.3f, \"max_ms\": %.3f, "
              "\"warmup\": %d, \"reps\": %d, \"flops\": %.0f",
              row.c_str(), threads > 0 ? threads : omp_get_max_threads(), omp_get_max_threads(),
              Eigen::nbThreads(), median, sorted.front(), sorted.back(), w.warmup, w.reps, w.flops);
  if (w.flops > 0) std::printf(", \"gflops\": %.2f", w.flops / (median * 1e6));
  if (peak > 0) std::printf(", \"sgemm_gflops\": %.2f", peak);
  std::printf(", \"peak_rss_mib\": %.1f}\n", rss);
  return 0;
}
