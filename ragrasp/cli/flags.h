#pragma once
// The flags that several verbs share, spelt and checked the same way in each: --device and --threads (every
// verb that runs a model), --path, --precision, --channels-last (detect, evaluate, bench, serve), and the
// grasp selection (detect, serve, export --nms). Their defaults are the fast ones: the GPU when there is one,
// a torch thread per hardware thread, the optimised TorchScript path, float32, channels-last where it pays;
// and for the grasps what a robot wants: up to 10 distinct grasps at least 0.5 confident.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/inference_engine.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/runtime/device.h"

namespace ragrasp::cli {

// The ranges of numeric flags: a value outside is refused with the flag's name before any work starts.
// (CLI::Range lets NaN through; these do not.)
inline CLI::Validator in_range(double lo, double hi) {
  const std::string description =
      hi == std::numeric_limits<double>::max() ? fmt::format("at least {}", lo) : fmt::format("from {} to {}", lo, hi);
  return CLI::Validator(
      [lo, hi, description](std::string& text) -> std::string {
        double value = 0;
        try {
          std::size_t used = 0;
          value = std::stod(text, &used);
          if (used != text.size()) return "'" + text + "' is not a number";
        } catch (const std::exception&) {
          return "'" + text + "' is not a number";
        }
        if (!std::isfinite(value) || value < lo || value > hi) return "'" + text + "' is not allowed: " + description;
        return "";
      },
      description);
}
inline CLI::Validator at_least(double lo) { return in_range(lo, std::numeric_limits<double>::max()); }

// A flag's check that its value is one of the names in E's table (ragrasp/core/choices.h), or one of `extra`.
template <typename E>
CLI::Validator choice_check(std::vector<std::string> extra = {}) {
  for (const Choice<E>& c : choice_names(E{})) extra.emplace_back(c.name);
  return CLI::IsMember(extra);
}
inline const CLI::Validator kInputSizeRange(
    [](std::string& text) -> std::string {
      const std::optional<ImageSize> size = parse_input_size(text);
      if (size && valid_input_size(*size)) return "";
      return "'" + text + "' is not allowed: " + kInputSizeRule;
    },
    kInputSizeRule);
// --input-size N (a square) or WxH, into `size`.
inline CLI::Option* add_input_size_option(CLI::App* cmd, ImageSize& size, const std::string& description) {
  return cmd
      ->add_option_function<std::string>(
          "--input-size", [&size](const std::string& text) { size = *parse_input_size(text); }, description)
      ->check(kInputSizeRange);
}

struct DeviceFlags {
  std::string device = "auto";
  int threads = 0;

  void add_to(CLI::App* cmd) {
    cmd->add_option("--device", device, kDeviceHelp)->capture_default_str();
    cmd->add_option("--threads", threads, "torch threads, up to 4 per hardware thread; 0: one per hardware thread")
        ->check(in_range(0, max_torch_threads()))
        ->capture_default_str();
  }

  // Parses --device and sets torch's thread count (std::invalid_argument names a bad value).
  torch::Device apply() const {
    const torch::Device d = parse_device(device);
    try {
      configure_torch_threads(threads);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--threads: ") + e.what());
    }
    return d;
  }
};

// --flip-average / --no-flip-average into `flip_average`; neither: unset, the model's own (model.flip_average).
inline void add_flip_average_flags(CLI::App* cmd, std::optional<bool>& flip_average) {
  auto* on = cmd->add_flag_callback(
      "--flip-average", [&flip_average] { flip_average = true; },
      "Average each image's output with those of its three flips (four passes an image; ragrasp's, not the "
      "paper's); default: the config's model.flip_average");
  auto* off = cmd->add_flag_callback(
      "--no-flip-average", [&flip_average] { flip_average = false; }, "One pass an image, whatever the config says");
  on->excludes(off);
}

inline constexpr const char* kCalibrateHelp =
    "int8: calibrate on these images (a folder, or a prepared set's training images); default: the training "
    "images of the checkpoint's run";

struct InferenceFlags {
  std::string path = "torchscript";
  std::string precision = "fp32";
  std::string channels_last = "auto";
  std::string calibrate;  // int8: a folder of images or a prepared set; empty: the run's training images
  std::optional<bool> flip_average;
  DeviceFlags runtime;
  std::vector<std::string> names;  // the flags add_to registered, as a command line spells them

