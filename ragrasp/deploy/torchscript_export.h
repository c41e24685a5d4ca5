#pragma once
// TorchScript from the C++ frontend (docs/deployment.md). There is no torch.jit.script for torch::nn
// modules, so a GraspNet is traced: a torch::jit::Module mirrors the net's module tree and holds its
// parameters and buffers under the same names (`backbone.conv_1.block.conv.weight`, ...), the tracer reads
// them as attributes of that `self`, and the traced graph becomes its `forward`. Freezing then inlines the
// weights as constants, folds every BatchNorm into its convolution and drops the dropouts.
//
// A traced graph takes any batch size but only the input size it was traced at: sizes read while tracing
// (MobileViT's patches, the resizes, the position code) are constants of the graph.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include <functional>
#include <optional>
#include <string>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp_nms.h"
#include "ragrasp/deploy/int8_calibration.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

// What an archive says about itself: the extra file `ragrasp.json` of the archive (Python:
// torch.jit.load(path, _extra_files={"ragrasp.json": ""})).
struct ArchiveInfo {
  std::string model;  // e.g. "RAGT-3/3"; empty for an archive that ragrasp did not write
  ImageSize input_size;
  int anchors = 0, stride = 0;
  double anchor_w = 0, anchor_h = 0;
  bool decoded =
      false;  // forward returns [N, Hg*Wg*k, 6] (confidence, cx, cy, w, h, theta_deg); else raw [N, 6k, Hg, Wg]
  bool frozen = false;  // weights are constants (BatchNorm folded); else attributes under the eager names
  std::string weights;  // the file the weights came from
  Precision precision = Precision::kFloat32;  // fp32, or int8: quantised (ragrasp/deploy/int8_quantization.h)
  std::string calibration;                    // int8: the images its activation ranges came from
  std::string int8_key;                       // int8: int8_key of the weights and images it was calibrated from
  // Set when forward returns the selected grasps [N, max_grasps, 6] (ragrasp/deploy/torchscript_nms.h).
  std::optional<NmsOptions> selection;
  // forward runs each image with its three flips and averages the raw outputs before anything else
  // (ragrasp/ram/flip_average.h): four passes an image.
  bool flip_average = false;
};
inline constexpr const char* kArchiveInfoFile = "ragrasp.json";

// Traces `net` in eval mode on a [1, 3, H, W] input (anchors.input_size) without gradients; the
// module's forward(images) returns the raw head output, or with `decode` the decoded boxes. The net's
// training mode and requires_grad flags are left as they were; its tensors are shared, not copied.
torch::jit::Module trace_grasp_net(models::GraspNet& net, const AnchorConfig& anchors, bool decode);

// `fn` traced without gradients on `example` into a module of its own, `__torch__.ragrasp.<name>`, whose
// forward takes one tensor called `input_name`: a tensor function as a part of an archive.
torch::jit::Module traced_function(const std::string& name, const std::string& input_name, const torch::Tensor& example,
                                   const std::function<torch::Tensor(const torch::Tensor&)>& fn);

// A module whose forward(images) is raw_net's raw output averaged over each image's four flips: the views
// (flip_views) as one batch of 4N through raw_net, then average_flip_views. Any batch size.
torch::jit::Module with_flip_averaging(const torch::jit::Module& raw_net, const AnchorConfig& anchors);

// A module whose forward(images) returns decode(net(images), anchors): the decoded boxes [N, Hg*Wg*k, 6] of
// a raw-output module (a quantised or a flip-averaging one), traced from ragrasp::decode.
torch::jit::Module with_decoding(const torch::jit::Module& raw_net, const AnchorConfig& anchors);

// torch::jit::freeze: the weights become constants, BatchNorms fold into the convolutions; then SiLU is
// written as x * sigmoid(x) (rewrite_silu). The result serialises (torch::jit::optimize_for_inference's oneDNN
// form does not: apply that after loading).
torch::jit::Module freeze_grasp_module(const torch::jit::Module& traced);

// oneDNN groups (torch::jit::optimize_for_inference on the CPU) hold convolutions, linear layers, add, mul,
// sigmoid and relu, but not SiLU: each conv-BN-SiLU would leave oneDNN's blocked layout and come back. As
// x * sigmoid(x) the chain stays in one group (the same function, to float rounding).
void rewrite_silu(const std::shared_ptr<torch::jit::Graph>& graph);

// Writes `module` with `info` as its extra file through a temporary file in the same folder and a
// rename. Throws std::runtime_error naming `path` when the folder is missing or not writable.
void save_archive(const torch::jit::Module& module, const ArchiveInfo& info, const std::string& path);

// Loads any TorchScript archive (its ragrasp.json into `info` when there is one). Throws
// std::runtime_error naming `path` when it is missing or not a TorchScript archive.
torch::jit::Module load_archive(const std::string& path, ArchiveInfo* info = nullptr,
                                std::optional<torch::Device> device = std::nullopt);

std::string archive_info_json(const ArchiveInfo& info);
// An archive's description of a model and its anchors (the other fields at their defaults).
ArchiveInfo archive_info_of(const std::string& model, const AnchorConfig& anchors);

// How far `got` is from `want`, for decoded boxes (pixels up to the input size, degrees): the largest absolute
// difference over max(|want|, 1), so that large coordinates are compared relative to their size.
double max_relative_difference(const torch::Tensor& got, const torch::Tensor& want);
ArchiveInfo parse_archive_info(const std::string& json, const std::string& path);

struct ExportOptions {
  bool decode = false;  // forward returns decoded boxes
  bool freeze = true;   // false: weights stay attributes under the eager names, BatchNorms unfolded
  // forward returns each image's grasps after confidence filtering and rotated NMS (implies decode).
  std::optional<NmsOptions> selection;
  bool flip_average = false;  // forward averages each image's output over its flips (model.flip_average)
  // int8: the graph quantised (ragrasp/deploy/int8_quantization.h) after calibration on `calibration`'s images
  // (always frozen). fp32 otherwise; fp16 / bf16 archives are not written (InferenceEngine traces the model in
  // that type itself).
  Precision precision = Precision::kFloat32;
  Int8Calibration calibration;
};

// `ragrasp export`: builds the config's model, loads `weights` (any kind load_weights takes), traces,
// freezes and saves it to `out`. Returns what was written. An int8 archive takes the calibrated graph kept
// beside the checkpoint when it matches (calibrated_int8), and `calibration_kept` says whether it did.
ArchiveInfo export_archive(const Config& config, const std::string& weights, const std::string& out,
                           const ExportOptions& options, bool* calibration_kept = nullptr);

}  // namespace ragrasp
