#include "ragrasp/analysis/benchmark.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>

#include "datasets/prepare.h"
#include "ragrasp/analysis/model_info.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/int8_quantization.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "ragrasp/train/train_step.h"
#include "ragrasp/train/training_data.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The q-quantile (0..1) of sorted values, interpolated between neighbours.
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const double at = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (at - static_cast<double>(lo));
}

void synchronize(const torch::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize();
}

// GMAC/s of an n x n by n x n float product: the best of a few runs of at least a quarter second each.
double matmul_gmacs_per_s(int n, const torch::Device& device) {
  const auto a = torch::rand({n, n}, torch::TensorOptions(device)), b = torch::rand({n, n}, a.options());
  auto c = torch::mm(a, b);  // warm-up: thread pool, BLAS buffers
  synchronize(device);
  const double macs = std::pow(static_cast<double>(n), 3);
  double best = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const auto start = Clock::now();
    int runs = 0;
    do {
      torch::mm_out(c, a, b);
      synchronize(device);
      ++runs;
    } while (ms_since(start) < 250);
    best = std::max(best, runs * macs / (ms_since(start) / 1000.0) / 1e9);
  }
  return best;
}

// A prepared set for the data pipeline and the training batch: the user's, or a few synthetic scenes in a
// temporary folder, with the preparation's lock beside them (removed again by the destructor).
class BenchData {
 public:
  BenchData(const Config& config, const BenchOptions& o, std::ostream& log) {
    if (o.data.empty()) {
      temp_ = fs::temp_directory_path() / fmt::format("ragrasp-bench-{}", getpid());
      SyntheticDefault synthetic;
      synthetic.root = (temp_ / "scenes").string();
      synthetic.sss_images = synthetic.nss_images = std::max(2, (o.data_images + 1) / 2);
      synthetic.test_per_subset = 1;
      synthetic.seed = static_cast<unsigned>(o.seed);
      root_ = resolve_training_data("", config.model.input_size, log, synthetic);
    } else {
      root_ = resolve_training_data(o.data, config.model.input_size, log);
    }
    set_ = load_prepared(root_);
    if (set_.train.empty()) throw std::runtime_error(fmt::format("{}: no training images", root_));
  }
  ~BenchData() {
    std::error_code ignored;
    if (!temp_.empty()) fs::remove_all(temp_, ignored);
  }
  BenchData(const BenchData&) = delete;
  BenchData& operator=(const BenchData&) = delete;

  const std::string& root() const { return root_; }
  // `n` training samples, the set's cycled as often as needed.
  std::vector<PreparedSample> samples(int n) const {
    std::vector<PreparedSample> out;
    for (int i = 0; i < n; ++i) out.push_back(set_.train[static_cast<std::size_t>(i) % set_.train.size()]);
    return out;
  }

 private:
  fs::path temp_;
  std::string root_;
  PreparedDataset set_;
};

// Decoding, online augmentation and conversion to a tensor, one image after another on this thread: what
// a data worker does per image.
double data_ms_per_image(const BenchData& data, const BenchOptions& o, const Config& config) {
  const ImageSize input_size = config.model.input_size;
  const std::vector<PreparedSample> samples = data.samples(std::max(o.data_images, 1));
  const AugmentConfig augment = online_augmentation(config.train.transforms);
  torch::Tensor buffer = torch::empty({3, input_size.height, input_size.width});
  // One untimed pass warms the page cache, as a training epoch after the first would find it.
  for (const auto& s : samples) {
    std::mt19937_64 rng = sample_rng(o.seed, 0, 0);
    load_sample(s, nullptr, rng);
  }
  double total = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::mt19937_64 rng = sample_rng(o.seed, 1, i);
    const auto t = Clock::now();
    const AugmentSample s = load_sample(samples[i], &augment, rng);
    write_image_tensor(s.image, buffer);
    total += ms_since(t);
  }
  return total / static_cast<double>(samples.size());
}

