// The similarity study's pieces: cosine similarity and ranking of known vectors, its CSV, the contact
// sheet's layout, and which files of a folder count as images.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "ragrasp/analysis/contact_sheet.h"
#include "ragrasp/analysis/feature_similarity.h"
#include "ragrasp/io/image_folder.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

TEST(FeatureSimilarity, CosineOfKnownVectors) {
  EXPECT_DOUBLE_EQ(cosine_similarity({1, 0}, {1, 1}), 1 / std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(cosine_similarity({1, 2, 3}, {2, 4, 6}), 1.0);  // scale does not matter
  EXPECT_DOUBLE_EQ(cosine_similarity({1, 2}, {-1, -2}), -1.0);
  EXPECT_DOUBLE_EQ(cosine_similarity({1, 0}, {0, 5}), 0.0);
  EXPECT_DOUBLE_EQ(cosine_similarity({0, 0}, {1, 1}), 0.0);  // a zero vector is like no other
  EXPECT_THROW(cosine_similarity({1, 2}, {1, 2, 3}), std::invalid_argument);
}

TEST(FeatureSimilarity, RankingOfKnownVectors) {
  const std::vector<float> query = {1, 0, 0};
  const std::vector<std::vector<float>> candidates = {
      {0, 1, 0},   // 0: orthogonal, cos 0
      {2, 0, 0},   // 1: same direction, cos 1
      {-1, 0, 0},  // 2: opposite, cos -1
      {1, 1, 0},   // 3: cos 0.7071
      {0, 0, 3},   // 4: cos 0, ties with 0 and stays after it
  };
  std::vector<Similarity> scores;
  for (std::size_t i = 0; i < candidates.size(); ++i) scores.push_back({i, cosine_similarity(query, candidates[i])});
  const auto ranked = rank_by_similarity(scores);
  std::vector<std::size_t> order;
  for (const auto& s : ranked) order.push_back(s.index);
  EXPECT_EQ(order, (std::vector<std::size_t>{1, 3, 0, 4, 2}));
  EXPECT_EQ(similarity_csv_rows("q.png", ranked, {"a.png", "b.png", "c,d.png", "e.png", "f.png"}),
            "q.png,1,b.png,1.000000\n"
            "q.png,2,e.png,0.707107\n"
            "q.png,3,a.png,0.000000\n"
            "q.png,4,f.png,0.000000\n"
            "q.png,5,\"c,d.png\",-1.000000\n");
}

TEST(ContactSheet, SizeFollowsTheTilesAndTheQueryIsDrawn) {
  const SheetTile red{cv::Mat(40, 80, CV_8UC3, cv::Scalar(0, 0, 255)), "query.png", "query"};
  const SheetTile grey{cv::Mat(50, 50, CV_8UC3, cv::Scalar(90, 90, 90)), "a.png", "cos 0.9000"};
  const cv::Mat sheet = draw_contact_sheet("title", red, {grey, grey, grey}, {grey, grey, grey});
  // 10 + 4 * (160 + 10) wide; 30 + 2 * (22 + 160 + 34) + 10 high.
  EXPECT_EQ(sheet.cols, 690);
  EXPECT_EQ(sheet.rows, 472);
  // The query's thumbnail (80x40 scaled to 160x80) is centred in the first tile of the first row.
  const cv::Vec3b centre = sheet.at<cv::Vec3b>(30 + 22 + 80, 10 + 80);
  EXPECT_EQ(centre, cv::Vec3b(0, 0, 255));
  // Fewer least-similar images than most-similar ones still give a full-width sheet.
  EXPECT_EQ(draw_contact_sheet("t", red, {grey, grey}, {grey}, 100).cols, 10 + 3 * 110);
}

TEST(ImageFolder, ImagesSortedOthersLeftOut) {
  const fs::path dir = fs::temp_directory_path() / ("ragrasp_image_folder_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "sub");
  const cv::Mat pixel(1, 1, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* name : {"b.png", "a.JPG", "c.bmp", "sub/d.png"}) cv::imwrite((dir / name).string(), pixel);
  std::ofstream(dir / "notes.txt") << "x";
  EXPECT_EQ(image_files(dir.string()),
            (std::vector<std::string>{(dir / "a.JPG").string(), (dir / "b.png").string(), (dir / "c.bmp").string()}));
  EXPECT_THROW(image_files((dir / "sub/none").string()), std::runtime_error);
  fs::remove_all(dir / "sub");
  fs::remove(dir / "a.JPG"), fs::remove(dir / "b.png"), fs::remove(dir / "c.bmp");
  try {
    image_files(dir.string());
    ADD_FAILURE() << "a folder without images was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": no images (.png, .jpg, .jpeg, .bmp)");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ragrasp
