#pragma once
// Running a GraspNet for inference along one of three paths, all equal to the eager model within 1e-4 in
// float32:
//   eager            the torch::nn model as trained (eval mode, inference mode)
//   eager-optimized  a copy with BatchNorm folded into the convolutions (ragrasp/batchnorm_folding.h),
//                    channels-last, denormals flushed, mixed precision on request (autocast, GPU)
//   torchscript      traced and frozen (ragrasp/torchscript_export.h), then torch::jit::optimize_for_inference:
//                    on the CPU the convolutions, linear layers and the elementwise ops between them run in
//                    oneDNN's blocked layout with prepacked weights (SiLU is rewritten as x * sigmoid(x)
//                    first, which oneDNN groups can hold, so that a conv-BN-SiLU chain stays in one group)
// The torchscript path is the default of detect, evaluate and the example deployment; `ragrasp bench`
// measures all three.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include <memory>
#include <string>

#include "models/grasp_net.h"
#include "ragrasp/anchor_coder.h"
#include "ragrasp/config.h"
#include "ragrasp/mixed_precision.h"

namespace ragrasp {

enum class InferencePath { kEager, kEagerOptimized, kTorchScript };

// "eager", "eager-optimized", "torchscript"; parse_inference_path throws std::invalid_argument naming what
// is allowed.
const char* inference_path_name(InferencePath path);
InferencePath parse_inference_path(const std::string& name);

// CUDA when LibTorch has it and a GPU is present, else the CPU.
torch::Device default_inference_device();
// "auto" (default_inference_device), "cpu", "cuda", "cuda:1"...; throws std::invalid_argument on a CUDA
// device without CUDA.
torch::Device parse_device(const std::string& name);

// torch's intra-op threads: `threads` when positive, else one per hardware thread (LibTorch's own default
// can be lower). Returns the count in force.
int configure_torch_threads(int threads = 0);
// LibTorch's own intra-op thread count, as it was before configure_torch_threads first changed it (1 with
// Debian's LibTorch on this 2-core machine: the count a program that sets none runs with).
int libtorch_default_threads();

struct InferenceOptions {
  InferencePath path = InferencePath::kTorchScript;
  torch::Device device = torch::kCPU;
  // fp16 / bf16 (GPU only): autocast on the eager paths; the whole traced model in that type on the
  // torchscript path. Outputs are float32 either way.
  Precision precision = Precision::kFloat32;
  // -1: where it pays (on a GPU; on the CPU for eager-optimized only, since the torchscript path's oneDNN
  // groups have a blocked layout of their own), 0: off, 1: on.
  int channels_last = -1;
};

class InferenceEngine {
 public:
  // `net` holds the weights (any device). The eager path runs it as it is (put in eval mode, moved to the
  // device); the other paths work on copies and leave it unchanged. Throws std::invalid_argument on an
  // option the device cannot run (fp16 on the CPU).
  InferenceEngine(const ModelConfig& config, models::GraspNet net, const AnchorConfig& anchors,
                  const InferenceOptions& options = {});
  ~InferenceEngine();
  InferenceEngine(const InferenceEngine&) = delete;
  InferenceEngine& operator=(const InferenceEngine&) = delete;

  // The raw head output [N, 6k, Hg, Wg], float32 on the engine's device, of model-ready images [N, 3, S, S]
  // (any device). The torchscript path takes S = the config's input size only.
  torch::Tensor raw(const torch::Tensor& images);
  // decode(raw(images)): [N, Hg*Wg*k, 6].
  torch::Tensor decoded(const torch::Tensor& images);

  const InferenceOptions& options() const { return options_; }
  const torch::Device& device() const { return options_.device; }
  bool channels_last() const { return channels_last_; }
  // One line: path, what it does, precision, device, threads.
  std::string description() const;

 private:
  torch::Tensor prepare_input(const torch::Tensor& images) const;

  InferenceOptions options_;
  AnchorConfig anchors_;
  int input_size_ = 0;
  bool channels_last_ = false;
  models::GraspNet net_{nullptr};  // eager paths
  std::unique_ptr<torch::jit::Module> script_;
  std::string what_;
};

}  // namespace ragrasp