// The training step that `ragrasp train` runs with this config (ragrasp/train/train_step.h), timed at one
// batch size on one batch of the data, in the configured precision at the model's input size (an epoch after
// train.fp32_epochs and train.progressive's).
// With o.profile_top, two more steps run under the profiler into `report`'s train_phases and train_operators.
std::vector<double> training_step_ms(const Config& config, models::GraspNet& weights, const BenchData& data,
                                     const BenchOptions& o, const torch::Device& device, BenchReport& report,
                                     std::ostream& log) {
  models::GraspNet net = clone_model(config.model, weights);
  models::GraspNet average{nullptr};
  if (config.train.ema_decay > 0) average = clone_model(config.model, weights);
  net->train();
  BatchOptions batch_options;
  batch_options.batch_size = o.train_batch;
  batch_options.shuffle = false;
  batch_options.augment = online_augmentation(config.train.transforms);
  GraspBatches batches(data.samples(o.train_batch), batch_options);
  batches.start_epoch(1);
  Batch batch = *batches.next();
  batch.images = batch.images.to(device);
  TrainStep step(config, net, average, device, /*steps_per_epoch=*/1);
  const int epoch = std::max(config.train.fp32_epochs, config.train.progressive.epochs) + 1;
  std::vector<double> ms;
  // The first steps grow autograd's and the optimiser's buffers (and fault them in): they do not count.
  constexpr int kWarmup = 2;
  for (int i = 1 - kWarmup; i <= o.train_steps; ++i) {
    const auto t = Clock::now();
    step.run(batch, epoch, std::max(i, 0));
    synchronize(device);
    if (i > 0) ms.push_back(ms_since(t));
    log << fmt::format("  training step {}/{} at batch {}: {:.0f} ms{}\n", i, o.train_steps, o.train_batch, ms_since(t),
                       i <= 0 ? " (warm-up)" : "");
  }
  if (o.profile_top > 0) {
    std::int64_t next = o.train_steps;
    const std::vector<OperatorTime> ops = profile_operators([&] { step.run(batch, epoch, ++next); }, 2);
    const auto is_phase = [](const OperatorTime& op) {
      return std::find(step_phase::kAll.begin(), step_phase::kAll.end(), op.name) != step_phase::kAll.end();
    };
    for (const char* name : step_phase::kAll) {
      const auto it = std::find_if(ops.begin(), ops.end(), [&](const OperatorTime& op) { return op.name == name; });
      if (it != ops.end()) report.train_phases.push_back(*it);
    }
    for (const OperatorTime& op : ops)
      if (!is_phase(op) && static_cast<int>(report.train_operators.size()) < o.profile_top)
        report.train_operators.push_back(op);
  }
  return ms;
}

}  // namespace

BenchPath parse_bench_path(const std::string& name) {
  const auto colon = name.find(':');
  BenchPath out{name.substr(0, colon), std::nullopt};
  if (out.path != "eager-default") parse_choice<InferencePath>(out.path, "inference path");
  if (colon != std::string::npos)
    out.precision = parse_choice<Precision>(name.substr(colon + 1), "precision of " + name);
  return out;
}

