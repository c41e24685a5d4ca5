#pragma once
// ragrasp's own checkpoint of a run: weights, optimiser state, epoch, the resolved config and the anchor
// size, in one LibTorch archive written atomically (a crash or a full disk mid-write leaves the previous file
// intact), with a checksum of each set of weights that loading verifies.
#include <optional>
#include <string>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

struct CheckpointMeta {
  int64_t format = 0;        // of the file (read only; a file of format 2 or later carries checksums of its weights)
  std::string model;         // the config's model name, e.g. "RAGT-3/3"
  std::string architecture;  // ragt2, ragt3, rast, rara
  int anchors = 0;
  ImageSize input_size;
  double anchor_w = 0, anchor_h = 0;
  int epoch = 0;             // epochs completed
  double best_accuracy = 0;  // best mean accuracy so far on the images that choose best.ckpt
  std::string config_yaml;   // the resolved config of the run
};

// The fields a config decides (model, architecture, anchors, input size, anchor size, resolved YAML);
// epoch and best accuracy are left for the caller.
CheckpointMeta checkpoint_meta_of(const Config& config);

bool is_ragrasp_checkpoint(const std::string& path);

// `net` holds the weights to use (evaluate, export); `training`, when given, the raw weights that a resumed
// run continues from, when `net` holds their moving average (train.ema_decay).
void save_checkpoint(const std::string& path, models::GraspNet& net, torch::optim::Optimizer* optimizer,
                     const CheckpointMeta& meta, models::GraspNet* training = nullptr);

// Reads the metadata only.
CheckpointMeta read_checkpoint_meta(const std::string& path);

// The config a checkpoint was trained with: the run's config.yaml beside it when there is one, else the copy
// inside it (Config::path is then the checkpoint's).
Config checkpoint_config(const std::string& path);

// The anchors that a weights file was trained with, for the model of `model`: a ragrasp checkpoint records
// its anchor size; for other files (the authors' state dict, an ImageNet backbone) it is the config's.
// detect, evaluate, export, explain and similarity all take their anchors from here.
AnchorConfig anchors_of_weights(const ModelConfig& model, const std::string& weights);

// Loads weights (and the optimiser state when `optimizer` is given: a checkpoint without one, a best.ckpt, is
// refused, since a resume would restart AdamW's moments without a word). `expected_model`, when not empty, must
// equal the checkpoint's model name: a checkpoint of another model is refused with both names. `training`,
// when given, receives the raw weights saved beside an average; a checkpoint without them is refused.
CheckpointMeta load_checkpoint(const std::string& path, models::GraspNet& net, torch::optim::Optimizer* optimizer,
                               const std::string& expected_model, models::GraspNet* training = nullptr);

}  // namespace ragrasp
