#include "datasets/realdata_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "datasets/label_io.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/text.h"

namespace fs = std::filesystem;

namespace ragrasp {
namespace {

constexpr double kDegree = kPi / 180.0;

double number(const std::string& text, const std::string& path, int line) {
  double value = 0;
  if (!parse_number(text, value) || !std::isfinite(value))
    throw std::runtime_error(fmt::format("{}: line {}: '{}' is not a finite number", path, line, text));
  return value;
}

// Calls `parse(fields, line_number)` for each non-empty line, with CR stripped.
template <typename F>
void for_each_line(const std::string& path, char separator, F parse) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> fields;
    for (std::string_view f : separator == ' ' ? split_whitespace(line) : split(line, separator))
      fields.emplace_back(f);
    parse(fields, number);
  }
}

}  // namespace

std::vector<Grasp> read_jacquard_grasps(const std::string& path) {
  std::vector<Grasp> grasps;
  for_each_line(path, ';', [&](const std::vector<std::string>& f, int line) {
    if (f.size() != 5)
      throw std::runtime_error(
          fmt::format("{}: line {}: expected 'x;y;theta;opening;jaw', got {} fields", path, line, f.size()));
    grasps.push_back(Grasp{number(f[0], path, line), number(f[1], path, line), number(f[3], path, line),
                           number(f[4], path, line), wrap_pi(number(f[2], path, line) * kDegree)});
  });
  return grasps;
}

std::vector<Grasp> read_cornell_preprocessed(const std::string& path) {
  std::vector<Grasp> grasps;
  for_each_line(path, ' ', [&](const std::vector<std::string>& f, int line) {
    if (f.size() != 5)
      throw std::runtime_error(
          fmt::format("{}: line {}: expected 'cls x_min y_min x_max y_max', got {} fields", path, line, f.size()));
    const double cls = number(f[0], path, line);
    if (cls < 1 || cls > 19 || cls != std::floor(cls))
      throw std::runtime_error(fmt::format("{}: line {}: orientation class {} is not one of 1..19", path, line, f[0]));
    const double x0 = number(f[1], path, line), y0 = number(f[2], path, line);
    const double x1 = number(f[3], path, line), y1 = number(f[4], path, line);
    grasps.push_back(Grasp{0.5 * (x0 + x1), 0.5 * (y0 + y1), x1 - x0, y1 - y0,
                           wrap_pi(-((cls - 1) * 10 - 90) * kDegree) + 0.0});  // + 0.0: no -0
  });
  return grasps;
}

std::vector<RealSample> scan_jacquard(const std::string& root) {
  if (!fs::is_directory(root)) throw std::runtime_error(fmt::format("Jacquard root {}: not a folder", root));
  std::vector<RealSample> samples;
  for (const fs::directory_entry& object : fs::directory_iterator(root)) {
    if (!object.is_directory()) continue;
    for (const fs::directory_entry& file : fs::directory_iterator(object.path())) {
      const std::string name = file.path().filename().string();
      const std::string suffix = "_RGB.png";
      if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      RealSample s;
      s.stem = name.substr(0, name.size() - suffix.size());
      s.image_path = file.path().string();
      const std::string base = (object.path() / s.stem).string();
      const std::string grasps = base + "_grasps.txt";
      if (!fs::is_regular_file(grasps))
        throw std::runtime_error(fmt::format("{}: no grasp file (expected {})", s.image_path, grasps));
      s.grasps = read_jacquard_grasps(grasps);
      const std::string depth = base + "_perfect_depth.tiff";
      if (fs::is_regular_file(depth)) s.depth_path = depth;
      samples.push_back(std::move(s));
    }
  }
  std::sort(samples.begin(), samples.end(), [](const RealSample& a, const RealSample& b) { return a.stem < b.stem; });
  return samples;
}

std::vector<RealSample> scan_cornell_preprocessed(const std::string& root) {
  const fs::path images = fs::path(root) / "Images", annotations = fs::path(root) / "Annotations";
  if (!fs::is_directory(images)) throw std::runtime_error(fmt::format("{}: not a folder", images.string()));
  std::vector<RealSample> samples;
  for (const fs::directory_entry& file : fs::directory_iterator(images)) {
    if (file.path().extension() != ".png") continue;
    RealSample s;
    s.stem = file.path().stem().string();
    s.image_path = file.path().string();
    const std::string labels = (annotations / (s.stem + ".txt")).string();
    if (!fs::is_regular_file(labels))
      throw std::runtime_error(fmt::format("{}: no annotation file (expected {})", s.image_path, labels));
    s.grasps = read_cornell_preprocessed(labels);
    samples.push_back(std::move(s));
  }
  std::sort(samples.begin(), samples.end(), [](const RealSample& a, const RealSample& b) { return a.stem < b.stem; });
  return samples;
}

void export_as_nbmod(const std::vector<RealSample>& samples, const std::string& raw_root, const std::string& subset) {
  const fs::path img = fs::path(raw_root) / "img" / subset, label = fs::path(raw_root) / "label" / subset;
  const fs::path depth = fs::path(raw_root) / "depth" / subset;
  fs::create_directories(img);
  fs::create_directories(label);
  for (const RealSample& s : samples) {
    const cv::Mat image = read_image(s.image_path);
    copy_file(s.image_path, (img / (s.stem + "r.png")).string());
    write_xml_labels((label / (s.stem + "r.xml")).string(),
                     XmlLabels{s.stem + "r.png", ImageSize{image.cols, image.rows}, s.grasps, {}});
    if (!s.depth_path.empty()) {
      fs::create_directories(depth);
      copy_file(s.depth_path, (depth / (s.stem + "d" + fs::path(s.depth_path).extension().string())).string());
    }
  }
}

}  // namespace ragrasp
