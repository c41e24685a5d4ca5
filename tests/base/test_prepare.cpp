// prepare_dataset on tiny raw trees: letterboxed images, labels in model space, the seeded split,
// dataset.json, determinism, and load_prepared.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/label_io.h"
#include "datasets/prepare.h"
#include "datasets/split.h"
#include "error_message.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

using test::TempDir;
using test::write_sample;

const std::string kSss = "single-simple", kNss = "single-complex", kMos = "multi-object";

// Raw grasps by stem. Stem 000002r has h > w.
std::map<std::string, std::vector<Grasp>> sss_grasps() {
  return {{"000001r", {{100, 120, 80, 20, 0.5}}}, {"000002r", {{300, 200, 30, 90, 2.0}, {20, 30, 60, 10, 3.0}}},
          {"000003r", {{400, 100, 50, 10, 0.1}}}, {"000004r", {{500, 400, 70, 30, 1.0}}},
          {"000005r", {{50, 450, 40, 20, 2.5}}},  {"000006r", {{320, 240, 100, 40, 1.5}}}};
}

void write_tree(const std::string& root) {
  int seed = 0;
  for (const auto& [stem, grasps] : sss_grasps()) write_sample(root, kSss, stem, grasps, 640, 480, ++seed);
  for (const char* stem : {"000001r", "000002r", "000003r"})
    write_sample(root, kNss, stem, {{200, 200, 60, 20, 0.7}}, 640, 480, ++seed);
  for (const char* stem : {"000001r", "000002r"})
    write_sample(root, kMos, stem, {{210, 220, 90, 30, 0.2}, {410, 320, 20, 80, 0.4}}, 640, 480, ++seed);
}

PrepareOptions tiny_options() {
  PrepareOptions options;
  options.test_per_subset = 2;
  options.subsets = {"SSS", "NSS", "MOS"};
  options.threads = 2;
  return options;
}

void expect_grasp_near(const Grasp& a, const Grasp& b) {
  EXPECT_NEAR(a.cx, b.cx, 1e-9);
  EXPECT_NEAR(a.cy, b.cy, 1e-9);
  EXPECT_NEAR(a.w, b.w, 1e-9);
  EXPECT_NEAR(a.h, b.h, 1e-9);
  EXPECT_NEAR(a.theta, b.theta, 1e-9);
}

TEST(Prepare, LabelsScaledBy065AndSwappedWhereHExceedsW) {
  TempDir raw("prep_labels_raw"), out("prep_labels_out");
  write_tree(raw.str());
  prepare_dataset(raw.str(), out.str(), tiny_options());
  const std::vector<Grasp> one = read_txt_labels(out / "labels/single-simple/000001r.txt");
  ASSERT_EQ(one.size(), 1u);
  expect_grasp_near(one[0], Grasp{65, 78, 52, 13, 0.5});
  const std::vector<Grasp> two = read_txt_labels(out / "labels/single-simple/000002r.txt");
  ASSERT_EQ(two.size(), 2u);
  // h > w: swapped, turned by pi/2 and wrapped: 2.0 + pi/2 - pi.
  expect_grasp_near(two[0], Grasp{195, 130, 58.5, 19.5, 2.0 + kPi / 2 - kPi});
  expect_grasp_near(two[1], Grasp{13, 19.5, 39, 6.5, 3.0});
}

