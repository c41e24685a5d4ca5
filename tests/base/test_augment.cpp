// The docs/method.md §2 augmentations: image and labels move together, exact inverses, photometric
// statistics, online drawing and the offline 8x set.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/augment.h"
#include "datasets/label_io.h"
#include "datasets/prepare.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

constexpr int kS = 96;
const cv::Vec3b kBody(0, 200, 0), kEnd(0, 0, 255);  // BGR: green rectangle, red at one end of w

// Rasterises an asymmetric marker in continuous coordinates (pixel (r, c) is the square [c, c+1) x [r, r+1),
// tested at its centre): the rectangle of g, red where the coordinate along the w edge is beyond w/4 on
// the `end` side (+1: the direction theta, -1: the opposite one).
void draw_marker(cv::Mat& image, const Grasp& g, int end) {
  const double ux = std::cos(g.theta), uy = std::sin(g.theta);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const double dx = c + 0.5 - g.cx, dy = r + 0.5 - g.cy;
      const double u = dx * ux + dy * uy, v = -dx * uy + dy * ux;
      if (std::fabs(u) <= g.w / 2 && std::fabs(v) <= g.h / 2)
        image.at<cv::Vec3b>(r, c) = end * u > g.w / 4 ? kEnd : kBody;
    }
}

// Generic placements: no pixel centre lies on an edge, so rasterising is exact in both frames.
const std::vector<Grasp> kLabels = {{30.3, 25.7, 40.9, 12.3, 0.61}, {65.2, 60.9, 30.7, 9.1, 2.3}};

struct Marked {
  cv::Mat image;
  std::vector<Grasp> labels;
};

Marked marked_scene() {
  Marked m{cv::Mat(kS, kS, CV_8UC3, cv::Scalar::all(0)), kLabels};
  for (const Grasp& g : kLabels) draw_marker(m.image, g, +1);
  return m;
}

// Where a point goes under the same transform as the labels (continuous coordinates).
Point2 move_point(Point2 p, Transform t) {
  const Grasp g = transform_grasp(Grasp{p.x, p.y, 2, 1, 0}, t, square_input(kS));
  return {g.cx, g.cy};
}

AugmentSample sample_of(const Marked& m) { return AugmentSample{m.image, cv::Mat(), m.labels}; }

class Geometric : public ::testing::TestWithParam<Transform> {};

