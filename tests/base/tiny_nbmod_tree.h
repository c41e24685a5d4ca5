#pragma once
// Builds small raw NBMOD trees in a temporary folder for the reader and prepare tests.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ragrasp/core/grasp.h"

namespace ragrasp::test {

// A fresh folder under the system temp folder, removed when the object goes.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / fmt::format("ragrasp_{}_{}", name, ::getpid())) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& relative) const { return (path_ / relative).string(); }

 private:
  std::filesystem::path path_;
};

// Entries directly in dir.
inline std::size_t files_in(const std::string& dir) {
  return static_cast<std::size_t>(
      std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator{}));
}

// A file's bytes ("" when it cannot be read).
inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Expects `b` to hold the same files as `a`, byte for byte, and neither any temporary file `<name>.tmp.<pid>`;
// returns the number of files.
inline std::size_t expect_same_tree(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  const auto regular_files = [](const std::string& root) {
    std::size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(root)) n += e.is_regular_file();
    return n;
  };
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
    const fs::path relative = fs::relative(e.path(), a);
    EXPECT_EQ(file_bytes((fs::path(b) / relative).string()), file_bytes(e.path().string())) << relative;
  }
  const std::size_t files = regular_files(a);
  EXPECT_EQ(regular_files(b), files) << b;
  return files;
}

// Writes a dead process's temporary file (its pid above any Linux gives) and a live one's (init's) into
// `folder`, as a killed run and a concurrent writer would leave them; returns their paths. Named after a file
// that the writer under test does not write, they are found by its listing of the folder, not by its writes.
inline std::pair<std::string, std::string> write_dead_and_live_temporaries(const std::string& folder,
                                                                           const std::string& name) {
  std::filesystem::create_directories(folder);
  const std::string dead = folder + "/" + name + ".tmp.4194300", live = folder + "/" + name + ".tmp.1";
  std::ofstream(dead) << "half a file";
  std::ofstream(live) << "someone else's";
  return {dead, live};
}

inline void write_text(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// roLabelImg XML written by hand (fields as text, so that NaN and malformed files can be made too).
inline std::string xml_text(const std::vector<std::vector<std::string>>& grasps, int width = 640, int height = 480) {
  std::string xml = fmt::format(
      "<annotation>\n  <folder>img</folder>\n  <size><width>{}</width><height>{}</height><depth>3</depth></size>\n",
      width, height);
  for (const auto& g : grasps)
    xml += fmt::format(
        "  <object><type>robndbox</type><name>fruit</name><robndbox><cx>{}</cx><cy>{}</cy><w>{}</w><h>{}</h>"
        "<angle>{}</angle></robndbox></object>\n",
        g.at(0), g.at(1), g.at(2), g.at(3), g.at(4));
  return xml + "</annotation>\n";
}

inline std::string xml_text(const std::vector<Grasp>& grasps, int width = 640, int height = 480) {
  std::vector<std::vector<std::string>> fields;
  for (const Grasp& g : grasps)
    fields.push_back({fmt::format("{}", g.cx), fmt::format("{}", g.cy), fmt::format("{}", g.w), fmt::format("{}", g.h),
                      fmt::format("{}", g.theta)});
  return xml_text(fields, width, height);
}

// A colour gradient with a per-stem offset, so that images differ and resizing has something to average.
inline cv::Mat test_image(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      image.at<cv::Vec3b>(r, c) =
          cv::Vec3b(static_cast<uchar>((c + seed * 37) % 256), static_cast<uchar>((r * 2 + seed) % 256),
                    static_cast<uchar>((c + r + seed * 11) % 256));
  return image;
}

inline void write_sample(const std::string& root, const std::string& subset, const std::string& stem,
                         const std::vector<Grasp>& grasps, int width = 640, int height = 480, int seed = 1) {
  std::filesystem::create_directories(std::filesystem::path(root) / "img" / subset);
  cv::imwrite(fmt::format("{}/img/{}/{}.png", root, subset, stem), test_image(width, height, seed));
  write_text(fmt::format("{}/label/{}/{}.xml", root, subset, stem), xml_text(grasps, width, height));
}

}  // namespace ragrasp::test
