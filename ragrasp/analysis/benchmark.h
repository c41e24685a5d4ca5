#pragma once
// `ragrasp bench`: how fast a model runs here. Inference images/s and latency (median, 95th percentile) at
// each batch size along each inference path (ragrasp/deploy/inference_engine.h), each path's largest difference
// from the eager output on the same input, training images/s at one batch size (the step `ragrasp train` runs
// with the config: ragrasp/train/train_step.h), and what the data pipeline (decode, online augmentation, tensor
// conversion) costs per image beside it. Figures only: nothing here passes or fails on time.
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ragrasp/analysis/op_profile.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/inference_engine.h"

namespace ragrasp {

struct BenchOptions {
  std::vector<int> batches = {1, 8};
  // "eager", "eager-optimized", "torchscript", and "eager-default": the eager model at LibTorch's own thread
  // count (what a program that sets none gets; 1 with Debian's LibTorch on a 2-core machine). "PATH:PRECISION"
  // runs that path in another precision than `inference.precision` ("torchscript:int8"); a precision the device
  // cannot run (bf16 on a CPU without bf16 instructions, int8 on a GPU or off the torchscript path), its own or
  // `inference.precision`, is left out with a line saying why.
  std::vector<std::string> paths = {"eager-default",    "eager",           "eager-optimized", "torchscript",
                                    "torchscript:bf16", "torchscript:int8"};
  // Device, precision, channels-last (the path is each of `paths`). int8 calibrates on `inference.calibration`,
  // or on the benchmark's synthetic training scenes when it names no image (random weights).
  InferenceOptions inference;
  int threads = 0;           // torch's intra-op threads; 0: one per hardware thread
  double min_seconds = 3.0;  // each row runs about this long and at least min_iterations, after warm-up
                             // (the paths of one batch size take turns, one pass each)
  int min_iterations = 3;
  int max_iterations = 200;
  int warmup = 1;
  int train_batch = 8;   // 0: no training measurement
  int train_steps = 3;   // timed, after two warm-up steps
  std::string data;      // prepared set or raw NBMOD tree for the data pipeline; empty: a few synthetic scenes
  int data_images = 16;  // timed through the data pipeline
  int profile_top = 0;   // > 0: profile every path at batch 1, and the training step, and keep their largest operators
  int peak_size = 2048;  // side of the square float matrix product that measures the machine's peak; 0: none
  std::uint64_t seed = 42;
};

struct BenchRow {
  std::string path;
  int batch = 0;
  double images_per_s = 0, latency_ms_p50 = 0, latency_ms_p95 = 0;
  int iterations = 0;
  double max_abs_diff = 0;  // largest |raw - eager raw| on the same input
};

struct BenchReport {
  std::string model;
  ImageSize input;
  int threads = 0;
  int default_threads = 0;    // LibTorch's own, before ragrasp set `threads`
  double macs_per_image = 0;  // convolutions, linear layers and attention products (ragrasp/analysis/model_info.h)
  std::string device, precision;
  std::vector<BenchRow> rows;
  std::map<std::string, std::string> descriptions;  // path -> what it does
  int train_batch = 0;
  std::string train_precision;  // of the timed training step (the config's, or its CPU fallback)
  double train_images_per_s = 0, train_ms_per_step = 0;
  double data_ms_per_image = 0;
  std::string data;
  // Multiply-adds per second of one large float matrix product (torch::mm, `threads` threads): the practical
  // peak of this machine, against which the model's GMAC/s are put.
  double peak_gmacs_per_s = 0;
  int peak_size = 0;
  std::map<std::string, std::vector<OperatorTime>> profiles;  // path -> operators by self time
  // With a profile: a training step's phases (ragrasp/train/train_step.h, step_phase) in step order, with
  // their total times, and its largest operators by self time; per step.
  std::vector<OperatorTime> train_phases, train_operators;
};

// A name of BenchOptions::paths: "torchscript:int8" -> {"torchscript", int8}; "eager" -> {"eager", none}.
// Throws std::invalid_argument naming an unknown path or precision.
struct BenchPath {
  std::string path;
  std::optional<Precision> precision;
};
BenchPath parse_bench_path(const std::string& name);

// `weights`: any file load_weights takes; empty: random weights (seeded; BatchNorm statistics randomised
// too, so that folding does real work). Progress goes to `log`.
BenchReport run_benchmark(const Config& config, const std::string& weights, const BenchOptions& options,
                          std::ostream& log);

// {"model", "input", "rows": [{"path", "batch", "images_per_s", "latency_ms_p50", "latency_ms_p95",
// "iterations", "max_abs_diff"}], "train_images_per_s", "data_ms_per_image", ...}
nlohmann::ordered_json bench_json(const BenchReport& report);
// The rows as a Markdown table, then the training and data lines (and the profiles, when taken).
std::string bench_table(const BenchReport& report);

}  // namespace ragrasp