TEST_P(Geometric, MarkerPixelsAndColouredEndFollowTheLabel) {
  const Transform t = GetParam();
  const Marked scene = marked_scene();
  std::mt19937_64 rng(1);
  const AugmentSample out = apply_transform(sample_of(scene), t, rng);
  ASSERT_EQ(out.grasps.size(), kLabels.size());
  cv::Mat expected(kS, kS, CV_8UC3, cv::Scalar::all(0));
  for (std::size_t i = 0; i < kLabels.size(); ++i) {
    const Grasp& before = kLabels[i];
    const Grasp& after = out.grasps[i];
    EXPECT_GE(after.theta, 0);
    EXPECT_LT(after.theta, kPi);
    EXPECT_DOUBLE_EQ(after.w, before.w);
    EXPECT_DOUBLE_EQ(after.h, before.h);
    // The red end of the original marker lies along +theta; after the transform it lies on the line of the
    // new label through its centre, on the side `end`.
    const Point2 red = move_point(
        {before.cx + 0.375 * before.w * std::cos(before.theta), before.cy + 0.375 * before.w * std::sin(before.theta)},
        t);
    const double along = (red.x - after.cx) * std::cos(after.theta) + (red.y - after.cy) * std::sin(after.theta);
    const double across = -(red.x - after.cx) * std::sin(after.theta) + (red.y - after.cy) * std::cos(after.theta);
    EXPECT_NEAR(std::fabs(along), 0.375 * before.w, 1e-9);
    EXPECT_NEAR(across, 0, 1e-9);
    draw_marker(expected, after, along > 0 ? +1 : -1);
    // The image agrees: red where the moved label puts its red end, green at its centre.
    EXPECT_EQ(out.image.at<cv::Vec3b>(static_cast<int>(red.y), static_cast<int>(red.x)), kEnd);
    EXPECT_EQ(out.image.at<cv::Vec3b>(static_cast<int>(after.cy), static_cast<int>(after.cx)), kBody);
  }
  // Every pixel: the transformed image is the marker drawn at the transformed labels.
  cv::Mat diff;
  cv::absdiff(out.image, expected, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << name_of(t);
}

TEST_P(Geometric, DepthMovesWithTheImage) {
  const Transform t = GetParam();
  const Marked scene = marked_scene();
  cv::Mat depth;
  cv::cvtColor(scene.image, depth, cv::COLOR_BGR2GRAY);
  depth.convertTo(depth, CV_16U, 100);
  std::mt19937_64 rng(1);
  const AugmentSample out = apply_transform(AugmentSample{scene.image, depth, scene.labels}, t, rng);
  cv::Mat moved_gray;
  cv::cvtColor(out.image, moved_gray, cv::COLOR_BGR2GRAY);
  moved_gray.convertTo(moved_gray, CV_16U, 100);
  EXPECT_EQ(cv::norm(out.depth, moved_gray, cv::NORM_INF), 0);
}

// A 4:3 sample (128 x 96): flips and the half turn move every pixel exactly; a quarter turn is letterboxed
// back into 128 x 96 at 3/4 of the size, its labels with it.
TEST(AugmentNonSquare, EveryGeometricTransformKeepsTheShapeAndTheLabelsOnTheMarkers) {
  const ImageSize size{128, 96};
  const Grasp label{52.3, 40.7, 60.9, 24.3, 0.61};
  cv::Mat image(size.height, size.width, CV_8UC3, cv::Scalar::all(0));
  draw_marker(image, label, +1);
  EXPECT_DOUBLE_EQ(quarter_turn_fit(size), 0.75);
  for (const Transform t :
       {Transform::rot90, Transform::rot180, Transform::rot270, Transform::hflip, Transform::vflip}) {
    std::mt19937_64 rng(1);
    const AugmentSample out = apply_transform(AugmentSample{image, cv::Mat(), {label}}, t, rng);
    ASSERT_EQ(out.image.size(), image.size()) << name_of(t);
    const Grasp& after = out.grasps.at(0);
    const bool quarter = t == Transform::rot90 || t == Transform::rot270;
    const double fit = quarter ? 0.75 : 1.0;
    EXPECT_DOUBLE_EQ(after.w, label.w * fit) << name_of(t);
    EXPECT_DOUBLE_EQ(after.h, label.h * fit) << name_of(t);
    // The centre and a point well inside the red end lie where the moved label says.
    const Grasp end_point = transform_grasp(Grasp{label.cx + 0.4 * label.w * std::cos(label.theta),
                                                  label.cy + 0.4 * label.w * std::sin(label.theta), 1, 1, 0},
                                            t, size);
    EXPECT_EQ(out.image.at<cv::Vec3b>(static_cast<int>(after.cy), static_cast<int>(after.cx)), kBody) << name_of(t);
    EXPECT_EQ(out.image.at<cv::Vec3b>(static_cast<int>(end_point.cy), static_cast<int>(end_point.cx)), kEnd)
        << name_of(t);
    if (quarter) {
      // The turned image is 72 x 96 at 3/4 scale, padded with black on the right.
      EXPECT_EQ(cv::countNonZero(out.image(cv::Rect(72, 0, 56, 96)).reshape(1)), 0) << name_of(t);
      continue;
    }
    cv::Mat expected(image.size(), CV_8UC3, cv::Scalar::all(0));
    const double along =
        (end_point.cx - after.cx) * std::cos(after.theta) + (end_point.cy - after.cy) * std::sin(after.theta);
    draw_marker(expected, after, along > 0 ? +1 : -1);
    cv::Mat diff;
    cv::absdiff(out.image, expected, diff);
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << name_of(t);
  }
}

INSTANTIATE_TEST_SUITE_P(Augment, Geometric,
                         ::testing::Values(Transform::rot90, Transform::rot180, Transform::rot270, Transform::hflip,
                                           Transform::vflip),
                         [](const auto& info) { return std::string(name_of(info.param)); });

void expect_same(const AugmentSample& a, const Marked& b) {
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0);
  ASSERT_EQ(a.grasps.size(), b.labels.size());
  for (std::size_t i = 0; i < b.labels.size(); ++i) {
    EXPECT_NEAR(a.grasps[i].cx, b.labels[i].cx, 1e-12);
    EXPECT_NEAR(a.grasps[i].cy, b.labels[i].cy, 1e-12);
    EXPECT_NEAR(angle_distance_deg(a.grasps[i].theta * 180 / kPi, b.labels[i].theta * 180 / kPi), 0, 1e-9);
  }
}

