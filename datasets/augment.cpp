#include "datasets/augment.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/label_io.h"
#include "datasets/letterbox.h"
#include "datasets/prepare.h"
#include "datasets/split.h"
#include "datasets/synth_random.h"
#include "ragrasp/core/files.h"

namespace fs = std::filesystem;

namespace ragrasp {
namespace {

// Box-Muller, both values of each pair used (SynthRng::normal uses one a pair, so it draws another stream).
class Normal {
 public:
  explicit Normal(std::mt19937_64& rng) : rng_(rng) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(1.0 - uniform_from_bits(rng_())));
    const double phi = 2.0 * kPi * uniform_from_bits(rng_());
    spare_ = r * std::sin(phi);
    has_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64& rng_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// FNV-1a, then splitmix64's finaliser: a fixed, well-mixed seed per (image, step).
std::uint64_t stream_seed(std::uint64_t seed, const std::string& key) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : key) h = (h ^ c) * 1099511628211ull;
  return splitmix64_finalise(seed + kGoldenGamma * (h | 1));
}

cv::Mat move_pixels(const cv::Mat& m, Transform t) {
  cv::Mat out;
  switch (t) {
    case Transform::rot90: cv::rotate(m, out, cv::ROTATE_90_CLOCKWISE); break;
    case Transform::rot180: cv::rotate(m, out, cv::ROTATE_180); break;
    case Transform::rot270: cv::rotate(m, out, cv::ROTATE_90_COUNTERCLOCKWISE); break;
    case Transform::hflip: cv::flip(m, out, 1); break;
    case Transform::vflip: cv::flip(m, out, 0); break;
    default: out = m.clone();
  }
  return out;
}

// The stem of `stem`'s copy under `t` in an offline-augmented set: <stem>_<the transform's name>.
std::string augmented_stem(const std::string& stem, Transform t) { return fmt::format("{}_{}", stem, name_of(t)); }

void copy_sample(const PreparedSample& s, const std::string& out_root) {
  copy_file(s.image_path, prepared_image_path(out_root, s.subset, s.stem), Flush::kByCaller);
  write_txt_labels(prepared_label_path(out_root, s.subset, s.stem), s.grasps, &s.centre_offsets, Flush::kByCaller);
  if (!s.depth_path.empty())
    copy_file(s.depth_path,
              prepared_depth_path(out_root, s.subset, s.stem, fs::path(s.depth_path).extension().string()),
              Flush::kByCaller);
}

void augment_sample(const PreparedSample& s, const std::string& out_root, const AugmentConfig& config) {
  copy_sample(s, out_root);
  AugmentSample sample;
  sample.image = read_image(s.image_path);
  if (!s.depth_path.empty()) sample.depth = read_image(s.depth_path, cv::IMREAD_UNCHANGED);
  sample.grasps = s.grasps;
  sample.centre_offsets = s.centre_offsets;
  for (const AugmentStep& step : config.steps) {
    const std::string stem = augmented_stem(s.stem, step.transform);
    std::mt19937_64 rng(stream_seed(config.seed, s.subset + "/" + stem));
    const AugmentSample out = apply_transform(sample, step.transform, rng, config);
    write_image(prepared_image_path(out_root, s.subset, stem), out.image, Flush::kByCaller);
    write_txt_labels(prepared_label_path(out_root, s.subset, stem), out.grasps, &out.centre_offsets, Flush::kByCaller);
    if (!out.depth.empty())
      write_image(prepared_depth_path(out_root, s.subset, stem, fs::path(s.depth_path).extension().string()), out.depth,
                  Flush::kByCaller);
  }
}

}  // namespace

bool is_geometric(Transform t) { return t != Transform::pca_lighting && t != Transform::gaussian_noise; }

double quarter_turn_fit(ImageSize size) {
  return static_cast<double>(std::min(size.width, size.height)) / std::max(size.width, size.height);
}

Grasp transform_grasp(const Grasp& g, Transform t, ImageSize size) {
  const double w = size.width, h = size.height, fit = quarter_turn_fit(size);
  Grasp out = g;
  switch (t) {
    case Transform::rot90: out = Grasp{(h - g.cy) * fit, g.cx * fit, g.w * fit, g.h * fit, g.theta + kPi / 2}; break;
    case Transform::rot180:
      out.cx = w - g.cx;
      out.cy = h - g.cy;
      break;
    case Transform::rot270:
      out = Grasp{g.cy * fit, (w - g.cx) * fit, g.w * fit, g.h * fit, g.theta + 3 * kPi / 2};
      break;
    case Transform::hflip:
      out.cx = w - g.cx;
      out.theta = kPi - g.theta;
      break;
    case Transform::vflip:
      out.cy = h - g.cy;
      out.theta = kPi - g.theta;
      break;
    default: return g;
  }
  out.theta = wrap_pi(out.theta);
  return out;
}

