// The synthetic NBMOD generator: determinism, NBMOD's labelling rules and label sizes, clutter and
// occlusion, and the files it writes.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/fruit_shapes.h"
#include "datasets/label_io.h"
#include "datasets/letterbox.h"
#include "datasets/synth_scenes.h"
#include "ragrasp/core/config.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

constexpr SynthSubset kSubsets[] = {SynthSubset::SingleSimple, SynthSubset::SingleComplex, SynthSubset::MultiObject};

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

bool same_grasps(const std::vector<Grasp>& a, const std::vector<Grasp>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].cx != b[i].cx || a[i].cy != b[i].cy || a[i].w != b[i].w || a[i].h != b[i].h || a[i].theta != b[i].theta)
      return false;
  return true;
}

// Pixels whose centre lies inside the rectangle, restricted to the part of it from `from` to `to` along w
// (fractions of w from one end: 0..1 is the whole rectangle).
std::vector<cv::Point> pixels_in(const Grasp& g, double from, double to) {
  std::vector<cv::Point> out;
  const double c = std::cos(g.theta), s = std::sin(g.theta);
  const double reach = 0.5 * std::hypot(g.w, g.h) + 1;
  for (int y = static_cast<int>(g.cy - reach); y <= static_cast<int>(g.cy + reach); ++y)
    for (int x = static_cast<int>(g.cx - reach); x <= static_cast<int>(g.cx + reach); ++x) {
      if (x < 0 || y < 0 || x >= kSynthWidth || y >= kSynthHeight) continue;
      const double dx = x + 0.5 - g.cx, dy = y + 0.5 - g.cy;
      const double along = (dx * c + dy * s) / g.w + 0.5, across = -dx * s + dy * c;
      const double end = std::min(along, 1 - along);  // 0 at either jaw end, 0.5 at the centre
      if (along < 0 || along > 1 || std::fabs(across) > g.h / 2) continue;
      if (end >= from / 2 && end <= to / 2) out.push_back({x, y});
    }
  return out;
}

