// Looking inside the models: the feature taps of all three heads leave the output as it was, Eigen-CAM
// gives back the spatial map of a rank-1 activation, and `ragrasp explain` and `ragrasp similarity` write
// their pictures for a tiny random model.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "cli_runner.h"
#include "ragrasp/analysis/eigen_cam.h"
#include "ragrasp/analysis/layer_probe.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/ram/registry.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::run_ragrasp;

using test::kConfigs;

std::string temp_dir(const std::string& name) { return test::fresh_temp_dir("explain", name); }

std::vector<std::string> names_of(const models::FeatureTaps& taps) {
  std::vector<std::string> names;
  for (const auto& [name, value] : taps.recorded()) names.push_back(name);
  return names;
}

const std::vector<std::string> kBackbonePoints = {"backbone.conv_1",  "backbone.layer_1", "backbone.layer_2",
                                                  "backbone.layer_3", "backbone.layer_4", "backbone.layer_5"};

std::vector<std::string> with_backbone(std::vector<std::string> head) {
  head.insert(head.begin(), kBackbonePoints.begin(), kBackbonePoints.end());
  return head;
}

// Every architecture at 64 px: the named points in forward order, the Detector's last-conv input of the
// head's width, and the same output with and without taps.
TEST(FeatureTaps, EveryHeadNamesItsPointsAndKeepsItsOutput) {
  const struct {
    const char* config;
    std::vector<std::string> points;
    int64_t detector_width, grid;
  } cases[] = {
      {"ragt-3-3.yaml",
       with_backbone({"head.convset1", "head.convset2", "head.transformer_encoder", "head.detector.conv_input"}), 240,
       2},
      {"ragt-2-3.yaml", with_backbone({"head.convset2", "head.transformer_encoder", "head.detector.conv_input"}), 0, 2},
      {"rast-9.yaml",
       with_backbone(
           {"head.convset", "head.semi_transformer.0", "head.semi_transformer.1", "head.detector.conv_input"}),
       288, 4},
      {"rara-3.yaml",
       with_backbone({"head.convset", "head.region_attention", "head.res_sppf", "head.detector.conv_input"}), 288, 4},
  };
  torch::NoGradGuard no_grad;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.config);
    auto model = load_config(kConfigs + "/" + c.config).model;
    model.input_size = square_input(64);
    auto net = build_model(model);
    net->eval();
    torch::manual_seed(3);
    const auto x = torch::rand({2, 3, 64, 64});
    models::FeatureTaps all;
    const auto tapped = net->forward(x, &all);
    EXPECT_TRUE(torch::equal(tapped, net->forward(x)));
    EXPECT_EQ(names_of(all), c.points);
    const auto& input = all.recorded().back().second;
    EXPECT_EQ(input.size(0), 2);
    if (c.detector_width) EXPECT_EQ(input.size(1), c.detector_width);
    EXPECT_EQ(input.size(2), c.grid);
    EXPECT_EQ(all.recorded()[5].second.sizes(), (std::vector<int64_t>{2, 160, 2, 2}));  // layer_5 at stride 32

    models::FeatureTaps one({"backbone.layer_4"});
    net->forward(x, &one);
    ASSERT_EQ(one.recorded().size(), 1u);
    EXPECT_TRUE(torch::equal(one.recorded()[0].second, all.recorded()[4].second));
  }
}

TEST(EigenCam, RankOneActivationGivesBackItsSpatialMap) {
  // activation[c][y][x] = channel[c] * map[y][x], the map spanning [0, 1]: the map comes back.
  torch::manual_seed(11);
  const auto map = torch::rand({5, 7});
  const auto spread = (map - map.min()) / (map.max() - map.min());
  const auto channel = torch::randn({16});
  const auto activation = channel.view({16, 1, 1}) * spread.view({1, 5, 7});
  const auto cam = eigen_cam(activation);
  ASSERT_EQ(cam.sizes(), (std::vector<int64_t>{5, 7}));
  EXPECT_LT((cam - spread).abs().max().item<double>(), 1e-5);
  // The singular vector's sign does not matter: the negated activation gives the same map.
  EXPECT_LT((eigen_cam(-activation) - spread).abs().max().item<double>(), 1e-5);
  // A map that is constant gives zeros, not a division by zero.
  EXPECT_EQ(eigen_cam(torch::ones({3, 4, 4})).abs().max().item<double>(), 0.0);
}

