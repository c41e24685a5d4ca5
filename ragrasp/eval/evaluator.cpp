#include "ragrasp/eval/evaluator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "datasets/grasp_drawing.h"
#include "datasets/nbmod_reader.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/even_spread.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/io/run_record.h"
#include "ragrasp/io/run_split.h"
#include "ragrasp/ram/flip_average.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

constexpr int kDrawnSize = 416;  // small model inputs are enlarged to this for the detection images

Grasp scaled(Grasp g, double f) {
  g.cx *= f, g.cy *= f, g.w *= f, g.h *= f;
  return g;
}

}  // namespace

namespace {

// The raw outputs that `forward` gives for a batch of model-ready images, each [N, 6k, Hg, Wg].
using RawForwards = std::function<std::vector<torch::Tensor>(const torch::Tensor& images)>;

// out[j][i]: the most confident grasp of sample i by forward's output j (of `outputs`).
std::vector<std::vector<Detection>> best_detections_of(const RawForwards& forward, std::size_t outputs,
                                                       const std::vector<PreparedSample>& samples,
                                                       const AnchorConfig& anchors, const EvalOptions& options) {
  std::vector<std::vector<Detection>> out(outputs, std::vector<Detection>(samples.size()));
  if (samples.empty()) return out;
  BatchOptions batch_options;
  batch_options.batch_size = options.batch_size;
  batch_options.shuffle = false;
  batch_options.workers = options.workers;
  GraspBatches batches(samples, batch_options);
  torch::NoGradGuard no_grad;
  batches.start_epoch(0);
  while (auto batch = batches.next()) {
    const std::vector<torch::Tensor> raw = forward(batch->images);
    for (std::size_t j = 0; j < outputs; ++j) {
      const torch::Tensor decoded = decode(raw[j], anchors).cpu();
      for (std::size_t i = 0; i < batch->indices.size(); ++i)
        out[j][batch->indices[i]] = select_detections(decoded[static_cast<int64_t>(i)], 1).front();
    }
  }
  return out;
}

}  // namespace

std::vector<Detection> best_detections(const RawForward& forward, const std::vector<PreparedSample>& samples,
                                       const AnchorConfig& anchors, const EvalOptions& options) {
  const RawForwards one = [&](const torch::Tensor& images) { return std::vector<torch::Tensor>{forward(images)}; };
  return best_detections_of(one, 1, samples, anchors, options).front();
}

std::vector<Detection> best_detections(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                       const AnchorConfig& anchors, const EvalOptions& options) {
  net->eval();
  const torch::Device device = options.inference.device;
  const RawForward single = [&](const torch::Tensor& images) { return net->forward(images.to(device)); };
  if (!options.flip_average.value_or(false)) return best_detections(single, samples, anchors, options);
  return best_detections(
      [&](const torch::Tensor& images) { return flip_averaged_raw(single, images.to(device), anchors.anchors); },
      samples, anchors, options);
}

FlipAveragedDetections flip_averaged_detections(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const EvalOptions& options) {
  net->eval();
  const RawForwards both = [&](const torch::Tensor& images) {
    const torch::Tensor raw = net->forward(flip_views(images.to(options.inference.device)));
    return std::vector<torch::Tensor>{average_flip_views(raw, anchors.anchors), raw.narrow(0, 0, images.size(0))};
  };
  std::vector<std::vector<Detection>> out = best_detections_of(both, 2, samples, anchors, options);
  return {std::move(out[0]), std::move(out[1])};
}

namespace {

MetricAccumulator score(const std::vector<Detection>& best, const std::vector<PreparedSample>& samples) {
  MetricAccumulator metric;
  for (std::size_t i = 0; i < samples.size(); ++i)
    metric.add(best[i].grasp, samples[i].grasps, subset_code(samples[i].subset));
  return metric;
}

}  // namespace

MetricAccumulator evaluate_model(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                 const AnchorConfig& anchors, const EvalOptions& options) {
  return score(best_detections(net, samples, anchors, options), samples);
}

FlipAveragedScores evaluate_model_flip_averaged(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const EvalOptions& options) {
  const FlipAveragedDetections best = flip_averaged_detections(net, samples, anchors, options);
  return {score(best.averaged, samples), score(best.single_pass, samples)};
}

