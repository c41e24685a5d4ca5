// Weighted grasp labels: the centre offsets the synthetic scenes carry, through the label files, the
// prepared set and the augmentations, to the weights of ragrasp/core/label_weighting.h.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "datasets/augment.h"
#include "datasets/label_io.h"
#include "datasets/prepare.h"
#include "datasets/synth_scenes.h"
#include "ragrasp/core/label_weighting.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

class WeightedLabels : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ragrasp_weighted_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST(LabelWeighting, MiddleGraspsWeighOneOuterOnesTheOuterWeight) {
  const LabelWeighting w{true, 0.5, 0.6};
  const auto weights = label_weights({0.0, 0.5, 0.51, 1.0}, 4, w, "a.txt");
  EXPECT_EQ(weights, (std::vector<float>{1.0f, 1.0f, 0.6f, 0.6f}));
}

TEST(LabelWeighting, MissingOrMismatchedOffsetsNameTheFile) {
  const LabelWeighting w{true, 0.5, 0.6};
  try {
    label_weights({}, 3, w, "labels/single-simple/000001r.txt");
    FAIL() << "no offsets accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("labels/single-simple/000001r.txt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("centre offset"), std::string::npos) << e.what();
  }
  EXPECT_THROW(label_weights({0.1, 0.2}, 3, w, "b.txt"), std::invalid_argument);
  EXPECT_TRUE(label_weights({}, 0, w, "empty.txt").empty());
}

TEST_F(WeightedLabels, XmlAndTxtCarryCentreOffsetsExactly) {
  XmlLabels labels;
  labels.grasps = {{10, 20, 30, 8, 0.25}, {40, 50, 30, 8, 1.5}};
  labels.centre_offsets = {0.0, 0.7312345678901234};
  write_xml_labels(file("a.xml"), labels);
  const XmlLabels back = read_xml_labels(file("a.xml"));
  EXPECT_EQ(back.centre_offsets, labels.centre_offsets);

  write_txt_labels(file("a.txt"), labels.grasps, &labels.centre_offsets);
  std::vector<double> offsets = {9.0};  // cleared by the reader
  const auto grasps = read_txt_labels(file("a.txt"), &offsets);
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_EQ(grasps[1].theta, 1.5);
  EXPECT_EQ(offsets, labels.centre_offsets);

  // Plain files: no offsets, five columns.
  write_txt_labels(file("plain.txt"), labels.grasps);
  EXPECT_EQ(read_txt_labels(file("plain.txt"), &offsets).size(), 2u);
  EXPECT_TRUE(offsets.empty());
  std::ifstream plain(file("plain.txt"));
  std::string line;
  std::getline(plain, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ' '), 4) << line;
}

TEST_F(WeightedLabels, BadOffsetsAreErrorsNamingTheFile) {
  std::ofstream(file("mixed.txt")) << "1 2 3 4 0.5 0.2\n1 2 3 4 0.5\n";
  EXPECT_THROW(
      {
        try {
          read_txt_labels(file("mixed.txt"));
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("mixed.txt: line 2"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  std::ofstream(file("range.txt")) << "1 2 3 4 0.5 1.5\n";
  EXPECT_THROW(read_txt_labels(file("range.txt")), std::runtime_error);

  const std::string box = "<robndbox><cx>1</cx><cy>2</cy><w>3</w><h>4</h><angle>0.5</angle></robndbox>";
  std::ofstream(file("partial.xml")) << "<annotation><object>" << box << "<centre_offset>0.2</centre_offset></object>"
                                     << "<object>" << box << "</object></annotation>";
  try {
    read_xml_labels(file("partial.xml"));
    FAIL() << "offsets on some objects only accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("partial.xml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1 of 2 objects"), std::string::npos) << e.what();
  }
  std::ofstream(file("nan.xml")) << "<annotation><object>" << box << "<centre_offset>nan</centre_offset></object>"
                                 << "</annotation>";
  EXPECT_THROW(read_xml_labels(file("nan.xml")), std::runtime_error);

  XmlLabels labels;
  labels.grasps = {{10, 20, 30, 8, 0.25}};
  labels.centre_offsets = {0.1, 0.2};
  EXPECT_THROW(write_xml_labels(file("count.xml"), labels), std::runtime_error);
  EXPECT_FALSE(fs::exists(file("count.xml")));
}

TEST(WeightedLabelsSynth, RoundFruitSitAtTheMiddleLongFruitSpreadAlongIt) {
  int long_outer = 0, long_middle = 0;
  for (int i = 0; i < 40; ++i) {
    const SynthScene scene = render_scene(SynthSubset::SingleSimple, i, 5);
    const auto offsets = scene.centre_offsets();
    ASSERT_EQ(offsets.size(), scene.grasps().size());
    std::size_t at = 0;
    for (const SynthFruit& f : scene.fruits) {
      for (const Grasp& g : f.grasps) {
        const double offset = offsets[at++];
        ASSERT_GE(offset, 0.0);
        ASSERT_LE(offset, 1.0);
        if (f.cls == FruitClass::Round) {
          EXPECT_EQ(offset, 0.0);
          continue;
        }
        // The offset is the distance along the axis over the half length.
        const double along = std::fabs((g.cx - f.centre.x) * std::cos(f.axis) + (g.cy - f.centre.y) * std::sin(f.axis));
        EXPECT_NEAR(offset, std::min(1.0, along / f.half_length), 1e-12);
        (offset > 0.5 ? long_outer : long_middle) += 1;
      }
    }
  }
  EXPECT_GT(long_outer, 10) << "long fruit have grasps towards their tips";
  EXPECT_GT(long_middle, 10);
}

TEST_F(WeightedLabels, OffsetsSurvivePreparationAndEveryAugmentation) {
  SynthOptions options;
  options.seed = 5;
  options.sss = 6;
  options.threads = 1;
  generate_synthetic_nbmod(file("raw"), options);
  PrepareOptions prepare;
  prepare.input_size = square_input(128);
  prepare.test_per_subset = 1;
  prepare.validation_share = 0;  // the five others are training images
  prepare.subsets = {"single-simple"};
  prepare_dataset(file("raw"), file("prepared"), prepare);
  const PreparedDataset set = load_prepared(file("prepared"));
  ASSERT_EQ(set.train.size(), 5u);
  for (const PreparedSample& s : set.train) {
    const XmlLabels raw = read_xml_labels(file("raw") + "/label/single-simple/" + s.stem + ".xml");
    EXPECT_EQ(s.centre_offsets, raw.centre_offsets) << s.stem;  // scale-free: copied as they are
    ASSERT_EQ(s.centre_offsets.size(), s.grasps.size());
  }

  const PreparedSample& s = set.train.front();
  AugmentSample sample{cv::imread(s.image_path), cv::Mat(), s.grasps, s.centre_offsets};
  std::mt19937_64 rng(3);
  for (Transform t : all_transforms()) {
    const AugmentSample out = apply_transform(sample, t, rng);
    EXPECT_EQ(out.centre_offsets, s.centre_offsets) << name_of(t);
    EXPECT_EQ(out.grasps.size(), s.grasps.size());
  }
}

}  // namespace
}  // namespace ragrasp