TEST(Augment, InverseRoundTripsAreExact) {
  const Marked scene = marked_scene();
  std::mt19937_64 rng(1);
  const auto apply = [&](AugmentSample s, std::initializer_list<Transform> ts) {
    for (Transform t : ts) s = apply_transform(s, t, rng);
    return s;
  };
  expect_same(apply(sample_of(scene), {Transform::rot90, Transform::rot90, Transform::rot90, Transform::rot90}), scene);
  expect_same(apply(sample_of(scene), {Transform::rot90, Transform::rot270}), scene);
  expect_same(apply(sample_of(scene), {Transform::rot180, Transform::rot180}), scene);
  expect_same(apply(sample_of(scene), {Transform::hflip, Transform::hflip}), scene);
  expect_same(apply(sample_of(scene), {Transform::vflip, Transform::vflip}), scene);
  // Two flips are a half turn.
  const AugmentSample flips = apply(sample_of(scene), {Transform::hflip, Transform::vflip});
  const AugmentSample half = apply(sample_of(scene), {Transform::rot180});
  expect_same(flips, Marked{half.image, half.grasps});
}

TEST(Augment, LabelFormulasOfTheSpec) {
  const Grasp g{10, 20, 30, 5, 0.25};
  const double S = kS;
  const auto check = [&](Transform t, double x, double y, double theta) {
    const Grasp o = transform_grasp(g, t, square_input(kS));
    EXPECT_DOUBLE_EQ(o.cx, x) << name_of(t);
    EXPECT_DOUBLE_EQ(o.cy, y) << name_of(t);
    EXPECT_NEAR(o.theta, theta, 1e-12) << name_of(t);
  };
  check(Transform::rot90, S - 20, 10, 0.25 + kPi / 2);
  check(Transform::rot180, S - 10, S - 20, 0.25);
  check(Transform::rot270, 20, S - 10, 0.25 + 3 * kPi / 2 - kPi);
  check(Transform::hflip, S - 10, 20, kPi - 0.25);
  check(Transform::vflip, 10, S - 20, kPi - 0.25);
  check(Transform::pca_lighting, 10, 20, 0.25);
  EXPECT_DOUBLE_EQ(transform_grasp(Grasp{1, 2, 3, 4, 0}, Transform::hflip, square_input(kS)).theta,
                   0);  // pi wraps to 0
}

cv::Mat colourful(int size, int seed) {
  cv::Mat image = test::test_image(size, size, seed);
  cv::GaussianBlur(image, image, cv::Size(5, 5), 2);
  return image;
}