TEST(Prepare, ImagesAreLetterboxedTo416) {
  TempDir raw("prep_images_raw"), out("prep_images_out");
  write_tree(raw.str());
  prepare_dataset(raw.str(), out.str(), tiny_options());
  const cv::Mat image = cv::imread(out / "images/single-complex/000002r.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(image.cols, 416);
  EXPECT_EQ(image.rows, 416);
  // 480 rows * 0.65 = 312 rows of picture, then the black padding.
  EXPECT_EQ(cv::countNonZero(image.rowRange(312, 416).reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(image.row(311).reshape(1)), 0);
  const cv::Mat raw_image = cv::imread(raw / "img/single-complex/000002r.png", cv::IMREAD_COLOR);
  cv::Mat expected;
  cv::resize(raw_image, expected, cv::Size(416, 312), 0, 0, cv::INTER_AREA);
  EXPECT_EQ(cv::norm(image.rowRange(0, 312), expected, cv::NORM_INF), 0);
}

// The samples' files are flushed once for the set, not one by one: the same files, and no temporary file
// left; what a killed run left in the folders is removed, a live process's temporary file is not.
TEST(Prepare, ASetOverAKilledRunsFilesHasTheSameFilesAndNoDeadTemporaries) {
  TempDir raw("prep_flush_raw"), a("prep_flush_a"), b("prep_flush_b");
  write_tree(raw.str());
  prepare_dataset(raw.str(), a.str(), tiny_options());
  const auto [dead, live] = test::write_dead_and_live_temporaries(b / "images/single-simple", "000099r.png");
  prepare_dataset(raw.str(), b.str(), tiny_options());
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(live));
  std::filesystem::remove(live);
  EXPECT_EQ(test::expect_same_tree(a.str(), b.str()), 24u);  // 11 images and their labels, split.json, dataset.json
}

// Preparing again into a set's folder removes its dataset.json before any sample is written: a run that fails
// midway must not leave the old one vouching for a mix of old and new files.
TEST(Prepare, AFailedPrepareOverAnOldSetLeavesNoDatasetJson) {
  TempDir raw("prep_again_raw"), out("prep_again_out");
  write_tree(raw.str());
  prepare_dataset(raw.str(), out.str(), tiny_options());
  ASSERT_TRUE(std::filesystem::exists(out / "dataset.json"));
  // A folder where one image goes: its file cannot be moved into place.
  std::filesystem::remove(out / "images/single-simple/000003r.png");
  std::filesystem::create_directories(out / "images/single-simple/000003r.png/in-the-way");
  EXPECT_THROW(prepare_dataset(raw.str(), out.str(), tiny_options()), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(out / "dataset.json"));
}

TEST(Prepare, FlushingAFolderThatIsNotThereNamesIt) {
  try {
    flush_filesystem("/nonexistent/prepared");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/prepared: cannot open to flush it to the disk"),
              std::string::npos)
        << e.what();
  }
}

TEST(Prepare, SplitIsSeededDeterministicAndMosIsTrainOnly) {
  TempDir raw("prep_split_raw"), a("prep_split_a"), b("prep_split_b");
  write_tree(raw.str());
  const PrepareResult first = prepare_dataset(raw.str(), a.str(), tiny_options());
  PrepareOptions one_thread = tiny_options();
  one_thread.threads = 1;
  prepare_dataset(raw.str(), b.str(), one_thread);
  EXPECT_EQ(test::file_bytes(a / "split.json"), test::file_bytes(b / "split.json"));
  const Split split = read_split(a / "split.json");
  EXPECT_EQ(split.seed, 42u);
  EXPECT_EQ(split.validation_share, kDefaultValidationShare);
  // SSS: 6 = 2 test + 1 validation (5 % of 4, at least one) + 3 train; NSS: 3 = 2 test + 1 train (one left:
  // no validation); MOS: train only.
  EXPECT_EQ(split.subsets.at(kSss).test.size(), 2u);
  EXPECT_EQ(split.subsets.at(kSss).validation.size(), 1u);
  EXPECT_EQ(split.subsets.at(kSss).train.size(), 3u);
  EXPECT_EQ(split.subsets.at(kNss).test.size(), 2u);
  EXPECT_TRUE(split.subsets.at(kNss).validation.empty());
  EXPECT_EQ(split.subsets.at(kNss).train.size(), 1u);
  EXPECT_TRUE(split.subsets.at(kMos).test.empty());
  EXPECT_TRUE(split.subsets.at(kMos).validation.empty());
  EXPECT_EQ(split.subsets.at(kMos).train.size(), 2u);
  EXPECT_EQ(split.subsets.at(kSss).test, first.split.subsets.at(kSss).test);
  // Every output file is the same whatever the thread count.
  for (const auto& entry : std::filesystem::recursive_directory_iterator(a.str())) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = std::filesystem::relative(entry.path(), a.str()).string();
    EXPECT_EQ(test::file_bytes(entry.path().string()), test::file_bytes(b / rel)) << rel;
  }
}

