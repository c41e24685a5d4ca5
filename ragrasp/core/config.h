#pragma once
// A run's configuration, read from YAML (configs/*.yaml; every key in docs/configuration.md). A file may name
// a `base:` file (relative to itself) whose keys it overrides. Every key is checked: an unknown key, a
// duplicate key, a wrong type or an impossible value is a ConfigError that names the file, the key and what
// is allowed. config_to_yaml writes a config back so that config_from_yaml reads the same values.
//
// The defaults here are the paper's (docs/method.md §4, §6): each default lives in this file only, and the
// anchor coder, the loss and the models take theirs from it.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"
#include "ragrasp/core/image_size.h"
#include "ragrasp/core/label_weighting.h"
#include "ragrasp/core/lr_schedule.h"
#include "ragrasp/core/transforms.h"

namespace ragrasp {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Architecture { kRagt2, kRagt3, kRast, kRara };
constexpr std::array<Choice<Architecture>, 4> choice_names(Architecture) {
  return {{{Architecture::kRagt2, "ragt2"},
           {Architecture::kRagt3, "ragt3"},
           {Architecture::kRast, "rast"},
           {Architecture::kRara, "rara"}}};
}

// The initial weights of a fresh build (models/initialisation.h).
enum class Initialisation { kPytorch, kAuthors, kZeroResidual };
constexpr std::array<Choice<Initialisation>, 3> choice_names(Initialisation) {
  return {{{Initialisation::kPytorch, "pytorch"},
           {Initialisation::kAuthors, "authors"},
           {Initialisation::kZeroResidual, "zero_residual"}}};
}

// What an epoch of online augmentation holds (ragrasp/io/grasp_batches.h): every training image in all eight
// of the authors' views (as it is and its seven transforms: the sample count and transforms of an epoch over
// their offline 8x set), or each image once in one view drawn at random (the same distribution, 1/8 of the
// steps).
enum class EpochViews { kAll, kOne };
constexpr std::array<Choice<EpochViews>, 2> choice_names(EpochViews) {
  return {{{EpochViews::kAll, "all"}, {EpochViews::kOne, "one"}}};
}

// Which label an anchor learns when several fall on it (the same cell and angle bin): the last in file order
// (the authors' code); the central one, whose targets tx, ty, ttheta are smallest in squares (the label
// nearest the middle of the cell and of the bin; the first of equals); or, at each step, the nearest one: the
// label the anchor's predicted offsets are closest to (least squared error over the five), as in a
// multiple-choice loss. File order is the annotator's, so the last label is an arbitrary one of the anchor's;
// the central one is a function of the geometry alone. Each is a correct answer for the rectangle metric, and
// the nearest one does not ask the net to tell which of them the geometry picks: in a cluttered scene the
// central free grasp depends on which of its neighbours an obstacle blocks. (ragrasp/ram/anchor_coder.h
// encodes the targets, ragrasp/ram/grasp_loss.h takes the nearest.)
enum class LabelAssignment { kLast, kCentral, kNearest };
constexpr std::array<Choice<LabelAssignment>, 3> choice_names(LabelAssignment) {
  return {{{LabelAssignment::kLast, "last"},
           {LabelAssignment::kCentral, "central"},
           {LabelAssignment::kNearest, "nearest"}}};
}

// The number type a forward pass computes in (ragrasp/runtime/mixed_precision.h). int8 is for inference only
// (ragrasp/deploy/int8_quantization.h): a training config refuses it.
enum class Precision { kFloat32, kFloat16, kBFloat16, kInt8 };
constexpr std::array<Choice<Precision>, 4> choice_names(Precision) {
  return {{{Precision::kFloat32, "fp32"},
           {Precision::kFloat16, "fp16"},
           {Precision::kBFloat16, "bf16"},
           {Precision::kInt8, "int8"}}};
}

// The paper's model input: 416 x 416 (docs/method.md §2).
inline constexpr int kPaperInputSize = 416;
// A model input's width and height: multiples of its largest stride, 32, from 64 (2 cells) to 4096 (128 cells,
// a 128x128 grid whose MobileViT attention alone would need tens of GB at batch 1). A config writes a square as
// one number (`input_size: 192`) and any other shape as [width, height] (`input_size: [256, 192]`, which fits a
// 4:3 camera image without padding).
inline constexpr int kMinInputSize = 64, kMaxInputSize = 4096;
inline bool valid_input_side(int side) { return side >= kMinInputSize && side <= kMaxInputSize && side % 32 == 0; }
inline bool valid_input_size(ImageSize size) { return valid_input_side(size.width) && valid_input_side(size.height); }
inline constexpr const char* kInputSizeRule =
    "a side N or a width x height (WxH, or [W, H] in a config), each a multiple of 32 from 64 to 4096";
inline constexpr ImageSize square_input(int side) { return ImageSize{side, side}; }
// An input size as configs and flags name it: "192" for a square, else "256x192" (width x height).
std::string input_size_name(ImageSize size);
// Reads "192" or "256x192" (or "256X192"); the size is not checked against the rules. nullopt when malformed.
std::optional<ImageSize> parse_input_size(const std::string& text);
// The most images a training step takes: 4096 at the paper's 416 px already needs hundreds of GB.
inline constexpr int kMaxBatchSize = 4096;
// NBMOD's anchor size at 416 px: the mean w and h of the authors' training labels (docs/method.md §3). A
// prepared set records its own, which a training run uses instead.
inline constexpr double kNbmodAnchorW = 85.72, kNbmodAnchorH = 19.15;
// Dropout after the transformers' attention and feed-forward blocks (docs/method.md §6). The MobileViT
// transformer has none between its feed-forward layers (ml-cvnets' ffn_dropout 0) nor on its attention weights.
inline constexpr double kAuthorsDropout = 0.1;

// Head widths by architecture (docs/method.md §6): RAGT-3's and RAST's are the authors'; the ones the paper
// leaves open (RAGT-2, RARA) are chosen in configs/WIDTHS.md. models/*_head.h default to these.
struct RagtWidths {
  int downsample1_hidden, downsample1_out, convset1_out;  // the stride-8 path (RAGT-3 only)
  int downsample2_hidden, downsample2_out, width, ffn_dim;
};
inline constexpr RagtWidths kRagt3Widths{192, 128, 120, 240, 160, 240, 480};
inline constexpr RagtWidths kRagt2Widths{0, 0, 0, 304, 256, 240, 480};
inline constexpr int kRastFfnDim = 432;
struct RaraWidths {
  int attention_hidden, sppf_pooled, sppf_fuse_kernel;
};
inline constexpr RaraWidths kRaraWidths{352, 288, 3};

struct ModelConfig {
  std::string name;  // e.g. "RAGT-3/3"
  Architecture architecture = Architecture::kRagt3;
  int anchors = 3;                                            // k
  double anchor_w = kNbmodAnchorW, anchor_h = kNbmodAnchorH;  // at input_size
  ImageSize input_size = square_input(kPaperInputSize);
  double dropout = kAuthorsDropout;
  std::string pretrained;  // ImageNet MobileViT-S checkpoint for the backbone, optional
  Initialisation init = Initialisation::kAuthors;
  // Predict each image as the mean of its four flips' outputs (ragrasp/ram/flip_average.h; docs/method.md §5.5):
  // what the trainer's test scores, evaluate, detect, serve and export do unless told otherwise. Off, the
  // paper's: one pass per image.
  bool flip_average = false;
  std::map<std::string, int> head;  // architecture-specific widths: the keys of head_defaults(architecture)
};

// lambda1..3 of the loss (docs/method.md §4, Table 1): positives' and negatives' confidence, the offsets; and
// ragrasp's optional fourth term, the ranking of each image's anchors (§4.4; 0, the paper's: off).
struct LossWeights {
  double pos = 2.0, neg = 0.024, reg = 10.0;
  double rank = 0.0;
};

// The authors' AdamW: torch's defaults (the paper's text prints beta2 0.99; docs/method.md §4.3).
struct OptimizerConfig {
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8, weight_decay = 0.01;
  double clip_grad_norm = 0;  // > 0: the gradients' global L2 norm is clipped to this before each step
};

// Progressive resizing: the first `epochs` epochs train at `input_size`, below the model's and of its shape
// (images resized, labels and anchors scaled alike), so that they take less time; validation, the test scores and the
// later epochs run at the model's size (docs/recipes.md). 0 epochs: every epoch at the model's size.
struct ProgressiveResize {
  ImageSize input_size = square_input(128);
  int epochs = 0;
};

struct TrainConfig {
  int batch_size = 80;
  int epochs = 30;
  LossWeights loss;  // keys lambda_pos, lambda_neg, lambda_reg, lambda_rank
  OptimizerConfig optimizer;
  LrSchedule schedule;  // the paper's: constant, no warm-up
  unsigned seed = 42;
  // > 0: the run evaluates and saves an exponential moving average of the weights with this decay
  // (ragrasp/train/weight_average.h); 0, the paper's: the weights themselves.
  double ema_decay = 0;
  // The training forward pass under autocast: fp32 (the paper's), bf16 (CPU with bf16 instructions, or GPU),
  // fp16 (GPU only). The validation scores after each epoch are computed in fp32.
  Precision precision = Precision::kFloat32;
  // The first fp32_epochs epochs run in fp32 whatever `precision` says (docs/recipes.md).
  int fp32_epochs = 0;
  ProgressiveResize progressive;
  LabelWeighting label_weights;  // off unless the config turns it on
  LabelAssignment assignment = LabelAssignment::kLast;
  EpochViews epoch_views = EpochViews::kAll;  // with online augmentation
  // The views of online augmentation besides the image as it is, each as likely as that: the authors' seven by
  // default. Without rot90 and rot270 no view of a non-square input is letterboxed smaller (datasets/augment.h).
  std::vector<Transform> transforms = all_transforms();
  // Data-parallel runs: BatchNorm normalises with the statistics of the whole global batch (reduced across the
  // ranks) instead of each rank's share.
  bool sync_batchnorm = false;
};

struct Config {
  std::string path;  // the file it was read from (or what config_from_yaml was told)
  ModelConfig model;
  TrainConfig train;
};

Config load_config(const std::string& path);
// A config from YAML text; `origin` names it in errors (and becomes Config::path). `base:` is not allowed
// in such text: it is relative to a file.
Config config_from_yaml(const std::string& yaml, const std::string& origin);
// Every key of the config as YAML (no base file), with a first comment line `# <comment>` when not empty.
std::string config_to_yaml(const Config& config, const std::string& comment = "");

// The dotted name of every key a config may have (`model.anchors`, `model.head.width`, `train.optimizer.lr`,
// ...), the head keys of every architecture included, in the schema's order.
std::vector<std::string> config_keys();

// The head keys each architecture accepts, with their defaults.
const std::map<std::string, int>& head_defaults(Architecture a);
// The output stride: 32 for RAGT, 16 for RARA and RAST.
int stride_of(Architecture a);
// The attention heads of every transformer of the models (MobileViT's, and the heads' token attention).
inline constexpr int kAttentionHeads = 4;
// The head's output channels an anchor: confidence, tx, ty, tw, th, tθ, in this order (docs/method.md §3).
inline constexpr int kFieldsPerAnchor = 6;
// Grid cells across and down at the model's input size: input / stride.
ImageSize grid_size(const ModelConfig& model);

}  // namespace ragrasp