TEST(Augment, PcaLightingKeepsLabelsChangesColoursIsSeeded) {
  const cv::Mat image = colourful(64, 3);
  std::mt19937_64 a(5), b(5), c(6);
  const AugmentSample in{image, cv::Mat(), kLabels};
  const AugmentSample lit = apply_transform(in, Transform::pca_lighting, a);
  ASSERT_EQ(lit.grasps.size(), kLabels.size());
  for (std::size_t i = 0; i < kLabels.size(); ++i)
    EXPECT_EQ(std::memcmp(&lit.grasps[i], &kLabels[i], sizeof(Grasp)), 0);
  EXPECT_EQ(lit.image.type(), CV_8UC3);
  EXPECT_GT(cv::norm(lit.image, image, cv::NORM_L1), 0);
  EXPECT_EQ(cv::norm(apply_transform(in, Transform::pca_lighting, b).image, lit.image, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(apply_transform(in, Transform::pca_lighting, c).image, lit.image, cv::NORM_L1), 0);
  // One colour shift for the whole image: away from the clip limits, every pixel moves by the same vector
  // (give or take rounding).
  cv::Mat in_f, out_f;
  image.convertTo(in_f, CV_64FC3);
  lit.image.convertTo(out_f, CV_64FC3);
  const cv::Mat shift = out_f - in_f;
  const cv::Vec3d first = shift.at<cv::Vec3d>(32, 32);
  int unclipped = 0;
  for (int r = 0; r < 64; ++r)
    for (int col = 0; col < 64; ++col) {
      const cv::Vec3b p = image.at<cv::Vec3b>(r, col), q = lit.image.at<cv::Vec3b>(r, col);
      bool inside = true;
      for (int ch = 0; ch < 3; ++ch) inside = inside && q[ch] > 0 && q[ch] < 255 && p[ch] > 0 && p[ch] < 255;
      if (!inside) continue;
      ++unclipped;
      const cv::Vec3d s = shift.at<cv::Vec3d>(r, col);
      for (int ch = 0; ch < 3; ++ch) EXPECT_LE(std::fabs(s[ch] - first[ch]), 1.0);
    }
  EXPECT_GT(unclipped, 1000);
}

TEST(Augment, PcaLightingSaturatesAndMatchesItsFormula) {
  // A two-colour image: the covariance and its eigenvectors are known in closed form, so the shift is too.
  cv::Mat image(32, 32, CV_8UC3);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c)
      image.at<cv::Vec3b>(r, c) = (r + c) % 2 ? cv::Vec3b(250, 250, 5) : cv::Vec3b(5, 5, 250);
  std::mt19937_64 rng(11), replay(11);
  const cv::Mat lit = pca_lighting(image, rng, 0.5);  // a large std to hit the clip limits
  // Standardised channels are +-1 with correlations (1, 1, -1): covariance n/(n-1) * [[1,1,-1],[1,1,-1],
  // [-1,-1,1]], one eigenvalue 3n/(n-1) with eigenvector (1, 1, -1)/sqrt(3), the others 0.
  const double n = 32 * 32, lambda = 3 * n / (n - 1);
  const double u1 = 1.0 - static_cast<double>(replay() >> 11) * 0x1.0p-53,
               u2 = static_cast<double>(replay() >> 11) * 0x1.0p-53;
  const double alpha = 0.5 * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
  const double shift = 255 * alpha * lambda / std::sqrt(3.0);  // sign of the eigenvector cancels out
  // A shift of more than 5 takes one colour's channels past 0 and 255: they saturate there, not wrap around.
  ASSERT_GT(std::fabs(shift), 5);
  double min_v, max_v;
  cv::minMaxLoc(lit.reshape(1), &min_v, &max_v);
  EXPECT_EQ(min_v, 0);
  EXPECT_EQ(max_v, 255);
  const cv::Vec3b p = lit.at<cv::Vec3b>(0, 0);  // (5, 5, 250) + s * (1, 1, -1), s = +-shift
  const double s = p[0] - 5.0;
  EXPECT_NEAR(std::fabs(s), std::min(std::fabs(shift), 250.0), 1.0) << "shift " << shift;
  EXPECT_EQ(p[0], p[1]);
}

// Channels of different spread tell the authors' one global standard deviation from per-channel ones: with
// the global one the colour shift follows the channels' spread (d below); per channel it would be the same in
// every channel.
TEST(Augment, PcaLightingStandardisesWithOneGlobalStandardDeviation) {
  const cv::Vec3d m(110, 110, 110), d(100, 50, 25);
  cv::Mat image(32, 32, CV_8UC3);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c) {
      const cv::Vec3d colour = (r + c) % 2 ? m - d : m + d;
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(colour[0], colour[1], colour[2]);
    }
  std::mt19937_64 rng(21), replay(21);
  const cv::Mat lit = pca_lighting(image, rng, 0.02);
  // Centred channels are +-d; the global variance is |d|^2 / 3, so the standardised covariance is
  // n/(n-1) * 3 d d^T / |d|^2: one eigenvalue 3n/(n-1), eigenvector d / |d|.
  const double n = 32 * 32, lambda = 3 * n / (n - 1);
  const double u1 = 1.0 - static_cast<double>(replay() >> 11) * 0x1.0p-53,
               u2 = static_cast<double>(replay() >> 11) * 0x1.0p-53;
  const double alpha = 0.02 * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
  const cv::Vec3b p = lit.at<cv::Vec3b>(0, 0);  // m + d plus the shift
  const cv::Vec3d shift(p[0] - 210.0, p[1] - 160.0, p[2] - 135.0);
  const double expected = 255 * std::fabs(alpha) * lambda / cv::norm(d);  // per unit of d; the sign cancels
  ASSERT_GT(expected * 100, 4);                                           // a shift well above the rounding
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(std::fabs(shift[ch]), expected * d[ch], 1.0) << "channel " << ch;
  EXPECT_GT(shift[0] * shift[2], 0);  // the same direction in every channel
}

