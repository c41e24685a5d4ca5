#pragma once
// A run's configuration, read from YAML (configs/*.yaml). A file may name a `base:` file (relative to
// itself) whose keys it overrides. Every key is checked: an unknown key, a wrong type or an impossible
// value is a ConfigError that names the file, the key and what is allowed.
#include <map>
#include <stdexcept>
#include <string>

#include "models/initialisation.h"
#include "ragrasp/label_assignment.h"
#include "ragrasp/label_weighting.h"
#include "ragrasp/lr_schedule.h"
#include "ragrasp/mixed_precision.h"

namespace ragrasp {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Architecture { kRagt2, kRagt3, kRast, kRara };

struct ModelConfig {
  std::string name;  // e.g. "RAGT-3/3"
  Architecture architecture = Architecture::kRagt3;
  int anchors = 3;            // k
  double anchor_w = 85.72;    // at input_size
  double anchor_h = 19.15;
  int input_size = 416;       // a multiple of 32
  double dropout = 0.1;
  std::string pretrained;     // ImageNet MobileViT-S checkpoint for the backbone, optional
  // The initial weights of a fresh build (models/initialisation.h): pytorch (LibTorch's layer defaults) or
  // zero_residual.
  models::Initialisation init = models::Initialisation::kPytorch;
  std::map<std::string, int> head;  // architecture-specific widths (see configs/WIDTHS.md)
};

struct OptimizerConfig {
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.99, eps = 1e-8, weight_decay = 0.01;
  double clip_grad_norm = 0;  // > 0: the gradients' global L2 norm is clipped to this before each step
};

struct TrainConfig {
  int batch_size = 80;
  int epochs = 30;
  double lambda_pos = 2.0, lambda_neg = 0.024, lambda_reg = 10.0;
  OptimizerConfig optimizer;
  LrSchedule schedule;  // the paper's: constant, no warm-up
  unsigned seed = 42;
  // > 0: the run evaluates and saves an exponential moving average of the weights with this decay
  // (ragrasp/weight_average.h); 0, the paper's: the weights themselves.
  double ema_decay = 0;
  // The training forward pass under autocast (ragrasp/mixed_precision.h): fp32 (the paper's), bf16 (CPU or
  // GPU), fp16 (GPU only). The test scores after each epoch are computed in fp32.
  Precision precision = Precision::kFloat32;
  // The first fp32_epochs epochs run in fp32 whatever `precision` says. From scratch the net first sits at a
  // constant output; the main job's fp32 run leaves it in epoch 3, none of seven bf16 runs had by then.
  int fp32_epochs = 0;
  LabelWeighting label_weights;  // off unless the config turns it on
  // The label an anchor keeps when several fall on it (ragrasp/label_assignment.h): last (the
  // authors'), central or nearest.
  LabelAssignment assignment = LabelAssignment::kLast;
};

struct Config {
  std::string path;  // the file it was read from
  ModelConfig model;
  TrainConfig train;
};

Config load_config(const std::string& path);

std::string architecture_name(Architecture a);
std::string initialisation_name(models::Initialisation init);
std::string assignment_name(LabelAssignment assignment);
// The head keys each architecture accepts, with their defaults.
const std::map<std::string, int>& head_defaults(Architecture a);
// Grid cells per side at an input size: input / stride.
int grid_size(const ModelConfig& model);
int stride_of(Architecture a);

}  // namespace ragrasp