TEST(Prepare, DatasetJsonAnchorsAreTrainingMeansByHand) {
  TempDir raw("prep_anchor_raw"), out("prep_anchor_out");
  write_tree(raw.str());
  PrepareOptions options = tiny_options();
  options.subsets = {"SSS"};
  options.test_per_subset = 0;  // every SSS label is a training label
  options.validation_share = 0;
  const PrepareResult result = prepare_dataset(raw.str(), out.str(), options);
  // Model-space (w, h), with 000002r's first grasp swapped: w = 0.65 * (80 + 90 + 60 + 50 + 70 + 40 + 100) / 7.
  const double w = 0.65 * (80 + 90 + 60 + 50 + 70 + 40 + 100) / 7.0;
  const double h = 0.65 * (20 + 30 + 10 + 10 + 30 + 20 + 40) / 7.0;
  const DatasetInfo info = read_dataset_info(out / "dataset.json");
  EXPECT_NEAR(info.anchor_w, w, 1e-9);
  EXPECT_NEAR(info.anchor_h, h, 1e-9);
  EXPECT_EQ(info.input_size, square_input(416));
  EXPECT_EQ(info.grasps, 7u);
  EXPECT_EQ(info.counts.at(kSss).at("train").images, 6u);
  EXPECT_EQ(info.counts.at(kSss).at("train").grasps, 7u);
  EXPECT_EQ(info.counts.at(kSss).count("test"), 0u);
  EXPECT_TRUE(info.skipped.empty());
  EXPECT_NEAR(result.info.anchor_w, w, 1e-9);
}

TEST(Prepare, AnchorsIgnoreTestAndValidationLabels) {
  TempDir raw("prep_anchor2_raw"), out("prep_anchor2_out");
  write_tree(raw.str());
  PrepareOptions options = tiny_options();
  options.subsets = {"SSS"};
  const PrepareResult result = prepare_dataset(raw.str(), out.str(), options);
  double sum_w = 0, sum_h = 0;
  int n = 0;
  for (const std::string& stem : result.split.subsets.at(kSss).train)
    for (const Grasp& g : sss_grasps().at(stem)) {
      sum_w += 0.65 * std::max(g.w, g.h);
      sum_h += 0.65 * std::min(g.w, g.h);
      ++n;
    }
  EXPECT_NEAR(result.info.anchor_w, sum_w / n, 1e-9);
  EXPECT_NEAR(result.info.anchor_h, sum_h / n, 1e-9);
  EXPECT_EQ(result.info.counts.at(kSss).at("test").images, 2u);
  EXPECT_EQ(result.info.counts.at(kSss).at("validation").images, 1u);
  EXPECT_EQ(result.info.counts.at(kSss).at("train").images, 3u);
}

TEST(Prepare, BadDataIsSkippedAndRecordedOrRefused) {
  TempDir raw("prep_bad_raw"), out("prep_bad_out"), refused("prep_bad_refused");
  write_tree(raw.str());
  test::write_text(raw / "img/single-simple/000007r.png", "not a png");
  test::write_text(raw / "label/single-simple/000007r.xml", test::xml_text(std::vector<Grasp>{{1, 1, 5, 2, 0}}));
  const PrepareResult result = prepare_dataset(raw.str(), out.str(), tiny_options());
  ASSERT_EQ(result.report.issues.size(), 1u);
  EXPECT_EQ(result.report.skipped, 1u);
  const DatasetInfo info = read_dataset_info(out / "dataset.json");
  ASSERT_EQ(info.skipped.size(), 1u);
  EXPECT_NE(info.skipped[0].file.find("000007r.png"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(out / "images/single-simple/000007r.png"));

  PrepareOptions refuse = tiny_options();
  refuse.policy = BadDataPolicy::refuse;
  EXPECT_THROW(prepare_dataset(raw.str(), refused.str(), refuse), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(refused / "dataset.json"));
}

TEST(Prepare, DepthIsLetterboxedWithNearestNeighbour) {
  TempDir raw("prep_depth_raw"), out("prep_depth_out");
  write_sample(raw.str(), kSss, "000001r", {{100, 100, 50, 10, 0.1}});
  write_sample(raw.str(), kSss, "000002r", {{100, 100, 50, 10, 0.1}});
  // Two depth values at random: any blend of neighbours would show as a third value.
  cv::Mat depth(480, 640, CV_16UC1);
  std::mt19937 rng(3);
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c) depth.at<uint16_t>(r, c) = (rng() & 1) ? 5000 : 1000;
  std::filesystem::create_directories(raw / "depth/single-simple");
  cv::imwrite(raw / "depth/single-simple/000001d.png", depth);
  PrepareOptions options = tiny_options();
  options.subsets = {"SSS"};
  options.test_per_subset = 1;
  prepare_dataset(raw.str(), out.str(), options);
  const cv::Mat d = cv::imread(out / "depth/single-simple/000001r.png", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d.type(), CV_16UC1);
  ASSERT_EQ(d.size(), cv::Size(416, 416));
  EXPECT_EQ(cv::countNonZero(d.rowRange(312, 416)), 0);  // padding, and no picture row beyond 312
  EXPECT_EQ(cv::countNonZero(d.rowRange(0, 312) == 1000) + cv::countNonZero(d.rowRange(0, 312) == 5000), 312 * 416);
  // Pixel centres map to pixel centres: output (r, c) takes source (floor((r + 0.5) / 0.65), ...),
  // give or take one pixel where that lands on a boundary.
  for (int r = 0; r < 312; ++r)
    for (int c = 0; c < 416; ++c) {
      const int sr = static_cast<int>((r + 0.5) / 0.65), sc = static_cast<int>((c + 0.5) / 0.65);
      bool found = depth.at<uint16_t>(sr, sc) == d.at<uint16_t>(r, c);
      for (int dr = -1; dr <= 1 && !found; ++dr)
        for (int dc = -1; dc <= 1 && !found; ++dc) {
          const double er = (r + 0.5) / 0.65 - sr, ec = (c + 0.5) / 0.65 - sc;
          const bool near_edge = (dr == 0 || std::min(er, 1 - er) < 1e-6) && (dc == 0 || std::min(ec, 1 - ec) < 1e-6);
          if (near_edge)
            found =
                depth.at<uint16_t>(std::clamp(sr + dr, 0, 479), std::clamp(sc + dc, 0, 639)) == d.at<uint16_t>(r, c);
        }
      ASSERT_TRUE(found) << r << "," << c;
    }
  const PreparedDataset set = load_prepared(out.str());
  const std::vector<PreparedSample> all = [&] {
    std::vector<PreparedSample> v = set.train;
    v.insert(v.end(), set.test.begin(), set.test.end());
    return v;
  }();
  for (const PreparedSample& s : all) EXPECT_EQ(s.depth_path.empty(), s.stem != "000001r") << s.stem;
}