BenchReport run_benchmark(const Config& config, const std::string& weights, const BenchOptions& o, std::ostream& log) {
  BenchReport report;
  report.model = config.model.name;
  report.input = config.model.input_size;
  // LibTorch's own thread count, before ragrasp chose one: what a plain eager program gets.
  const int default_threads = libtorch_default_threads();
  report.default_threads = default_threads;
  report.threads = configure_torch_threads(o.threads);
  const torch::Device device = o.inference.device;
  report.device = device.str();
  report.precision = name_of(o.inference.precision);
  const ImageSize size = config.model.input_size;

  torch::manual_seed(o.seed);
  models::GraspNet net = build_model(config.model);
  if (weights.empty()) {
    randomize_batchnorms(*net, o.seed);
  } else {
    if (!fs::is_regular_file(weights)) throw std::runtime_error(fmt::format("{}: no such weights file", weights));
    load_weights(net, weights, config.model.name);
  }
  net->eval();
  const AnchorConfig anchors = anchors_of_weights(config.model, weights);
  const MacCount macs = count_macs(net, size);
  report.macs_per_image = static_cast<double>(macs.counted() + macs.attention);
  log << fmt::format("bench: {} at {} px, {} threads, {}, {}, weights: {}\n", report.model, input_size_name(size),
                     report.threads, report.device, report.precision, weights.empty() ? "random" : weights);

  // The same inputs for every path; the eager outputs are the reference.
  std::map<int, torch::Tensor> inputs, reference;
  torch::manual_seed(o.seed + 1);
  for (int b : o.batches) inputs[b] = torch::rand({b, 3, size.height, size.width});
  {
    InferenceOptions eager = o.inference;
    eager.path = InferencePath::kEager;
    eager.precision = Precision::kFloat32;
    eager.channels_last = 0;
    InferenceEngine engine(config.model, clone_model(config.model, net), anchors, eager);
    for (int b : o.batches) reference[b] = engine.raw(inputs[b]).cpu();
  }

  // Every path is built first; then each batch size runs the paths in turn, one forward pass each round, so
  // that a change in the machine's load (other jobs) falls on all of them alike.
  // "eager-default" is the eager model at LibTorch's own thread count, as a program that sets nothing runs it.
  std::vector<std::unique_ptr<InferenceEngine>> engines;
  std::vector<std::string> names;
  std::vector<int> threads;
  std::unique_ptr<BenchData> calibration_data;  // random weights: int8 calibrates on synthetic scenes
  for (const std::string& name : o.paths) {
    InferenceOptions options = o.inference;
    const BenchPath parsed = parse_bench_path(name);
    const bool plain = parsed.path == "eager-default";
    options.path = plain ? InferencePath::kEager : parse_choice<InferencePath>(parsed.path, "inference path");
    if (parsed.precision) options.precision = *parsed.precision;
    // Whether this path runs here in its precision (its own, or --precision's): else a line says why not.
    std::string why;
    try {
      const PrecisionChoice choice = precision_for(options.precision, device);
      if (choice.precision != options.precision) why = choice.fallback;
    } catch (const std::invalid_argument& e) {
      why = e.what();
    }
    if (options.precision == Precision::kInt8 && why.empty() && !runs_int8(options.path))
      why = fmt::format("int8 runs on the {} path only", name_of(InferencePath::kTorchScript));
    if (options.precision == Precision::kInt8 && why.empty()) select_int8_engine(&why);
    if (!why.empty()) {
      log << fmt::format("  {}: not measured: {}\n", name, why);
      continue;
    }
    if (options.precision == Precision::kInt8 && options.calibration.images.empty()) {
      if (!calibration_data) calibration_data = std::make_unique<BenchData>(config, o, log);
      for (const PreparedSample& s : calibration_data->samples(kCalibrationImages))
        options.calibration.images.push_back(s.image_path);
      options.calibration.source =
          fmt::format("{} training images of {} (the ranges do not change the speed)", kCalibrationImages,
                      o.data.empty() ? "synthetic scenes" : calibration_data->root());
    }
    const auto built = Clock::now();
    engines.push_back(std::make_unique<InferenceEngine>(config.model, net, anchors, options));
    names.push_back(name);
    threads.push_back(plain ? default_threads : report.threads);
    std::string what = engines.back()->description();
    if (plain)
      what = fmt::format("{} at LibTorch's default of {} threads", what.substr(0, what.rfind(';')), default_threads);
    report.descriptions[name] = what;
    log << fmt::format("  {} (ready in {:.1f} s): {}\n", name, ms_since(built) / 1000.0, what);
  }
  const auto run = [&](std::size_t e, const torch::Tensor& x) {
    if (threads[e] != report.threads) torch::set_num_threads(threads[e]);
    torch::Tensor out = engines[e]->raw(x);
    if (threads[e] != report.threads) torch::set_num_threads(report.threads);
    return out;
  };
  for (int b : o.batches) {
    const torch::Tensor& x = inputs[b];
    std::vector<torch::Tensor> outputs(engines.size());
    std::vector<std::vector<double>> ms(engines.size());
    for (int w = 0; w < o.warmup; ++w)
      for (std::size_t e = 0; e < engines.size(); ++e) outputs[e] = run(e, x);
    synchronize(device);
    const auto start = Clock::now();
    for (int round = 0;; ++round) {
      const bool enough = round >= std::max(o.min_iterations, 1) &&
                          ms_since(start) >= 1000.0 * o.min_seconds * static_cast<double>(engines.size());
      if (enough || round >= o.max_iterations) break;
      for (std::size_t e = 0; e < engines.size(); ++e) {
        const auto t = Clock::now();
        outputs[e] = run(e, x);
        synchronize(device);
        ms[e].push_back(ms_since(t));
      }
    }
    for (std::size_t e = 0; e < engines.size(); ++e) {
      BenchRow row;
      row.path = names[e];
      row.batch = b;
      row.iterations = static_cast<int>(ms[e].size());
      double sum = 0;
      for (double m : ms[e]) sum += m;
      row.images_per_s = sum > 0 ? 1000.0 * b * static_cast<double>(ms[e].size()) / sum : 0;
      std::sort(ms[e].begin(), ms[e].end());
      row.latency_ms_p50 = quantile(ms[e], 0.5);
      row.latency_ms_p95 = quantile(ms[e], 0.95);
      row.max_abs_diff = (outputs[e].cpu() - reference[b]).abs().max().item<double>();
      log << fmt::format("  {} batch {}: {:.2f} images/s, median {:.1f} ms, {} runs, max |diff| vs eager {:.2e}\n",
                         row.path, b, row.images_per_s, row.latency_ms_p50, row.iterations, row.max_abs_diff);
      report.rows.push_back(row);
    }
  }
  if (o.profile_top > 0) {
    const torch::Tensor x = torch::rand({1, 3, size.height, size.width});
    for (std::size_t e = 0; e < engines.size(); ++e) {
      run(e, x);
      std::vector<OperatorTime> ops = profile_operators([&] { run(e, x); }, 3);
      if (static_cast<int>(ops.size()) > o.profile_top) ops.resize(o.profile_top);
      report.profiles[names[e]] = ops;
    }
  }
  engines.clear();
  if (o.peak_size > 0) {
    report.peak_size = o.peak_size;
    report.peak_gmacs_per_s = matmul_gmacs_per_s(o.peak_size, device);
    log << fmt::format("  peak: a {0}x{0} float matrix product at {1:.1f} GMAC/s\n", o.peak_size,
                       report.peak_gmacs_per_s);
  }
  std::stable_sort(report.rows.begin(), report.rows.end(),
                   [](const BenchRow& a, const BenchRow& b) { return a.batch < b.batch; });

  if (o.train_batch > 0 || o.data_images > 0) {
    const BenchData data(config, o, log);
    report.data = o.data.empty() ? "synthetic scenes" : data.root();
    if (o.data_images > 0) report.data_ms_per_image = data_ms_per_image(data, o, config);
    if (o.train_batch > 0) {
      report.train_batch = o.train_batch;
      Config train_config = config;
      const PrecisionChoice precision = precision_for(config.train.precision, device);
      train_config.train.precision = precision.precision;
      report.train_precision = name_of(precision.precision);
      if (!precision.fallback.empty()) log << "  train.precision: " << precision.fallback << "\n";
      std::vector<double> ms = training_step_ms(train_config, net, data, o, device, report, log);
      std::sort(ms.begin(), ms.end());
      report.train_ms_per_step = quantile(ms, 0.5);
      report.train_images_per_s = report.train_ms_per_step > 0 ? 1000.0 * o.train_batch / report.train_ms_per_step : 0;
    }
  }
  return report;
}

