#pragma once
// Running a GraspNet for inference along one of three paths, all equal to the eager model within 1e-4 in
// float32:
//   eager            the torch::nn model as trained (eval mode, inference mode)
//   eager-optimized  a copy with BatchNorm folded into the convolutions (ragrasp/deploy/batchnorm_folding.h),
//                    channels-last, denormals flushed, mixed precision on request (autocast, GPU)
//   torchscript      traced and frozen (ragrasp/deploy/torchscript_export.h), then torch::jit::optimize_for_inference:
//                    on the CPU the convolutions, linear layers and the elementwise ops between them run in
//                    oneDNN's blocked layout with prepacked weights (SiLU is rewritten as x * sigmoid(x)
//                    first, which oneDNN groups can hold, so that a conv-BN-SiLU chain stays in one group).
//                    In int8 (CPU only) the graph is quantised instead (ragrasp/deploy/int8_quantization.h).
// The torchscript path is the default of detect, evaluate and the example deployment; `ragrasp bench`
// measures all three.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include <array>
#include <memory>
#include <string>

#include "models/grasp_net.h"
#include "ragrasp/core/choices.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/int8_calibration.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

enum class InferencePath { kEager, kEagerOptimized, kTorchScript };
constexpr std::array<Choice<InferencePath>, 3> choice_names(InferencePath) {
  return {{{InferencePath::kEager, "eager"},
           {InferencePath::kEagerOptimized, "eager-optimized"},
           {InferencePath::kTorchScript, "torchscript"}}};
}

struct InferenceOptions {
  InferencePath path = InferencePath::kTorchScript;
  torch::Device device = torch::kCPU;
  // fp16 (GPU) / bf16 (GPU, or a CPU with bf16 instructions: ragrasp/runtime/mixed_precision.h precision_for
  // says why another CPU stays in fp32): autocast on the eager paths; the whole traced model in that type on
  // the torchscript path. int8: the quantised torchscript path on the CPU, calibrated on `calibration`.
  // Outputs are float32 in every case.
  Precision precision = Precision::kFloat32;
  Int8Calibration calibration;
  // -1: where it pays (on a GPU; on the CPU for eager-optimized and bf16, since the fp32 torchscript path's
  // oneDNN groups have a blocked layout of their own), 0: off, 1: on.
  int channels_last = -1;
  // Each image's output is the mean of its four flips' (ragrasp/ram/flip_average.h), on every path: four
  // passes per image, one batch of 4N.
  bool flip_average = false;
};

// Whether `path` runs int8: only the torchscript path holds the quantised graph.
inline bool runs_int8(InferencePath path) { return path == InferencePath::kTorchScript; }

class InferenceEngine {
 public:
  // `net` holds the weights (any device). The eager path runs it as it is (put in eval mode, moved to the
  // device); the other paths work on copies and leave it unchanged. Throws std::invalid_argument on an
  // option the device cannot run (fp16 on the CPU, int8 on a GPU or off the torchscript path).
  InferenceEngine(const ModelConfig& config, models::GraspNet net, const AnchorConfig& anchors,
                  const InferenceOptions& options = {});
  ~InferenceEngine();
  InferenceEngine(const InferenceEngine&) = delete;
  InferenceEngine& operator=(const InferenceEngine&) = delete;

  // The raw head output [N, 6k, Hg, Wg], float32 on the engine's device, of model-ready images [N, 3, S, S]
  // (any device), averaged over the flips with options().flip_average. The torchscript path takes S = the
  // config's input size only.
  torch::Tensor raw(const torch::Tensor& images);
  // decode(raw(images)): [N, Hg*Wg*k, 6].
  torch::Tensor decoded(const torch::Tensor& images);

  // The options as they run: `precision` is what precision_for chose.
  const InferenceOptions& options() const { return options_; }
  const torch::Device& device() const { return options_.device; }
  bool channels_last() const { return channels_last_; }
  // One line: path, what it does, precision (and why it is not the one asked for), device, threads.
  std::string description() const;

 private:
  torch::Tensor prepare_input(const torch::Tensor& images) const;
  torch::Tensor single_pass(const torch::Tensor& images);

  InferenceOptions options_;
  AnchorConfig anchors_;
  ImageSize input_size_;
  bool channels_last_ = false;
  models::GraspNet net_{nullptr};  // eager paths
  std::unique_ptr<torch::jit::Module> script_;
  std::string what_;
  std::string precision_fallback_;
};

}  // namespace ragrasp