TEST(Prepare, LoadPreparedReturnsSplitSamplesAndAnchors) {
  TempDir raw("prep_load_raw"), out("prep_load_out");
  write_tree(raw.str());
  const PrepareResult result = prepare_dataset(raw.str(), out.str(), tiny_options());
  const PreparedDataset set = load_prepared(out.str());
  EXPECT_EQ(set.train.size(), 3u + 1u + 2u);
  ASSERT_EQ(set.validation.size(), 1u);
  EXPECT_EQ(set.validation[0].stem, result.split.subsets.at(kSss).validation[0]);
  EXPECT_EQ(set.test.size(), 4u);
  EXPECT_EQ(set.all().size(), 11u);
  EXPECT_DOUBLE_EQ(set.info.anchor_w, result.info.anchor_w);
  EXPECT_DOUBLE_EQ(set.info.anchor_h, result.info.anchor_h);
  const std::vector<PreparedSample> sss_test = of_subset(set.test, kSss);
  ASSERT_EQ(sss_test.size(), 2u);
  EXPECT_EQ(sss_test[0].stem, result.split.subsets.at(kSss).test[0]);
  EXPECT_EQ(sss_test[0].image_path, out / ("images/single-simple/" + sss_test[0].stem + ".png"));
  const std::vector<Grasp> raw_grasps = sss_grasps().at(sss_test[0].stem);
  ASSERT_EQ(sss_test[0].grasps.size(), raw_grasps.size());
  EXPECT_NEAR(sss_test[0].grasps[0].cx, raw_grasps[0].cx * 0.65, 1e-9);
  std::filesystem::remove(out / ("labels/single-simple/" + sss_test[0].stem + ".txt"));
  EXPECT_THROW(load_prepared(out.str()), std::runtime_error);
  EXPECT_THROW(load_prepared(out / "nothing-here"), std::runtime_error);
}

// A prepared set edited or damaged after prepare wrote it is refused, naming the file: a label outside the input,
// an object that is not a name.
TEST(Prepare, LoadPreparedRefusesALabelOutsideTheInputAndAnObjectThatIsNotAName) {
  TempDir raw("prep_edit_raw"), out("prep_edit_out");
  write_tree(raw.str());
  const PrepareResult result = prepare_dataset(raw.str(), out.str(), tiny_options());
  const std::string stem = result.split.subsets.at(kSss).train[0];
  const std::string label = out / ("labels/single-simple/" + stem + ".txt");
  const std::string kept = test::file_bytes(label);
  test::write_text(label, "9000 100 60 20 0\n");
  const std::string outside = test::runtime_error_of([&] { load_prepared(out.str()); });
  EXPECT_NE(outside.find(label + ": object 0: centre (9000, 100) outside the"), std::string::npos) << outside;
  test::write_text(label, kept);
  EXPECT_EQ(test::runtime_error_of([&] { load_prepared(out.str()); }, "none"), "none");

  const std::string objects = out / "objects.json";
  test::write_text(objects, "{\"single-simple\": {\"" + stem + "\": 7}}");
  const std::string object = test::runtime_error_of([&] { load_prepared(out.str()); });
  EXPECT_NE(object.find(objects + ": the object of single-simple/" + stem + " is 7, not a name"), std::string::npos)
      << object;
}