namespace {

nlohmann::ordered_json operators_json(const std::vector<OperatorTime>& ops) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const OperatorTime& op : ops)
    list.push_back({{"name", op.name}, {"self_ms", op.self_ms}, {"total_ms", op.total_ms}, {"calls", op.calls}});
  return list;
}

// Operators by self time as a Markdown table.
std::string operators_table(const std::vector<OperatorTime>& ops) {
  std::string out = "| operator | self ms | calls |\n|---|---:|---:|\n";
  for (const OperatorTime& op : ops) out += fmt::format("| {} | {:.2f} | {:.0f} |\n", op.name, op.self_ms, op.calls);
  return out;
}

}  // namespace

nlohmann::ordered_json bench_json(const BenchReport& r) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const BenchRow& row : r.rows)
    rows.push_back({{"path", row.path},
                    {"batch", row.batch},
                    {"images_per_s", row.images_per_s},
                    {"latency_ms_p50", row.latency_ms_p50},
                    {"latency_ms_p95", row.latency_ms_p95},
                    {"iterations", row.iterations},
                    {"max_abs_diff", row.max_abs_diff}});
  nlohmann::ordered_json out = {{"model", r.model},
                                {"input", r.input},
                                {"rows", rows},
                                {"train_images_per_s", r.train_images_per_s},
                                {"data_ms_per_image", r.data_ms_per_image},
                                {"train_batch", r.train_batch},
                                {"train_ms_per_step", r.train_ms_per_step},
                                {"train_precision", r.train_precision},
                                {"macs_per_image", r.macs_per_image},
                                {"peak_gmacs_per_s", r.peak_gmacs_per_s},
                                {"peak_matmul_size", r.peak_size},
                                {"threads", r.threads},
                                {"libtorch_default_threads", r.default_threads},
                                {"device", r.device},
                                {"precision", r.precision},
                                {"data", r.data},
                                {"paths", r.descriptions}};
  if (!r.profiles.empty()) {
    nlohmann::ordered_json profiles = nlohmann::ordered_json::object();
    for (const auto& [path, ops] : r.profiles) profiles[path] = operators_json(ops);
    out["profiles"] = profiles;
  }
  if (!r.train_phases.empty()) {
    out["train_profile"] = {{"phases", operators_json(r.train_phases)},
                            {"operators", operators_json(r.train_operators)}};
  }
  return out;
}