double distance_to_segment(Point2 p, Point2 a, Point2 b, double* along_angle) {
  const double vx = b.x - a.x, vy = b.y - a.y, len2 = vx * vx + vy * vy;
  const double t = std::clamp(((p.x - a.x) * vx + (p.y - a.y) * vy) / len2, 0.0, 1.0);
  *along_angle = std::atan2(vy, vx);
  return std::hypot(p.x - (a.x + t * vx), p.y - (a.y + t * vy));
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("ragrasp_synth_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

using test::file_bytes;

TEST(SynthScenes, TwentyFruitKindsRoundOnesFirst) {
  const auto& kinds = fruit_kinds();
  ASSERT_EQ(kinds.size(), 20u);
  int round = 0;
  std::set<std::string> names;
  for (const FruitKind& k : kinds) {
    round += k.cls == FruitClass::Round;
    names.insert(k.name);
    EXPECT_LE(k.radius_min, k.radius_max);
    EXPECT_LE(k.aspect_min, k.aspect_max);
  }
  EXPECT_EQ(names.size(), 20u);
  EXPECT_GE(round, 8);
  EXPECT_GE(20 - round, 5);
  for (size_t i = 1; i < kinds.size(); ++i)
    EXPECT_FALSE(kinds[i - 1].cls == FruitClass::Long && kinds[i].cls == FruitClass::Round);
}

TEST(SynthScenes, EveryKindRendersAsASolidShadedBody) {
  Light light;
  light.x = 0.5, light.y = -0.3, light.z = std::sqrt(1 - 0.34);
  for (int kind = 0; kind < static_cast<int>(fruit_kinds().size()); ++kind) {
    SynthRng rng(static_cast<uint64_t>(kind));
    const FruitBody f = make_fruit(kind, {320, 240}, 0.3, 1.0, rng);
    const Layer layer = render_fruit(f, light, 0);
    const int area = cv::countNonZero(layer.alpha >= 0.5f);
    // At least the area of a disc of the smallest radius, and the body really has height and shading.
    EXPECT_GT(area, 0.5 * kPi * fruit_kinds()[static_cast<size_t>(kind)].radius_min *
                        fruit_kinds()[static_cast<size_t>(kind)].radius_min)
        << fruit_kinds()[static_cast<size_t>(kind)].name;
    double top = 0;
    cv::minMaxLoc(layer.height, nullptr, &top);
    EXPECT_GT(top, 0.5 * f.radius);
    cv::Mat grey;
    cv::cvtColor(layer.colour, grey, cv::COLOR_RGB2GRAY);
    cv::Scalar mean, sd;
    cv::meanStdDev(grey, mean, sd, layer.alpha >= 0.5f);
    EXPECT_GT(sd[0], 0.02) << fruit_kinds()[static_cast<size_t>(kind)].name << " looks flat";
  }
}

TEST(SynthScenes, SameSeedSamePixelsAndLabels) {
  for (const SynthSubset subset : kSubsets) {
    const SynthScene a = render_scene(subset, 3, 42), b = render_scene(subset, 3, 42);
    EXPECT_TRUE(same_pixels(a.rgb, b.rgb));
    EXPECT_TRUE(same_pixels(a.depth, b.depth));
    EXPECT_TRUE(same_pixels(a.obstacle_mask, b.obstacle_mask));
    EXPECT_TRUE(same_grasps(a.grasps(), b.grasps()));
  }
}

TEST(SynthScenes, OtherSeedOrIndexOtherScene) {
  for (const SynthSubset subset : kSubsets) {
    const SynthScene a = render_scene(subset, 3, 42);
    EXPECT_FALSE(same_pixels(a.rgb, render_scene(subset, 3, 43).rgb));
    EXPECT_FALSE(same_pixels(a.rgb, render_scene(subset, 4, 42).rgb));
    EXPECT_FALSE(same_grasps(a.grasps(), render_scene(subset, 3, 43).grasps()));
  }
  EXPECT_FALSE(same_pixels(render_scene(SynthSubset::SingleSimple, 0, 42).rgb,
                           render_scene(SynthSubset::SingleComplex, 0, 42).rgb));
}

TEST(SynthScenes, ImagesHaveTheRawNbmodFormat) {
  for (const SynthSubset subset : kSubsets) {
    const SynthScene s = render_scene(subset, 0, 1);
    EXPECT_EQ(s.rgb.size(), cv::Size(640, 480));
    EXPECT_EQ(s.rgb.type(), CV_8UC3);
    EXPECT_EQ(s.depth.size(), cv::Size(640, 480));
    EXPECT_EQ(s.depth.type(), CV_16U);
    for (const cv::Mat& m : {s.fruit_ids, s.distractor_mask, s.obstacle_mask}) {
      EXPECT_EQ(m.size(), cv::Size(640, 480));
      EXPECT_EQ(m.type(), CV_8U);
    }
  }
}

// 200 scenes in NBMOD's training mix (SSS and NSS about equal, some MOS): the label means must be within
// 10% of NBMOD's 85.72 x 19.15 at 416, i.e. 131.9 x 29.5 in the raw image.
TEST(SynthScenes, GraspSizesMatchNbmod) {
  const Letterbox box = letterbox_for({kSynthWidth, kSynthHeight}, square_input(416));
  double w = 0, h = 0, w416 = 0, h416 = 0;
  long n = 0;
  for (int i = 0; i < 200; ++i) {
    const SynthSubset subset = i % 5 == 4 ? SynthSubset::MultiObject
                               : i % 2    ? SynthSubset::SingleComplex
                                          : SynthSubset::SingleSimple;
    for (const Grasp& g : render_scene(subset, i, 42).grasps()) {
      const Grasp m = to_model_space(g, box);
      w += g.w, h += g.h, w416 += m.w, h416 += m.h, ++n;
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(w / n, 131.9, 13.2);
  EXPECT_NEAR(h / n, 29.5, 2.95);
  EXPECT_NEAR(w416 / n, 85.72, 8.57);
  EXPECT_NEAR(h416 / n, 19.15, 1.92);
}

TEST(SynthScenes, LabelsAreCanonicalAndInsideTheImage) {
  for (const SynthSubset subset : kSubsets)
    for (int i = 0; i < 25; ++i) {
      const SynthScene s = render_scene(subset, i, 7);
      ASSERT_FALSE(s.fruits.empty());
      for (const SynthFruit& f : s.fruits) EXPECT_GE(f.grasps.size(), 1u) << synth_subset_folder(subset) << " " << i;
      for (const Grasp& g : s.grasps()) {
        EXPECT_GE(g.w, g.h);
        EXPECT_GT(g.h, 10);
        EXPECT_GE(g.theta, 0);
        EXPECT_LT(g.theta, kPi);
        for (const Point2& p : corners(g)) {
          EXPECT_GE(p.x, 0);
          EXPECT_LE(p.x, kSynthWidth);
          EXPECT_GE(p.y, 0);
          EXPECT_LE(p.y, kSynthHeight);
        }
      }
    }
}

TEST(SynthScenes, RoundFruitGraspsStarThroughTheCentre) {
  int round = 0;
  for (int i = 0; i < 60; ++i)
    for (const SynthFruit& f : render_scene(SynthSubset::SingleSimple, i, 5).fruits) {
      if (f.cls != FruitClass::Round) continue;
      ++round;
      ASSERT_GE(f.grasps.size(), 6u);  // nothing blocks them on a plain table
      std::set<int> angles;
      for (const Grasp& g : f.grasps) {
        EXPECT_LT(std::hypot(g.cx - f.centre.x, g.cy - f.centre.y), 3.0);
        angles.insert(static_cast<int>(g.theta / kPi * 180 / 10));
      }
      EXPECT_GE(angles.size(), 5u);  // many directions
    }
  EXPECT_GT(round, 20);
}

TEST(SynthScenes, LongFruitGraspsCrossTheBodyPerpendicularly) {
  int long_fruit = 0;
  for (int i = 0; i < 60; ++i)
    for (const SynthFruit& f : render_scene(SynthSubset::SingleSimple, i, 5).fruits) {
      if (f.cls != FruitClass::Long) continue;
      ++long_fruit;
      ASSERT_GE(f.grasps.size(), 2u);
      std::set<int> positions;
      for (const Grasp& g : f.grasps) {
        double best = 1e9, tangent = 0;
        for (size_t k = 1; k < f.spine.size(); ++k) {
          double angle = 0;
          const double d = distance_to_segment({g.cx, g.cy}, f.spine[k - 1], f.spine[k], &angle);
          if (d < best) best = d, tangent = angle;
        }
        EXPECT_LT(best, 1.5) << "grasp centre off the spine";
        EXPECT_NEAR(angle_distance_deg(g.theta * 180 / kPi, tangent * 180 / kPi), 90.0, 3.0);
        positions.insert(static_cast<int>(std::lround(g.cx / 5)) * 1000 + static_cast<int>(std::lround(g.cy / 5)));
      }
      EXPECT_EQ(positions.size(), f.grasps.size()) << "parallel grasps at distinct places along the body";
    }
  EXPECT_GT(long_fruit, 15);
}

TEST(SynthScenes, ClutterIsUnlabelledAndBlockedGraspsAreDropped) {
  int dropped = 0, occluded = 0;
  for (int i = 0; i < 40; ++i) {
    const SynthScene s = render_scene(SynthSubset::SingleComplex, i, 11);
    ASSERT_EQ(s.fruits.size(), 1u);
    EXPECT_GT(cv::countNonZero(s.distractor_mask), 2000) << "scene " << i;
    EXPECT_GE(s.fruits[0].grasps.size(), 1u);
    dropped += s.fruits[0].candidates > static_cast<int>(s.fruits[0].grasps.size());
    // The target partly hidden: obstacle pixels inside its outline, which the scene reports as not visible.
    cv::Mat near_fruit;
    cv::dilate(s.fruit_ids, near_fruit, cv::Mat(), cv::Point(-1, -1), 2);
    occluded += cv::countNonZero(near_fruit & s.obstacle_mask) > 30;
    for (const Grasp& g : s.grasps()) {
      for (const cv::Point& p : pixels_in(g, 0, 1)) ASSERT_EQ(s.obstacle_mask.at<uchar>(p), 0) << "scene " << i;
      // The jaw ends (the outer fifth at each end) lie on free table, never on a distractor.
      for (const cv::Point& p : pixels_in(g, 0, 0.2)) ASSERT_EQ(s.obstacle_mask.at<uchar>(p), 0);
    }
    // Labelled fruit and distractors never share a pixel.
    EXPECT_EQ(cv::countNonZero(s.fruit_ids & s.distractor_mask), 0);
  }
  EXPECT_GE(dropped, 10);
  EXPECT_GE(occluded, 5);
}

TEST(SynthScenes, MultiObjectScenesLabelEveryFruitAndAvoidTheOthers) {
  for (int i = 0; i < 30; ++i) {
    const SynthScene s = render_scene(SynthSubset::MultiObject, i, 3);
    ASSERT_GE(s.fruits.size(), 2u) << "scene " << i;
    for (size_t f = 0; f < s.fruits.size(); ++f) {
      EXPECT_GT(cv::countNonZero(s.fruit_ids == static_cast<int>(f + 1)), 150);
      for (const Grasp& g : s.fruits[f].grasps)
        for (const cv::Point& p : pixels_in(g, 0, 1)) {
          const uchar id = s.fruit_ids.at<uchar>(p);
          ASSERT_TRUE(id == 0 || id == f + 1) << "a grasp of fruit " << f << " runs over fruit " << int(id) - 1;
          ASSERT_EQ(s.obstacle_mask.at<uchar>(p), 0);
        }
    }
  }
}

TEST(SynthScenes, FruitIsWhereTheLabelsAreAndStandsOutOfTheDepth) {
  for (int i = 0; i < 20; ++i) {
    const SynthScene s = render_scene(i % 2 ? SynthSubset::SingleSimple : SynthSubset::SingleComplex, i, 9);
    const SynthFruit& f = s.fruits[0];
    // The labels' centres are on visible fruit pixels (or within a few pixels of them).
    cv::Mat near_fruit;
    cv::dilate(s.fruit_ids, near_fruit, cv::Mat(), cv::Point(-1, -1), 3);
    for (const Grasp& g : f.grasps) EXPECT_NE(near_fruit.at<uchar>(static_cast<int>(g.cy), static_cast<int>(g.cx)), 0);
    // The fruit is nearer the camera than the table around it, which reads 600-900 mm.
    cv::Mat valid = s.depth > 0, on_fruit = (s.fruit_ids > 0) & valid;
    cv::Mat ring;
    cv::dilate(s.fruit_ids > 0, ring, cv::Mat(), cv::Point(-1, -1), 40);
    ring = ring & ~(s.fruit_ids > 0) & ~(s.distractor_mask > 0) & valid;
    ASSERT_GT(cv::countNonZero(on_fruit), 100);
    ASSERT_GT(cv::countNonZero(ring), 100);
    double table_mm = cv::mean(s.depth, ring)[0];
    if (cv::countNonZero(ring & (s.depth < 1000)) > cv::countNonZero(ring) / 2)
      table_mm = cv::mean(s.depth, ring & (s.depth < 1000))[0];
    EXPECT_GT(table_mm, 600);
    EXPECT_LT(table_mm, 900);
    // Even a thin chili rises more than a centimetre at its top.
    double nearest = 0;
    cv::minMaxLoc(s.depth, &nearest, nullptr, nullptr, nullptr, on_fruit);
    EXPECT_LT(cv::mean(s.depth, on_fruit)[0], table_mm - 3) << "scene " << i;
    EXPECT_LT(nearest, table_mm - 10) << "scene " << i;
  }
}

TEST(SynthScenes, EveryKindAppears) {
  std::set<int> kinds;
  for (int i = 0; i < 120; ++i)
    for (const SynthFruit& f : render_scene(SynthSubset::SingleSimple, i, 42).fruits) kinds.insert(f.kind);
  EXPECT_EQ(kinds.size(), fruit_kinds().size());
}

TEST(SynthScenes, WritesTheNbmodLayout) {
  TempDir dir("layout");
  SynthOptions options;
  options.seed = 5;
  options.sss = 2, options.nss = 2, options.mos = 1;
  options.threads = 2;
  const SynthSummary summary = generate_synthetic_nbmod(dir.path().string(), options);
  EXPECT_EQ(summary.sss, 2);
  EXPECT_EQ(summary.nss, 2);
  EXPECT_EQ(summary.mos, 1);
  EXPECT_GE(summary.fruits, 6);
  EXPECT_GT(summary.grasps, 20);
  EXPECT_GT(summary.mean_w, 90);
  EXPECT_GT(summary.mean_h, 20);

  const struct {
    SynthSubset subset;
    int index;
    const char* stem;
  } expected[] = {{SynthSubset::SingleSimple, 0, "000000"},
                  {SynthSubset::SingleSimple, 1, "000001"},
                  {SynthSubset::SingleComplex, 0, "000002"},
                  {SynthSubset::SingleComplex, 1, "000003"},
                  {SynthSubset::MultiObject, 0, "000004"}};
  int files = 0;
  for (const auto& e : expected) {
    const std::string sub = synth_subset_folder(e.subset), stem = e.stem;
    const fs::path img = dir.path() / "img" / sub / (stem + "r.png");
    const fs::path depth = dir.path() / "depth" / sub / (stem + "d.png");
    const fs::path label = dir.path() / "label" / sub / (stem + "r.xml");
    ASSERT_TRUE(fs::exists(img)) << img;
    ASSERT_TRUE(fs::exists(depth)) << depth;
    ASSERT_TRUE(fs::exists(label)) << label;
    files += 3;
    const SynthScene scene = render_scene(e.subset, e.index, options.seed);
    const cv::Mat bgr = cv::imread(img.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    ASSERT_EQ(bgr.size(), cv::Size(640, 480));
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    EXPECT_TRUE(same_pixels(rgb, scene.rgb)) << "the PNG holds the scene, in BGR order";
    const cv::Mat d = cv::imread(depth.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(d.type(), CV_16U);
    EXPECT_TRUE(same_pixels(d, scene.depth));
    const XmlLabels labels = read_xml_labels(label.string());
    EXPECT_EQ(labels.filename, stem + "r");
    EXPECT_EQ(labels.size.width, 640);
    EXPECT_EQ(labels.size.height, 480);
    EXPECT_TRUE(same_grasps(labels.grasps, scene.grasps()));
  }
  files += 1;  // camera.yaml
  int on_disk = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir.path())) on_disk += entry.is_regular_file();
  EXPECT_EQ(on_disk, files);
}

// The scenes' files are flushed once for the tree, not one by one: a tree written over a killed run's folders
// has the same files as a clean one, the dead process's temporary file removed and a live one's kept.
TEST(SynthScenes, ATreeOverAKilledRunsFilesHasTheSameFilesAndNoDeadTemporaries) {
  TempDir clean("flush_clean"), over("flush_over");
  SynthOptions options;
  options.sss = 2, options.nss = 1, options.mos = 0;
  generate_synthetic_nbmod(clean.path().string(), options);
  const auto [dead, live] =
      test::write_dead_and_live_temporaries((over.path() / "label/single-simple").string(), "000099r.xml");
  generate_synthetic_nbmod(over.path().string(), options);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  fs::remove(live);
  EXPECT_EQ(test::expect_same_tree(clean.path().string(), over.path().string()), 10u);  // 3 x 3 files, camera.yaml
}

TEST(SynthScenes, FilesDoNotDependOnThreadsAndDepthNamingIsAnOption) {
  TempDir one("threads1"), two("threads2");
  SynthOptions options;
  options.sss = 2, options.nss = 3, options.mos = 2;
  options.threads = 1;
  generate_synthetic_nbmod(one.path().string(), options);
  options.threads = 2;
  options.depth_dir = "img";
  options.depth_suffix = "_depth";
  generate_synthetic_nbmod(two.path().string(), options);
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(one.path())) {
    if (!entry.is_regular_file()) continue;
    fs::path rel = fs::relative(entry.path(), one.path());
    if (*rel.begin() == "depth") {
      std::string stem = rel.stem().string();
      rel = fs::path("img") / rel.parent_path().filename() / (stem.substr(0, stem.size() - 1) + "_depth.png");
    }
    ASSERT_TRUE(fs::exists(two.path() / rel)) << rel;
    EXPECT_EQ(file_bytes(entry.path()), file_bytes(two.path() / rel)) << rel;
    ++compared;
  }
  EXPECT_EQ(compared, 22);  // 7 images, their depth images and label files, and camera.yaml
}

}  // namespace
}  // namespace ragrasp