TEST(Prepare, DatasetJsonWithAnInputSizeOfThreeSidesIsRefusedByName) {
  TempDir raw("prep_size_raw"), out("prep_size_out");
  write_tree(raw.str());
  prepare_dataset(raw.str(), out.str(), tiny_options());
  const std::string path = out / "dataset.json";
  nlohmann::json json = nlohmann::json::parse(test::file_bytes(path));
  ASSERT_TRUE(json.contains("input_size"));
  json["input_size"] = {256, 192, 3};
  test::write_text(path, json.dump(2));
  try {
    read_dataset_info(path);
    FAIL() << "an input size of three sides was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not a dataset.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("one number or [width, height]"), std::string::npos) << e.what();
  }
}

TEST(Split, Mt19937_64IsTheStandardEngine) {
  std::mt19937_64 rng;  // default seed 5489: the standard fixes the 10000th output
  rng.discard(9999);
  EXPECT_EQ(rng(), 9981545732273789042ull);
}

TEST(Split, SeededShuffleIsPinned) {
  // Pinned output of seeded_shuffle (also what an independent Python mt19937_64 with the same Fisher-Yates
  // gives): it must never change, or the split of an old run could not be made again.
  std::vector<std::string> items = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j"};
  std::mt19937_64 rng(42);
  seeded_shuffle(items, rng);
  const std::vector<std::string> pinned = {"b", "h", "j", "a", "d", "i", "e", "c", "f", "g"};
  EXPECT_EQ(items, pinned);
}

TEST(Split, UniformBelowIsUnbiasedAndInRange) {
  std::mt19937_64 rng(1);
  std::vector<int> counts(3);
  for (int i = 0; i < 30000; ++i) ++counts.at(uniform_below(rng, 3));
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
  EXPECT_EQ(uniform_below(rng, 1), 0u);
  EXPECT_THROW(uniform_below(rng, 0), std::invalid_argument);
}

TEST(Split, SameSeedSameSplitOtherSeedOtherSplit) {
  std::map<std::string, std::vector<std::string>> stems;
  for (int i = 0; i < 200; ++i) stems[kSss].push_back(fmt::format("{:06d}r", i));
  std::map<std::string, std::vector<std::string>> reversed = stems;
  std::reverse(reversed[kSss].begin(), reversed[kSss].end());
  SplitOptions options;
  options.test_per_subset = 50;
  const Split a = make_split(stems, options), b = make_split(reversed, options);
  EXPECT_EQ(a.subsets.at(kSss).test, b.subsets.at(kSss).test);  // input order does not matter
  EXPECT_EQ(a.subsets.at(kSss).test.size(), 50u);
  EXPECT_EQ(a.subsets.at(kSss).validation.size(), 8u);  // round(0.05 * 150)
  EXPECT_EQ(a.subsets.at(kSss).train.size(), 142u);
  // Disjoint, and the test images do not depend on the validation share.
  std::set<std::string> all;
  for (const auto* list : {&a.subsets.at(kSss).train, &a.subsets.at(kSss).validation, &a.subsets.at(kSss).test})
    all.insert(list->begin(), list->end());
  EXPECT_EQ(all.size(), 200u);
  SplitOptions two_way = options;
  two_way.validation_share = 0;
  const Split c = make_split(stems, two_way);
  EXPECT_EQ(c.subsets.at(kSss).test, a.subsets.at(kSss).test);
  EXPECT_TRUE(c.subsets.at(kSss).validation.empty());
  EXPECT_EQ(c.subsets.at(kSss).train.size(), 150u);
  two_way.validation_share = 1;
  EXPECT_THROW(make_split(stems, two_way), std::invalid_argument);
  options.seed = 43;
  EXPECT_NE(make_split(stems, options).subsets.at(kSss).test, a.subsets.at(kSss).test);
  stems[kSss].push_back("000000r");
  EXPECT_THROW(make_split(stems, options), std::invalid_argument);
}