TEST(Augment, GaussianNoiseHasSigma25AndIsClipped) {
  const cv::Mat grey(200, 200, CV_8UC3, cv::Scalar::all(128));
  std::mt19937_64 rng(9);
  const cv::Mat noisy = gaussian_noise(grey, rng, 25.0);
  cv::Mat diff;
  noisy.convertTo(diff, CV_64F);
  diff -= cv::Scalar::all(128);
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(mean[0], 0, 0.2);
  EXPECT_NEAR(stddev[0], 25.0 * std::sqrt(1 + 1.0 / (12 * 625)), 0.2);  // rounding adds 1/12 to the variance
  // At the limits the noise saturates instead of wrapping around: about half the values stay at the limit.
  const cv::Mat white(200, 200, CV_8UC3, cv::Scalar::all(255));
  const cv::Mat clipped = gaussian_noise(white, rng, 25.0);
  double min_v, max_v;
  cv::minMaxLoc(clipped.reshape(1), &min_v, &max_v);
  EXPECT_GT(min_v, 255 - 7 * 25);
  EXPECT_EQ(max_v, 255);
  const double at_limit = cv::countNonZero(clipped.reshape(1) == 255) / (200.0 * 200 * 3);
  EXPECT_NEAR(at_limit, 0.5, 0.02);
  // Seeded.
  std::mt19937_64 a(4), b(4);
  EXPECT_EQ(cv::norm(gaussian_noise(grey, a), gaussian_noise(grey, b), cv::NORM_INF), 0);
  // Labels untouched.
  std::mt19937_64 c(4);
  const AugmentSample out = apply_transform(AugmentSample{grey, cv::Mat(), kLabels}, Transform::gaussian_noise, c);
  EXPECT_EQ(out.grasps.size(), kLabels.size());
  EXPECT_DOUBLE_EQ(out.grasps[1].theta, kLabels[1].theta);
}

TEST(Augment, OnlineDrawsAtMostOneStepWithItsProbability) {
  const Marked scene = marked_scene();
  AugmentConfig config;
  config.mode = AugmentMode::online;
  validate(config);
  std::mt19937_64 rng(2);
  std::map<std::string, int> seen;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const AugmentSample out = augment_online(sample_of(scene), config, rng);
    std::string which = "identity";
    for (Transform t : {Transform::rot90, Transform::rot180, Transform::rot270, Transform::hflip, Transform::vflip}) {
      std::mt19937_64 unused(0);
      if (cv::norm(out.image, apply_transform(sample_of(scene), t, unused).image, cv::NORM_INF) == 0)
        which = name_of(t);
    }
    if (which == "identity" && cv::norm(out.image, scene.image, cv::NORM_INF) != 0) which = "photometric";
    ++seen[which];
  }
  for (const char* t : {"identity", "rot90", "rot180", "rot270", "hflip", "vflip"})
    EXPECT_NEAR(seen[t], n / 8.0, 80) << t;
  EXPECT_NEAR(seen["photometric"], n / 4.0, 110);

  AugmentConfig always;
  always.steps = {{Transform::hflip, 1.0}};
  const AugmentSample flipped = augment_online(sample_of(scene), always, rng);
  EXPECT_DOUBLE_EQ(flipped.grasps[0].cx, kS - kLabels[0].cx);
  AugmentConfig none;
  none.steps.clear();
  EXPECT_EQ(cv::norm(augment_online(sample_of(scene), none, rng).image, scene.image, cv::NORM_INF), 0);
}