std::string bench_table(const BenchReport& r) {
  std::string out = fmt::format(
      "{} at {} px, {} threads, {}, {}; {:.2f} GMACs per image (convolutions, linear layers and "
      "attention products)\n\n",
      r.model, input_size_name(r.input), r.threads, r.device, r.precision, r.macs_per_image / 1e9);
  const bool peak = r.peak_gmacs_per_s > 0;
  out += fmt::format(
      "| path | batch | images/s | latency p50 ms | latency p95 ms | runs | GMAC/s |{} max abs diff vs eager |\n",
      peak ? " % of peak |" : "");
  out += fmt::format("|---|---:|---:|---:|---:|---:|---:|{}---:|\n", peak ? "---:|" : "");
  std::map<int, double> eager;
  for (const BenchRow& row : r.rows)
    if (row.path == "eager") eager[row.batch] = row.images_per_s;
  for (const BenchRow& row : r.rows) {
    std::string speed = fmt::format("{:.2f}", row.images_per_s);
    if (row.path != "eager" && eager.count(row.batch) && eager[row.batch] > 0)
      speed += fmt::format(" ({:.2f}x)", row.images_per_s / eager[row.batch]);
    const double gmacs = row.images_per_s * r.macs_per_image / 1e9;
    const std::string share = peak ? fmt::format(" {:.0f} |", 100 * gmacs / r.peak_gmacs_per_s) : "";
    out += fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | {} | {:.1f} |{} {:.1e} |\n", row.path, row.batch, speed,
                       row.latency_ms_p50, row.latency_ms_p95, row.iterations, gmacs, share, row.max_abs_diff);
  }
  out += "\n";
  if (peak)
    out += fmt::format("peak: a {0}x{0} float matrix product (torch::mm) runs at {1:.1f} GMAC/s here\n", r.peak_size,
                       r.peak_gmacs_per_s);
  if (r.train_batch > 0)
    out += fmt::format(
        "training at batch {} (the config's step, {}): {:.2f} images/s ({:.0f} ms per step, {:.1f} ms per image)\n",
        r.train_batch, r.train_precision, r.train_images_per_s, r.train_ms_per_step,
        r.train_ms_per_step / r.train_batch);
  if (r.data_ms_per_image > 0) {
    out += fmt::format("data pipeline (decode, online augmentation, to tensor; {}): {:.2f} ms per image", r.data,
                       r.data_ms_per_image);
    if (r.train_ms_per_step > 0)
      out += fmt::format(" = {:.2f} % of a training step's time per image",
                         100.0 * r.data_ms_per_image / (r.train_ms_per_step / r.train_batch));
    out += "\n";
  }
  for (const auto& [path, ops] : r.profiles) {
    out += fmt::format("\nlargest operators, {} at batch 1 (self time per forward pass):\n", path);
    out += operators_table(ops);
  }
  if (!r.train_phases.empty()) {
    out +=
        fmt::format("\na training step at batch {} ({}), by phase (ms per step):\n", r.train_batch, r.train_precision);
    out += "| phase | ms | share of the phases |\n|---|---:|---:|\n";
    double sum = 0;
    for (const OperatorTime& op : r.train_phases) sum += op.total_ms;
    for (const OperatorTime& op : r.train_phases)
      out += fmt::format("| {} | {:.1f} | {:.1f} % |\n", op.name, op.total_ms, sum > 0 ? 100 * op.total_ms / sum : 0.0);
    out += "\nlargest operators of a training step (self time per step):\n" + operators_table(r.train_operators);
  }
  return out;
}

}  // namespace ragrasp