TEST(Split, FileRoundTrip) {
  TempDir dir("split_file");
  Split split;
  split.seed = 7;
  split.test_per_subset = 1;
  split.validation_share = 0.25;
  split.subsets[kSss] = SubsetSplit{{"000001r", "000003r"}, {"000004r"}, {"000002r"}};
  split.subsets[kMos] = SubsetSplit{{"000009r"}, {}, {}};
  write_split(dir / "split.json", split);
  const Split back = read_split(dir / "split.json");
  EXPECT_EQ(back.seed, 7u);
  EXPECT_EQ(back.test_per_subset, 1u);
  EXPECT_EQ(back.subsets.at(kSss).train, split.subsets.at(kSss).train);
  EXPECT_EQ(back.subsets.at(kSss).validation, split.subsets.at(kSss).validation);
  EXPECT_EQ(back.subsets.at(kSss).test, split.subsets.at(kSss).test);
  EXPECT_EQ(back.validation_share, 0.25);
  EXPECT_TRUE(back.subsets.at(kMos).test.empty());
  // A two-way file from before validation lists reads with empty ones.
  test::write_text(
      dir / "old.json",
      R"({"seed": 42, "test_per_subset": 1, "subsets": {"single-simple": {"train": ["a"], "test": ["b"]}}})");
  const Split old = read_split(dir / "old.json");
  EXPECT_EQ(old.validation_share, 0);
  EXPECT_TRUE(old.subsets.at(kSss).validation.empty());
  EXPECT_EQ(old.subsets.at(kSss).train, std::vector<std::string>{"a"});
  test::write_text(dir / "bad.json", "{\"seed\": 1}");
  EXPECT_THROW(read_split(dir / "bad.json"), std::runtime_error);
  EXPECT_THROW(read_split(dir / "missing.json"), std::runtime_error);
}

// A split edited so that an image is in two lists (trained on and scored), or with a share outside [0, 1), is
// refused with the file, the subset and the image.
TEST(Split, AnImageInTwoListsOrAShareOutOfRangeIsRefused) {
  TempDir dir("split_bad");
  const std::string path = dir / "split.json";
  test::write_text(path, R"({"seed": 42, "test_per_subset": 1, "subsets": {"single-simple": )"
                         R"({"train": ["a", "b"], "validation": ["c"], "test": ["b"]}}})");
  const std::string twice = test::runtime_error_of([&] { read_split(path); });
  EXPECT_NE(twice.find(path + ": subset single-simple: 'b' is listed in train and in test"), std::string::npos)
      << twice;
  test::write_text(path, R"({"seed": 42, "test_per_subset": 1, "validation_share": 1.5, "subsets": {}})");
  const std::string share = test::runtime_error_of([&] { read_split(path); });
  EXPECT_NE(share.find(path + ": 'validation_share' is 1.5, not a share from 0 to 1"), std::string::npos) << share;
}

// split.json names the rule that chose the test images: a share of each subset, or so many per subset.
TEST(Split, FileRecordsTheTestRuleUsed) {
  TempDir dir("split_rule");
  std::map<std::string, std::vector<std::string>> stems;
  for (int i = 0; i < 20; ++i) stems[kSss].push_back(fmt::format("{:06d}r", i));
  SplitOptions options;
  options.test_share = 0.1;
  const Split by_share = make_split(stems, options);
  EXPECT_EQ(by_share.subsets.at(kSss).test.size(), 2u);
  write_split(dir / "share.json", by_share);
  const nlohmann::json share = nlohmann::json::parse(test::file_bytes(dir / "share.json"));
  EXPECT_EQ(share.at("test_share"), 0.1);
  EXPECT_FALSE(share.contains("test_per_subset"));
  EXPECT_NE(share.at("shuffle").get<std::string>().find("the first round(test_share * n)"), std::string::npos)
      << share.at("shuffle");
  EXPECT_EQ(read_split(dir / "share.json").test_share, 0.1);

  options.test_share = 0;
  options.test_per_subset = 3;
  write_split(dir / "count.json", make_split(stems, options));
  const nlohmann::json count = nlohmann::json::parse(test::file_bytes(dir / "count.json"));
  EXPECT_EQ(count.at("test_per_subset"), 3);
  EXPECT_FALSE(count.contains("test_share"));
  EXPECT_NE(count.at("shuffle").get<std::string>().find("the first test_per_subset"), std::string::npos)
      << count.at("shuffle");
  const Split back = read_split(dir / "count.json");
  EXPECT_EQ(back.test_share, 0);
  EXPECT_EQ(back.test_per_subset, 3u);
}

}  // namespace
}  // namespace ragrasp