  // Registers the flags on `cmd`; with_path false leaves out --path and the flip flags (bench measures every
  // path, one pass an image).
  void add_to(CLI::App* cmd, bool with_path = true) {
    const std::size_t before = cmd->get_options().size();
    if (with_path) add_flip_average_flags(cmd, flip_average);
    if (with_path)
      cmd->add_option("--path", path, "Inference path: " + choice_list<InferencePath>())->capture_default_str();
    runtime.add_to(cmd);
    cmd->add_option("--precision", precision,
                    "fp32; bf16 (a GPU, or a CPU with AVX512-BF16 / AMX); fp16 (GPU); int8 (CPU, torchscript path)")
        ->capture_default_str();
    cmd->add_option("--calibrate", calibrate, kCalibrateHelp);
    cmd->add_option("--channels-last", channels_last, "auto (GPU, and eager-optimized on the CPU), on, off")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    const auto options = cmd->get_options();
    for (std::size_t i = before; i < options.size(); ++i) names.push_back(options[i]->get_name());
  }

  // Parses the flags (std::invalid_argument names a bad value) and sets torch's thread count. `weights` (a
  // checkpoint or run folder; empty: random weights) is what int8 calibrates for; without_calibration leaves
  // the calibration for the caller to choose. Flip averaging: the flags', else `model`'s.
  InferenceOptions options(const std::string& weights = "", bool with_calibration = true,
                           const ModelConfig& model = {}) const {
    InferenceOptions o;
    o.flip_average = flip_average.value_or(model.flip_average);
    o.path = parse_choice<InferencePath>(path, "inference path");
    o.device = runtime.apply();
    o.precision = parse_choice<Precision>(precision, "precision");
    o.channels_last = channels_last == "auto" ? -1 : channels_last == "on" ? 1 : 0;
    if (o.precision == Precision::kInt8 && with_calibration) o.calibration = calibration_for(weights, calibrate);
    return o;
  }
};

// --nms-iou and --nms-angle: when a grasp counts as a copy of a more confident one.
inline void add_nms_flags(CLI::App* cmd, NmsOptions& nms) {
  cmd->add_option("--nms-iou", nms.iou, "NMS: a grasp overlapping a more confident one by this rotated IoU or more ...")
      ->check(in_range(0.001, 1))
      ->capture_default_str();
  cmd->add_option("--nms-angle", nms.angle_deg, "... and within this many degrees of its angle is dropped")
      ->check(in_range(0, 90))
      ->capture_default_str();
}

// --max-grasps, --min-confidence, the NMS flags and --no-nms: which grasps an image yields.
struct GraspFlags {
  DetectOptions detect = [] {
    DetectOptions d;
    d.nms.max_grasps = 10;
    d.nms.min_confidence = 0.5;
    return d;
  }();
  bool no_nms = false;

  // with_no_nms false leaves out --no-nms (an archive with NMS built in always suppresses).
  void add_to(CLI::App* cmd, bool with_no_nms = true) {
    cmd->add_option("--max-grasps", detect.nms.max_grasps, "At most this many grasps an image, N >= 1")
        ->check(at_least(1))
        ->capture_default_str();
    cmd->add_option("--min-confidence", detect.nms.min_confidence, "Only grasps at least this confident, 0 to 1")
        ->check(in_range(0, 1))
        ->capture_default_str();
    add_nms_flags(cmd, detect.nms);
    if (with_no_nms)
      cmd->add_flag("--no-nms", no_nms, "No suppression: the --max-grasps most confident boxes (the authors' top-k)");
  }

  DetectOptions options() const {
    DetectOptions d = detect;
    d.suppress = !no_nms;
    return d;
  }
};

}  // namespace ragrasp::cli