std::vector<std::string> write_detection_images(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const std::string& dir, int count,
                                                const EvalOptions& options) {
  const std::vector<PreparedSample> picked = spread_evenly(samples, count);
  const std::vector<Detection> best = best_detections(net, picked, anchors, options);
  fs::create_directories(dir);
  std::vector<std::string> written;
  const GraspStyle label_style{{150, 150, 150}, {150, 150, 150}, 1};
  for (std::size_t i = 0; i < picked.size(); ++i) {
    const PreparedSample& s = picked[i];
    cv::Mat image = read_image(s.image_path);
    const double f = std::max(1.0, std::ceil(static_cast<double>(kDrawnSize) / image.cols));
    if (f > 1) cv::resize(image, image, {}, f, f, cv::INTER_LINEAR);
    for (const Grasp& g : s.grasps) draw_grasp(image, scaled(g, f), label_style);
    draw_grasp(image, scaled(best[i].grasp, f));
    const bool correct = is_correct(best[i].grasp, s.grasps);
    const std::string caption = fmt::format("{} {} conf {:.2f} {}", subset_code(s.subset), s.stem, best[i].confidence,
                                            correct ? "correct" : "wrong");
    int baseline = 0;
    const cv::Size text = cv::getTextSize(caption, cv::FONT_HERSHEY_SIMPLEX, 0.55, 1, &baseline);
    cv::rectangle(image, cv::Rect(4, 4, text.width + 8, text.height + baseline + 8), cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::putText(image, caption, {8, 8 + text.height}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
                correct ? cv::Scalar(0, 140, 0) : cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
    const std::string path = (fs::path(dir) / fmt::format("{}_{}.png", s.subset, s.stem)).string();
    write_image(path, image);
    written.push_back(path);
  }
  return written;
}

std::string checkpoint_of_run(const std::string& run_or_file) {
  const std::string checkpoint =
      fs::is_directory(run_or_file) ? (fs::path(run_or_file) / "best.ckpt").string() : run_or_file;
  if (!fs::is_regular_file(checkpoint)) throw std::runtime_error(fmt::format("{}: no such checkpoint", checkpoint));
  return checkpoint;
}

CheckpointEvaluation evaluate_checkpoint(const std::string& run_or_file, const std::string& data,
                                         const EvalOptions& options, bool whole_set) {
  const bool is_run = fs::is_directory(run_or_file);
  CheckpointEvaluation out;
  out.checkpoint = options.raw_weights && is_run ? checkpoint_of_run((fs::path(run_or_file) / "last.ckpt").string())
                                                 : checkpoint_of_run(run_or_file);
  const CheckpointMeta meta = read_checkpoint_meta(out.checkpoint);
  const Config config = checkpoint_config(out.checkpoint);
  out.data = data;
  std::optional<RunRecord> record;  // the run's own data: its own test images
  if (out.data.empty()) {
    const fs::path run = is_run ? fs::path(run_or_file) : fs::path(out.checkpoint).parent_path();
    record = read_run_record(run.string());
    out.data = record->data;
  }
  const PreparedDataset set = load_prepared(out.data);
  if (set.info.input_size != config.model.input_size)
    throw std::runtime_error(fmt::format("{}: prepared at {} px, but {} takes {} px", out.data,
                                         input_size_name(set.info.input_size), out.checkpoint,
                                         input_size_name(config.model.input_size)));
  models::GraspNet net = build_model(config.model);
  if (options.raw_weights) {
    models::GraspNet average = build_model(config.model);
    load_checkpoint(out.checkpoint, average, nullptr, config.model.name, &net);
  } else {
    load_checkpoint(out.checkpoint, net, nullptr, config.model.name);
  }
  out.raw_weights = options.raw_weights;
  out.model = meta.model;
  out.epoch = meta.epoch;
  // The anchors the model was trained with (recorded in the checkpoint), whatever the evaluation set's mean.
  const AnchorConfig anchors = anchors_of_weights(config.model, out.checkpoint);
  InferenceOptions inference = options.inference;
  inference.flip_average = options.flip_average.value_or(config.model.flip_average);
  InferenceEngine engine(config.model, net, anchors, inference);
  out.engine = engine.description();
  out.precision = engine.options().precision;
  out.flip_average = inference.flip_average;
  const std::vector<PreparedSample> images = whole_set ? set.all()
                                             : record  ? split_for_run(set, *record).test
                                                       : set.test;
  out.images = whole_set ? "every image" : record ? "the run's test images" : "the test images";
  out.best = best_detections([&](const torch::Tensor& x) { return engine.raw(x); }, images, anchors, options);
  out.metric = score(out.best, images);
  return out;
}

}  // namespace ragrasp
