#pragma once
// The inference flags that detect, evaluate, bench and export share: --path, --device, --precision,
// --channels-last, --threads. Their defaults are the fast ones: the optimised TorchScript path, the GPU when
// there is one, float32, channels-last where it pays, a torch thread per hardware thread.
#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "ragrasp/inference_engine.h"

namespace ragrasp::cli {

struct InferenceFlags {
  std::string path = "torchscript";
  std::string device = "auto";
  std::string precision = "fp32";
  std::string channels_last = "auto";
  int threads = 0;

  // Registers the flags on `cmd`; with_path false leaves out --path (bench measures every path).
  void add_to(CLI::App* cmd, bool with_path = true) {
    if (with_path)
      cmd->add_option("--path", path, "Inference path: torchscript (optimised), eager-optimized, eager")
          ->capture_default_str();
    cmd->add_option("--device", device, "auto (the GPU when there is one), cpu, cuda, cuda:N")->capture_default_str();
    cmd->add_option("--precision", precision, "fp32, or on a GPU fp16 / bf16 (mixed precision)")->capture_default_str();
    cmd->add_option("--channels-last", channels_last, "auto (GPU, and eager-optimized on the CPU), on, off")->capture_default_str();
    cmd->add_option("--threads", threads, "torch threads; 0: one per hardware thread")->capture_default_str();
  }

  // Parses the flags (std::invalid_argument names a bad value) and sets torch's thread count.
  InferenceOptions options() const {
    InferenceOptions o;
    o.path = parse_inference_path(path);
    o.device = parse_device(device);
    o.precision = parse_precision(precision);
    if (channels_last == "auto") o.channels_last = -1;
    else if (channels_last == "on") o.channels_last = 1;
    else if (channels_last == "off") o.channels_last = 0;
    else throw std::invalid_argument("--channels-last: '" + channels_last + "' (allowed: auto, on, off)");
    configure_torch_threads(threads);
    return o;
  }
};

}  // namespace ragrasp::cli