cv::Mat pca_lighting(const cv::Mat& image, std::mt19937_64& rng, double std_dev) {
  if (image.type() != CV_8UC3) throw std::invalid_argument("pca_lighting: expects an 8-bit 3-channel image");
  cv::Mat pixels;
  image.reshape(1, static_cast<int>(image.total())).convertTo(pixels, CV_64F);  // N x 3
  // Per-channel means, then one standard deviation over all three centred channels: sqrt of the mean of the
  // channels' variances (n denominator), the authors' sqrt(3 / sum(var)) scale factor.
  cv::Mat mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  double variance = 0;
  for (int c = 0; c < 3; ++c) variance += stddev.at<double>(c) * stddev.at<double>(c) / 3;
  const double sd = variance > 0 ? std::sqrt(variance) : 1.0;  // a flat image stays 0
  for (int c = 0; c < 3; ++c) pixels.col(c) = (pixels.col(c) - mean.at<double>(c)) / sd;
  cv::Mat covariance, column_mean;
  cv::calcCovarMatrix(pixels, covariance, column_mean, cv::COVAR_NORMAL | cv::COVAR_ROWS | cv::COVAR_SCALE);
  covariance *= static_cast<double>(pixels.rows) / std::max(1, pixels.rows - 1);  // n - 1, as numpy's cov
  cv::Mat eigenvalues, eigenvectors;                                              // eigenvectors as rows
  cv::eigen(covariance, eigenvalues, eigenvectors);
  Normal normal(rng);
  double alpha[3];
  for (double& a : alpha) a = normal() * std_dev;
  cv::Scalar shift;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 3; ++i)
      shift[c] += 255.0 * eigenvectors.at<double>(i, c) * alpha[i] * eigenvalues.at<double>(i);
  cv::Mat lit;
  image.convertTo(lit, CV_64FC3);
  lit += shift;
  cv::Mat out;
  lit.convertTo(out, CV_8UC3);  // rounds and saturates into [0, 255]
  return out;
}

cv::Mat gaussian_noise(const cv::Mat& image, std::mt19937_64& rng, double sigma) {
  if (image.depth() != CV_8U) throw std::invalid_argument("gaussian_noise: expects an 8-bit image");
  cv::Mat noisy;
  image.convertTo(noisy, CV_MAKETYPE(CV_64F, image.channels()));
  Normal normal(rng);
  for (int r = 0; r < noisy.rows; ++r) {
    double* row = noisy.ptr<double>(r);
    for (int i = 0; i < noisy.cols * noisy.channels(); ++i) row[i] += sigma * normal();
  }
  cv::Mat out;
  noisy.convertTo(out, image.type());
  return out;
}

std::vector<AugmentStep> equally_likely_steps(const std::vector<Transform>& transforms) {
  std::vector<AugmentStep> steps;
  for (Transform t : transforms) steps.push_back({t, 1.0 / static_cast<double>(transforms.size() + 1)});
  return steps;
}

AugmentConfig online_augmentation(const std::vector<Transform>& transforms) {
  AugmentConfig config{AugmentMode::online};
  config.steps = equally_likely_steps(transforms);
  return config;
}

void validate(const AugmentConfig& config) {
  double total = 0;
  std::set<Transform> seen;
  for (const AugmentStep& step : config.steps) {
    if (!(step.probability >= 0 && step.probability <= 1))
      throw std::invalid_argument(fmt::format("augment: probability of {} must be in [0, 1]", name_of(step.transform)));
    if (!seen.insert(step.transform).second)
      throw std::invalid_argument(fmt::format("augment: {} listed twice", name_of(step.transform)));
    total += step.probability;
  }
  if (total > 1 + 1e-9)
    throw std::invalid_argument(fmt::format("augment: step probabilities sum to {} > 1 (one step is drawn)", total));
  if (!(config.pca_std >= 0) || !(config.noise_sigma >= 0))
    throw std::invalid_argument("augment: pca_std and noise_sigma must be non-negative");
}