// The views of train.transforms: the image as it is and each listed transform, equally likely; the authors'
// seven give the defaults, the authors' 1/8 each.
TEST(Augment, OnlineAugmentationMakesEveryViewEquallyLikely) {
  const AugmentConfig authors = online_augmentation(all_transforms());
  const AugmentConfig defaults;
  ASSERT_EQ(authors.steps.size(), defaults.steps.size());
  for (std::size_t i = 0; i < authors.steps.size(); ++i) {
    EXPECT_EQ(authors.steps[i].transform, defaults.steps[i].transform);
    EXPECT_EQ(authors.steps[i].probability, 0.125);
  }
  EXPECT_EQ(authors.mode, AugmentMode::online);
  const AugmentConfig two = online_augmentation({Transform::vflip, Transform::pca_lighting});
  ASSERT_EQ(two.steps.size(), 2u);
  EXPECT_EQ(two.steps[0].transform, Transform::vflip);
  EXPECT_EQ(two.steps[1].transform, Transform::pca_lighting);
  EXPECT_DOUBLE_EQ(two.steps[0].probability, 1.0 / 3);
  EXPECT_DOUBLE_EQ(two.steps[1].probability, 1.0 / 3);
  EXPECT_NO_THROW(validate(two));
  EXPECT_TRUE(online_augmentation({}).steps.empty());
}

TEST(Augment, ConfigValidationAndNames) {
  AugmentConfig too_much;
  too_much.steps = {{Transform::rot90, 0.6}, {Transform::hflip, 0.6}};
  EXPECT_THROW(validate(too_much), std::invalid_argument);
  AugmentConfig twice;
  twice.steps = {{Transform::rot90, 0.1}, {Transform::rot90, 0.1}};
  EXPECT_THROW(validate(twice), std::invalid_argument);
  AugmentConfig negative;
  negative.steps = {{Transform::rot90, -0.1}};
  EXPECT_THROW(validate(negative), std::invalid_argument);
  for (Transform t : all_transforms()) EXPECT_EQ(parse_choice<Transform>(name_of(t), "augmentation"), t);
  EXPECT_THROW(parse_choice<Transform>("rot45", "augmentation"), std::invalid_argument);
  EXPECT_EQ(parse_choice<AugmentMode>("online", "augmentation mode"), AugmentMode::online);
  EXPECT_THROW(parse_choice<AugmentMode>("sometimes", "augmentation mode"), std::invalid_argument);
  std::mt19937_64 rng(1);
  // A depth of another size than its image.
  EXPECT_THROW(
      apply_transform(AugmentSample{cv::Mat(12, 12, CV_8UC3), cv::Mat(10, 12, CV_16U), {}}, Transform::rot90, rng),
      std::invalid_argument);
}

using test::file_bytes;

