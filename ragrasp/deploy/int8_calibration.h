#pragma once
// The images an int8 model is calibrated on, and the calibrated graph kept beside the checkpoint
// (ragrasp/deploy/int8_quantization.h). By default a run's checkpoint is calibrated on the run's own training
// images, never on its test images; `--calibrate DIR` names others.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

// Images the activation ranges are observed on (spread evenly over the source's list).
inline constexpr int kCalibrationImages = 32;

struct Int8Calibration {
  std::vector<std::string> images;  // image files, letterboxed to the model's input size
  std::string source;               // what they are, e.g. "32 of the 5,100 training images of runs/rast-9-1"
  // The calibrated archive kept between runs, beside the checkpoint (best.ckpt -> best.int8.pt); reused while
  // it was made from the same weights and images (int8_key), else written again. Empty: none kept.
  std::string cache;
};

// `dir`: a prepared set (its training images) or a folder of images. Empty: the training images of the run
// that `weights` (a run folder or a checkpoint in one) belongs to, as its run.json and split say. Throws
// std::invalid_argument saying to pass --calibrate DIR when neither names any image, std::runtime_error
// naming a bad folder.
Int8Calibration calibration_for(const std::string& weights, const std::string& dir);

// Each image read, letterboxed to `input_size` and made a model input [1, 3, H, W]. Throws std::runtime_error
// naming an unreadable file.
std::vector<torch::Tensor> calibration_tensors(const Int8Calibration& calibration, ImageSize input_size);

// The int8 module of `net` (quantise_int8) calibrated on `calibration`: read from calibration.cache when that
// holds this net calibrated on these images, else quantised now and written there (atomically; a folder that
// cannot be written only means nothing is kept). `from_cache` says which.
torch::jit::Module calibrated_int8(const ModelConfig& config, models::GraspNet& net, const AnchorConfig& anchors,
                                   const Int8Calibration& calibration, bool* from_cache = nullptr);

}  // namespace ragrasp