AugmentSample apply_transform(const AugmentSample& sample, Transform t, std::mt19937_64& rng,
                              const AugmentConfig& config) {
  const cv::Mat& image = sample.image;
  if (!sample.depth.empty() && sample.depth.size() != image.size())
    throw std::invalid_argument("augment: depth and image sizes differ");
  AugmentSample out;
  out.centre_offsets = sample.centre_offsets;
  if (is_geometric(t)) {
    const ImageSize size{image.cols, image.rows};
    // A quarter turn of a non-square image is letterboxed back into its shape.
    const bool refit = (t == Transform::rot90 || t == Transform::rot270) && !size.square();
    const auto moved = [&](const cv::Mat& m, int interpolation) {
      const cv::Mat turned = move_pixels(m, t);
      return refit ? letterbox_image(turned, size, interpolation) : turned;
    };
    out.image = moved(image, cv::INTER_AREA);
    if (!sample.depth.empty()) out.depth = moved(sample.depth, cv::INTER_NEAREST_EXACT);
    out.grasps.reserve(sample.grasps.size());
    for (const Grasp& g : sample.grasps) out.grasps.push_back(transform_grasp(g, t, size));
    return out;
  }
  out.image = t == Transform::pca_lighting ? pca_lighting(image, rng, config.pca_std)
                                           : gaussian_noise(image, rng, config.noise_sigma);
  out.depth = sample.depth.clone();
  out.grasps = sample.grasps;
  return out;
}

AugmentSample augment_online(const AugmentSample& sample, const AugmentConfig& config, std::mt19937_64& rng) {
  const double u = uniform_from_bits(rng());
  double cumulative = 0;
  for (const AugmentStep& step : config.steps) {
    cumulative += step.probability;
    if (u < cumulative) return apply_transform(sample, step.transform, rng, config);
  }
  return AugmentSample{sample.image.clone(), sample.depth.clone(), sample.grasps, sample.centre_offsets};
}

OfflineAugmentResult augment_offline(const std::string& prepared_root, const std::string& out_root,
                                     const AugmentConfig& config, int threads) {
  validate(config);
  std::error_code ec;
  if (fs::equivalent(prepared_root, out_root, ec))
    throw std::invalid_argument(fmt::format("augment: output {} is the prepared set itself", out_root));
  const PreparedDataset source = load_prepared(prepared_root);
  const std::vector<PreparedSample> all = source.all();  // train, then validation and test
  std::vector<std::string> subsets;
  std::set<std::string> with_depth;
  for (const auto& [subset, unused] : source.split.subsets) subsets.push_back(subset);
  for (const PreparedSample& s : all)
    if (!s.depth_path.empty()) with_depth.insert(s.subset);
  create_prepared_folders(out_root, subsets, with_depth);

  const long n_train = static_cast<long>(source.train.size()), n_all = static_cast<long>(all.size());
  std::vector<std::string> errors(n_all);
  const int n_threads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 2) num_threads(n_threads)
  for (long i = 0; i < n_all; ++i) {
    try {
      // Validation and test images are copied as they are: they are scored, not trained on.
      if (i < n_train)
        augment_sample(all[i], out_root, config);
      else
        copy_sample(all[i], out_root);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw std::runtime_error(fmt::format("augment {} -> {}: {}", prepared_root, out_root, e));

  // Each copy shows its source's object, so that object-wise folds keep an object's copies together.
  nlohmann::json objects = nlohmann::json::object();
  for (long i = 0; i < n_all; ++i) {
    const PreparedSample& s = all[i];
    if (s.object.empty()) continue;
    objects[s.subset][s.stem] = s.object;
    if (i < n_train)
      for (const AugmentStep& step : config.steps) objects[s.subset][augmented_stem(s.stem, step.transform)] = s.object;
  }
  Split split = source.split;
  for (auto& [subset, s] : split.subsets) {
    std::vector<std::string> train;
    for (const std::string& stem : s.train) {
      train.push_back(stem);
      for (const AugmentStep& step : config.steps) train.push_back(augmented_stem(stem, step.transform));
    }
    std::sort(train.begin(), train.end());
    s.train = std::move(train);
  }
  DatasetInfo info = source.info;
  const std::size_t copies = 1 + config.steps.size();
  info.grasps = 0;
  for (auto& [subset, splits] : info.counts) {
    if (auto train = splits.find("train"); train != splits.end()) {
      train->second.images *= copies;
      train->second.grasps *= copies;
    }
    for (const auto& [name, c] : splits) info.grasps += c.grasps;
  }
  std::string steps;
  for (const AugmentStep& step : config.steps)
    steps += fmt::format("{}{}", steps.empty() ? "" : ", ", name_of(step.transform));
  info.augmentation = fmt::format("offline: training images as they are plus {} (seed {}, pca_std {}, noise_sigma {})",
                                  steps.empty() ? "nothing" : steps, config.seed, config.pca_std, config.noise_sigma);
  info.source = prepared_root;
  if (!objects.empty()) write_file_atomically((fs::path(out_root) / "objects.json").string(), objects.dump(1) + "\n");
  flush_filesystem(out_root);  // the samples' files, before the split and dataset.json that mark the set written
  write_split((fs::path(out_root) / "split.json").string(), split);
  write_dataset_info((fs::path(out_root) / "dataset.json").string(), info);
  return OfflineAugmentResult{static_cast<std::size_t>(n_train) * copies, std::move(split), std::move(info)};
}

}  // namespace ragrasp