TEST(Augment, OfflineWritesTheEightfoldTrainingSetAndKeepsValidationAndTest) {
  test::TempDir raw("aug_raw"), prepared("aug_prepared"), augmented("aug_out"), again("aug_again");
  for (int i = 1; i <= 5; ++i)  // 1 test, 1 validation, 3 training images
    test::write_sample(raw.str(), "single-simple", fmt::format("00000{}r", i), {{100.0 + i, 120, 80, 20, 0.5}}, 640,
                       480, i);
  PrepareOptions options;
  options.subsets = {"SSS"};
  options.test_per_subset = 1;
  options.threads = 2;
  prepare_dataset(raw.str(), prepared.str(), options);
  // Images 1 and 2 show one object, the others one each.
  test::write_text(prepared / "objects.json",
                   R"({"single-simple": {"000001r": "pear", "000002r": "pear", "000003r": "apple", )"
                   R"("000004r": "plum", "000005r": "fig"}})");
  const OfflineAugmentResult result = augment_offline(prepared.str(), augmented.str(), AugmentConfig{}, 2);
  EXPECT_EQ(result.train_images, 3u * 8u);

  const PreparedDataset before = load_prepared(prepared.str());
  const PreparedDataset after = load_prepared(augmented.str());
  EXPECT_EQ(after.train.size(), 24u);
  ASSERT_EQ(after.test.size(), 1u);
  EXPECT_EQ(after.test[0].stem, before.test[0].stem);
  EXPECT_EQ(file_bytes(after.test[0].image_path), file_bytes(before.test[0].image_path));
  ASSERT_EQ(after.validation.size(), 1u);  // scored, not trained on: copied as it is, no transformed copies
  EXPECT_EQ(after.validation[0].stem, before.validation[0].stem);
  EXPECT_EQ(file_bytes(after.validation[0].image_path), file_bytes(before.validation[0].image_path));
  EXPECT_FALSE(std::filesystem::exists(
      prepared_image_path(augmented.str(), "single-simple", before.validation[0].stem + "_rot90")));
  EXPECT_DOUBLE_EQ(after.info.anchor_w, before.info.anchor_w);
  EXPECT_DOUBLE_EQ(after.info.anchor_h, before.info.anchor_h);
  EXPECT_EQ(after.info.counts.at("single-simple").at("train").images, 24u);
  EXPECT_EQ(after.info.counts.at("single-simple").at("test").images, 1u);
  EXPECT_EQ(after.info.counts.at("single-simple").at("validation").images, 1u);
  EXPECT_NE(after.info.augmentation.find("rot90, rot180, rot270, hflip, vflip, pca, noise"), std::string::npos);
  // Every copy shows its source's object (so that object-wise folds keep them together); validation and test keep
  // theirs.
  std::map<std::string, std::string> object_of;
  for (const PreparedSample& s : before.all()) object_of[s.stem] = s.object;
  for (const PreparedSample& s : after.all())
    EXPECT_EQ(s.object, object_of.at(s.stem.substr(0, s.stem.find('_')))) << s.stem;
  EXPECT_FALSE(object_of.at(before.test[0].stem).empty());

  // Each augmented copy is the transform of its original, image and labels.
  const PreparedSample& original = before.train[0];
  const cv::Mat image = cv::imread(original.image_path, cv::IMREAD_COLOR);
  for (Transform t : all_transforms()) {
    const std::string stem = original.stem + "_" + name_of(t);
    const std::vector<Grasp> labels = read_txt_labels(prepared_label_path(augmented.str(), "single-simple", stem));
    ASSERT_EQ(labels.size(), original.grasps.size());
    const Grasp expected = transform_grasp(original.grasps[0], t, square_input(416));
    EXPECT_DOUBLE_EQ(labels[0].cx, expected.cx) << stem;
    EXPECT_DOUBLE_EQ(labels[0].theta, expected.theta) << stem;
    const cv::Mat written = cv::imread(prepared_image_path(augmented.str(), "single-simple", stem), cv::IMREAD_COLOR);
    if (is_geometric(t)) {
      std::mt19937_64 unused(0);
      const AugmentSample moved = apply_transform(AugmentSample{image, cv::Mat(), {}}, t, unused);
      EXPECT_EQ(cv::norm(written, moved.image, cv::NORM_INF), 0) << stem;
    } else {
      EXPECT_GT(cv::norm(written, image, cv::NORM_L1), 0) << stem;
    }
  }
  EXPECT_THROW(augment_offline(prepared.str(), prepared.str()), std::invalid_argument);
  // The output does not depend on the thread count.
  augment_offline(prepared.str(), again.str(), AugmentConfig{}, 1);
  for (const auto& entry : std::filesystem::recursive_directory_iterator(augmented.str())) {
    if (!entry.is_regular_file() || entry.path().filename() == "dataset.json") continue;
    const std::string rel = std::filesystem::relative(entry.path(), augmented.str()).string();
    EXPECT_EQ(file_bytes(entry.path().string()), file_bytes(again / rel)) << rel;
  }
}

// The copies' files are flushed once for the set, not one by one: a set augmented over a killed run's folders
// has the same files as a clean one, the dead process's temporary file removed and a live one's kept.
TEST(Augment, OfflineOverAKilledRunsFilesHasTheSameFilesAndNoDeadTemporaries) {
  test::TempDir raw("aug_flush_raw"), prepared("aug_flush_prepared"), clean("aug_flush_clean"), over("aug_flush_over");
  for (int i = 1; i <= 3; ++i)
    test::write_sample(raw.str(), "single-simple", fmt::format("00000{}r", i), {{100.0 + i, 120, 80, 20, 0.5}}, 640,
                       480, i);
  PrepareOptions options;
  options.subsets = {"SSS"};
  options.test_per_subset = 1;
  prepare_dataset(raw.str(), prepared.str(), options);
  augment_offline(prepared.str(), clean.str(), AugmentConfig{}, 2);
  const auto [dead, live] = test::write_dead_and_live_temporaries(over / "labels/single-simple", "000099r_hflip.txt");
  augment_offline(prepared.str(), over.str(), AugmentConfig{}, 2);
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(live));
  std::filesystem::remove(live);
  // 1 test and 1 validation image, 1 training image and its 7 copies, each with its labels; split.json, dataset.json
  EXPECT_EQ(test::expect_same_tree(clean.str(), over.str()), 22u);
}

}  // namespace
}  // namespace ragrasp