TEST(EigenCam, OverlayHasTheImageSizeAndFollowsTheLetterbox) {
  // A 64x32 image fills the top half of its 64x64 letterbox square, so a heatmap of the square that is hot
  // on its top half is hot (red, not JET's blue) all over the image, its bottom rows included; stretched
  // over the image instead, it would be cold there.
  const cv::Mat image(32, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  const auto heatmap = torch::tensor({1.0f, 1.0f, 1.0f, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f}).view({4, 2});
  const cv::Mat out = overlay_heatmap(image, heatmap);
  ASSERT_EQ(out.cols, 64);
  ASSERT_EQ(out.rows, 32);
  for (const int row : {2, 28}) {
    const cv::Vec3b p = out.at<cv::Vec3b>(row, 32);
    EXPECT_GT(p[2], p[0]) << "row " << row;
  }
  // A cold map blends JET's dark blue (BGR 128, 0, 0) half and half with the image.
  const cv::Mat white(10, 20, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Vec3b p = overlay_heatmap(white, torch::zeros({3, 3})).at<cv::Vec3b>(5, 5);
  EXPECT_NEAR(p[0], 192, 1);
  EXPECT_NEAR(p[1], 128, 1);
  EXPECT_NEAR(p[2], 128, 1);
}

// A RAGT-3/3 at 64 px with a slim head and random weights, saved as a ragrasp checkpoint.
struct TinyModel {
  std::string config, weights;
};

TinyModel tiny_model(const std::string& dir) {
  TinyModel m{dir + "/tiny.yaml", dir + "/tiny.ckpt"};
  std::ofstream(m.config) << "base: " << kConfigs << "/ragt-3-3.yaml\n"
                          << "model:\n  name: TINY-RAGT/3\n  input_size: 64\n"
                          << "  head:\n    downsample1_hidden: 32\n    downsample1_out: 32\n    convset1_out: 32\n"
                          << "    downsample2_hidden: 32\n    downsample2_out: 32\n    width: 32\n    ffn_dim: 64\n";
  const Config config = load_config(m.config);
  torch::manual_seed(5);
  auto net = build_model(config.model);
  const CheckpointMeta meta = checkpoint_meta_of(config);
  save_checkpoint(m.weights, net, nullptr, meta);
  return m;
}

cv::Mat noise_image(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC3);
  cv::theRNG().state = seed;
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  return image;
}

TEST(LayerProbe, UnknownLayerListsTheLayers) {
  const std::string dir = temp_dir("probe");
  const TinyModel m = tiny_model(dir);
  LayerProbe probe(load_config(m.config), m.weights);
  EXPECT_EQ(probe.weights().kind, kRagraspCheckpoint);
  const auto probed = probe.run(noise_image(80, 60, 1), "head.detector.conv_input");
  EXPECT_EQ(probed.activation.sizes(), (std::vector<int64_t>{32, 2, 2}));
  EXPECT_EQ(probed.detections.detections.size(), 1u);
  try {
    probe.run(noise_image(80, 60, 1), "head.nothing");
    ADD_FAILURE() << "an unknown layer was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TINY-RAGT/3: no layer head.nothing (layers: backbone.conv_1, "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("head.transformer_encoder, head.detector.conv_input)"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(CliExplain, OneImageAndAFolderGivePngsOfTheirSize) {
  const std::string dir = temp_dir("cli");
  const TinyModel m = tiny_model(dir);
  fs::create_directories(dir + "/images");
  cv::imwrite(dir + "/images/wide.png", noise_image(120, 80, 1));
  cv::imwrite(dir + "/images/tall.jpg", noise_image(50, 90, 2));
  std::ofstream(dir + "/images/notes.txt") << "not an image";

  const auto one = run_ragrasp("explain " + m.config + " --weights " + m.weights + " --image " + dir +
                               "/images/wide.png --out " + dir + "/one");
  ASSERT_EQ(one.code, 0) << one.output;
  EXPECT_NE(one.output.find("head.detector.conv_input [32 x 2 x 2]"), std::string::npos) << one.output;
  cv::Mat png = cv::imread(dir + "/one/wide_eigencam.png");
  EXPECT_EQ(png.cols, 120);
  EXPECT_EQ(png.rows, 80);

  const auto folder = run_ragrasp("explain " + m.config + " --weights " + m.weights + " --folder " + dir +
                                  "/images --layer backbone.layer_3 --out " + dir + "/all");
  ASSERT_EQ(folder.code, 0) << folder.output;
  png = cv::imread(dir + "/all/tall_eigencam.png");
  EXPECT_EQ(png.cols, 50);
  EXPECT_EQ(png.rows, 90);
  EXPECT_TRUE(fs::exists(dir + "/all/wide_eigencam.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir + "/all"), fs::directory_iterator()), 2);
  // Two images of one name keep their pictures apart.
  cv::imwrite(dir + "/images/wide.jpg", noise_image(60, 40, 3));
  const auto same_stem = run_ragrasp("explain " + m.config + " --weights " + m.weights + " --folder " + dir +
                                     "/images --out " + dir + "/same");
  ASSERT_EQ(same_stem.code, 0) << same_stem.output;
  EXPECT_EQ(cv::imread(dir + "/same/wide_png_eigencam.png").cols, 120);
  EXPECT_EQ(cv::imread(dir + "/same/wide_jpg_eigencam.png").cols, 60);
  EXPECT_TRUE(fs::exists(dir + "/same/tall_eigencam.png"));

  const auto list = run_ragrasp("explain " + m.config + " --list-layers");
  ASSERT_EQ(list.code, 0) << list.output;
  EXPECT_NE(list.output.find("  backbone.layer_5             160 x 2 x 2\n"), std::string::npos) << list.output;
  EXPECT_NE(list.output.find("  head.detector.conv_input     32 x 2 x 2\n"), std::string::npos) << list.output;

  const auto bad = run_ragrasp("explain " + m.config + " --weights " + m.weights + " --image " + dir +
                               "/images/wide.png --layer head.nothing --out " + dir + "/bad");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.output.find("no layer head.nothing (layers: "), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(CliSimilarity, SheetsAndScoresOfEachQuery) {
  const std::string dir = temp_dir("similarity");
  const TinyModel m = tiny_model(dir);
  fs::create_directories(dir + "/images");
  for (int i = 0; i < 4; ++i)
    cv::imwrite(dir + "/images/scene" + std::to_string(i) + ".png", noise_image(64, 64, 10 + i));
  // A copy of scene2 from outside the folder: scene2 is its most similar image, at cosine 1.
  cv::imwrite(dir + "/copy.png", noise_image(64, 64, 12));

  const auto run =
      run_ragrasp("similarity " + m.config + " --weights " + m.weights + " --images " + dir + "/images --query " + dir +
                  "/copy.png " + dir + "/images/scene0.png --top 2 --out " + dir + "/out");
  ASSERT_EQ(run.code, 0) << run.output;
  std::ifstream csv(dir + "/out/similarity.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(csv, line);) lines.push_back(line);
  // The header, four rows for the outside query, three for scene0 (itself left out).
  ASSERT_EQ(lines.size(), 8u);
  EXPECT_EQ(lines[0], "query,rank,image,cosine");
  EXPECT_EQ(lines[1], dir + "/copy.png,1," + dir + "/images/scene2.png,1.000000");
  EXPECT_EQ(lines[5].rfind(dir + "/images/scene0.png,1,", 0), 0u);
  for (size_t i = 5; i < 8; ++i)
    EXPECT_EQ(lines[i].find("images/scene0.png", lines[i].find(',') + 1), std::string::npos);

  // Two columns of results after the query: 10 + 3 * 170 wide, 30 + 2 * (22 + 160 + 34) + 10 high.
  for (const char* sheet : {"/out/1-copy_similar.png", "/out/2-scene0_similar.png"}) {
    const cv::Mat png = cv::imread(dir + sheet);
    ASSERT_FALSE(png.empty()) << sheet;
    EXPECT_EQ(png.cols, 520);
    EXPECT_EQ(png.rows, 472);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ragrasp
