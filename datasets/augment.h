#pragma once
// The augmentations of docs/method.md §2, on model-space samples (W x H images, labels in the same pixels). A
// quarter turn of a non-square image is letterboxed back into W x H (scaled by min(W, H) / max(W, H)).
//
// Pixel convention: label coordinates are continuous, pixel column c covers [c, c + 1) (its centre is at
// c + 0.5). cv::flip maps column c to W - 1 - c, i.e. the span [c, c + 1) to [W - c - 1, W - c): in
// continuous coordinates exactly x -> W - x, docs/method.md's label transform. Likewise cv::rotate by 90
// clockwise sends (x, y) to (H - y, x). So the images move with cv::flip / cv::rotate and the labels with
// docs/method.md's formulas, and both agree exactly. This is also the convention of cv::resize, under which
// the letterbox's scale-by-0.65 of the labels is exact.
#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/prepare.h"
#include "datasets/split.h"
#include "ragrasp/core/choices.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/transforms.h"

namespace ragrasp {

bool is_geometric(Transform t);

// The factor by which a quarter turn shrinks a W x H image to fit it back into W x H: 1 for a square.
double quarter_turn_fit(ImageSize size);
// The label transforms of docs/method.md §2 on a `size` image, theta wrapped into [0, pi); photometric ones are
// identities.
Grasp transform_grasp(const Grasp& g, Transform t, ImageSize size);

// The authors' strengths of the photometric steps: PCA lighting's alpha standard deviation, the noise's sigma.
inline constexpr double kDefaultPcaStd = 0.08, kDefaultNoiseSigma = 25.0;

// AlexNet-style PCA lighting on an 8-bit 3-channel image, as the authors' PCA.py: subtract each channel's mean,
// divide by one standard deviation of all three centred channels (not each channel's own), take the 3x3 covariance
// (n - 1 denominator) and its eigen-decomposition, draw alpha_i ~ N(0, std_dev), add
// 255 * sum_i eigvec_i * alpha_i * eigval_i to every pixel, round and clip to [0, 255].
cv::Mat pca_lighting(const cv::Mat& image, std::mt19937_64& rng, double std_dev = kDefaultPcaStd);
// Adds N(0, sigma) to every channel of every pixel of an 8-bit image, rounds and clips to [0, 255].
cv::Mat gaussian_noise(const cv::Mat& image, std::mt19937_64& rng, double sigma = kDefaultNoiseSigma);

struct AugmentSample {
  cv::Mat image;                       // W x H, 8-bit, 3 channels for PCA lighting
  cv::Mat depth;                       // optional (empty): moves with the geometric transforms, untouched otherwise
  std::vector<Grasp> grasps;           // model-input pixels
  std::vector<double> centre_offsets;  // one per grasp or empty; every transform keeps them (and the order)
};

struct AugmentStep {
  Transform transform;
  double probability;  // online mode only
};

enum class AugmentMode {
  offline,  // augment_offline writes every step once per training image (the authors' 8x set)
  online,   // augment_online draws at most one step per sample while training
};
constexpr std::array<Choice<AugmentMode>, 2> choice_names(AugmentMode) {
  return {{{AugmentMode::offline, "offline"}, {AugmentMode::online, "online"}}};
}

// Each of `transforms` with probability 1 / (count + 1), so that it and the sample as it is are equally likely.
std::vector<AugmentStep> equally_likely_steps(const std::vector<Transform>& transforms);

struct AugmentConfig {
  AugmentMode mode = AugmentMode::offline;
  // Default: the authors' seven at 1/8 each, so that online mode draws from the same distribution as
  // sampling the offline 8x set (identity with the remaining 1/8).
  std::vector<AugmentStep> steps = equally_likely_steps(all_transforms());
  double pca_std = kDefaultPcaStd;
  double noise_sigma = kDefaultNoiseSigma;
  std::uint64_t seed = 42;  // augment_offline's per-image streams; online mode uses the caller's RNG
};

// Online augmentation whose views, the sample as it is and each of `transforms` (in their order), are equally
// likely (equally_likely_steps): for the authors' seven, the defaults above.
AugmentConfig online_augmentation(const std::vector<Transform>& transforms);

// Throws std::invalid_argument: probabilities outside [0, 1] or summing to more than 1, a repeated
// transform, pca_std or noise_sigma negative.
void validate(const AugmentConfig& config);

// Applies one transform to image, depth and labels. Throws std::invalid_argument on a depth of another size, or
// PCA lighting on anything but 8-bit 3-channel.
AugmentSample apply_transform(const AugmentSample& sample, Transform t, std::mt19937_64& rng,
                              const AugmentConfig& config = {});

// Online mode: draws u in [0, 1); the step whose cumulative probability interval holds u is applied,
// none when u is past them all.
AugmentSample augment_online(const AugmentSample& sample, const AugmentConfig& config, std::mt19937_64& rng);

struct OfflineAugmentResult {
  std::size_t train_images = 0;  // written, originals included
  Split split;                   // as written to <out_root>/split.json
  DatasetInfo info;              // as written to <out_root>/dataset.json
};

// Reads the prepared set at prepared_root and writes a complete prepared set at out_root: every training
// image as it is plus one copy per step, named <stem>_<the transform's name> (labels and depth alongside), the
// validation and test images and labels copied unchanged, split.json listing the augmented training stems and
// the same validation and test stems, and dataset.json with the source's anchors, as online augmentation of the
// source trains with (flips and colour changes keep every w and h; on a non-square input the quarter turns scale
// theirs by quarter_turn_fit, and the 8x set's own mean would be smaller), and objects.json where the source
// has one, each copy under its source's object (so that object-wise folds keep them together). Each (image,
// step) draws from its own
// std::mt19937_64 seeded from config.seed, the subset and the stem, so the output does not depend on
// the thread count. Throws std::runtime_error naming a file that cannot be read or written, and
// std::invalid_argument when out_root is prepared_root.
OfflineAugmentResult augment_offline(const std::string& prepared_root, const std::string& out_root,
                                     const AugmentConfig& config = {}, int threads = 0);

}  // namespace ragrasp
