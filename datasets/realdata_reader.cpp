#include "datasets/realdata_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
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

std::vector<Grasp> read_cornell_cpos(const std::string& path) {
  std::vector<Grasp> grasps;
  std::vector<Point2> corners;
  int first_line = 0;
  for_each_line(path, ' ', [&](const std::vector<std::string>& f, int line) {
    if (f.size() != 2)
      throw std::runtime_error(
          fmt::format("{}: line {}: expected a corner 'x y', got {} fields", path, line, f.size()));
    if (corners.empty()) first_line = line;
    corners.push_back({number(f[0], path, line), number(f[1], path, line)});
    if (corners.size() < 4) return;
    const Point2 &a = corners[0], &b = corners[1], &c = corners[2], &d = corners[3];
    const double w = std::hypot(b.x - a.x, b.y - a.y), h = std::hypot(c.x - b.x, c.y - b.y);
    if (!(w > 0) || !(h > 0))
      throw std::runtime_error(fmt::format("{}: lines {}-{}: a rectangle without area", path, first_line, line));
    grasps.push_back(Grasp{0.25 * (a.x + b.x + c.x + d.x), 0.25 * (a.y + b.y + c.y + d.y), w, h,
                           wrap_pi(std::atan2(b.y - a.y, b.x - a.x)) + 0.0});
    corners.clear();
  });
  if (!corners.empty())
    throw std::runtime_error(fmt::format("{}: line {}: a rectangle of {} corners at the end (4 a rectangle)", path,
                                         first_line, corners.size()));
  return grasps;
}

std::map<int, std::string> read_cornell_objects(const std::string& path) {
  std::map<int, std::string> objects;
  for_each_line(path, ' ', [&](const std::vector<std::string>& f, int line) {
    int image = 0;
    if (f.size() < 2 || !parse_integer(f[0], image))
      throw std::runtime_error(
          fmt::format("{}: line {}: expected '<image number> <object id> [name]', got '{}'", path, line, f[0]));
    objects[image] = f[1];
  });
  return objects;
}

GraspSetFormat detect_format(const std::string& root) {
  if (!fs::is_directory(root)) throw std::runtime_error(fmt::format("{}: no such folder", root));
  if (fs::is_directory(fs::path(root) / "img") && fs::is_directory(fs::path(root) / "label"))
    return GraspSetFormat::kNbmod;
  if (fs::is_directory(fs::path(root) / "Images") && fs::is_directory(fs::path(root) / "Annotations"))
    return GraspSetFormat::kCornell;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (ends_with(name, "cpos.txt") && starts_with(name, "pcd")) return GraspSetFormat::kCornell;
    if (ends_with(name, "_grasps.txt")) return GraspSetFormat::kJacquard;
  }
  throw std::runtime_error(fmt::format(
      "{}: neither NBMOD (img/, label/), Cornell (pcdXXXXcpos.txt, or Images/ and Annotations/) nor Jacquard "
      "(<k>_<id>_grasps.txt): give --format",
      root));
}

namespace {

// A sample's files, as a tree names them.
struct RealSample {
  std::string stem, object;  // object: empty when the tree does not say
  std::string image_path, label_path, depth_path;
};

// One sample found in a tree, before its files are checked.
struct Candidate {
  RealSample sample;
  std::function<std::vector<Grasp>(const std::string&)> read_labels;
};

std::vector<Candidate> jacquard_candidates(const std::string& root) {
  std::vector<Candidate> out;
  for (const fs::directory_entry& object : fs::directory_iterator(root)) {
    if (!object.is_directory()) continue;
    for (const fs::directory_entry& file : fs::directory_iterator(object.path())) {
      const std::string name = file.path().filename().string();
      if (!ends_with(name, "_RGB.png")) continue;
      RealSample s;
      s.stem = name.substr(0, name.size() - std::string("_RGB.png").size());
      s.object = object.path().filename().string();
      s.image_path = file.path().string();
      const std::string base = (object.path() / s.stem).string();
      s.label_path = base + "_grasps.txt";
      if (fs::is_regular_file(base + "_perfect_depth.tiff")) s.depth_path = base + "_perfect_depth.tiff";
      out.push_back({std::move(s), read_jacquard_grasps});
    }
  }
  return out;
}

// The Cornell image number of "pcd0100r..." (100), or -1.
int cornell_number(const std::string& stem) {
  int number = -1;
  if (stem.size() >= 7 && starts_with(stem, "pcd") && parse_integer(stem.substr(3, 4), number)) return number;
  return -1;
}

std::vector<Candidate> cornell_candidates(const std::string& root) {
  std::vector<Candidate> out;
  const fs::path images = fs::path(root) / "Images", annotations = fs::path(root) / "Annotations";
  if (fs::is_directory(images) && fs::is_directory(annotations)) {
    for (const fs::directory_entry& file : fs::directory_iterator(images)) {
      if (file.path().extension() != ".png") continue;
      RealSample s;
      s.stem = file.path().stem().string();
      s.image_path = file.path().string();
      s.label_path = (annotations / (s.stem + ".txt")).string();
      out.push_back({std::move(s), read_cornell_preprocessed});
    }
    return out;
  }
  std::map<int, std::string> objects;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    const std::string name = entry.path().filename().string();
    if (name == "z.txt") {
      const std::map<int, std::string> more = read_cornell_objects(entry.path().string());
      objects.insert(more.begin(), more.end());
    }
    if (!(starts_with(name, "pcd") && ends_with(name, "r.png"))) continue;
    RealSample s;
    s.stem = entry.path().stem().string();
    s.image_path = entry.path().string();
    const std::string base = (entry.path().parent_path() / s.stem.substr(0, s.stem.size() - 1)).string();
    s.label_path = base + "cpos.txt";
    if (fs::is_regular_file(base + "d.tiff")) s.depth_path = base + "d.tiff";
    out.push_back({std::move(s), read_cornell_cpos});
  }
  for (Candidate& c : out) {
    const int number = cornell_number(c.sample.stem);
    if (const auto it = objects.find(number); it != objects.end()) c.sample.object = it->second;
  }
  return out;
}

}  // namespace

NbmodScan scan_grasp_set(const std::string& root, GraspSetFormat format, BadDataPolicy policy) {
  if (!fs::is_directory(root)) throw std::runtime_error(fmt::format("{}: no such folder", root));
  if (format == GraspSetFormat::kNbmod)
    throw std::invalid_argument("scan_grasp_set: NBMOD trees are read by scan_nbmod");
  std::vector<Candidate> candidates =
      format == GraspSetFormat::kJacquard ? jacquard_candidates(root) : cornell_candidates(root);
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.sample.stem < b.sample.stem; });
  NbmodScan scan;
  for (Candidate& c : candidates) {
    RealSample& s = c.sample;
    if (s.object.empty()) {
      const int number = cornell_number(s.stem);
      s.object = number >= 0 ? s.stem.substr(0, 7) : s.stem;  // the source image
    }
    std::vector<DataIssue> issues;
    NbmodSample out{name_of(format), s.stem, s.image_path, s.label_path, s.depth_path, {}, {}, {}, s.object, {}};
    if (!fs::is_regular_file(s.label_path)) {
      issues.push_back({s.image_path, fmt::format("no label file (expected {})", s.label_path)});
    } else {
      try {
        out.grasps = c.read_labels(s.label_path);
      } catch (const std::exception& e) {
        issues.push_back({s.label_path, e.what()});
      }
    }
    try {
      const cv::Mat image = read_image(s.image_path);
      out.image_size = ImageSize{image.cols, image.rows};
      if (issues.empty())
        for (std::string& problem : grasp_problems(out.grasps, out.image_size))
          issues.push_back({s.label_path, std::move(problem)});
      if (!s.depth_path.empty())
        if (std::optional<DataIssue> issue = depth_issue(s.depth_path, out.image_size))
          issues.push_back(std::move(*issue));
    } catch (const std::exception& e) {
      issues.push_back({s.image_path, e.what()});
    }
    if (issues.empty()) {
      scan.samples.push_back(std::move(out));
      ++scan.report.kept;
    } else {
      scan.report.issues.insert(scan.report.issues.end(), issues.begin(), issues.end());
      ++scan.report.skipped;
    }
  }
  std::sort(scan.report.issues.begin(), scan.report.issues.end(),
            [](const DataIssue& a, const DataIssue& b) { return a.file < b.file; });
  enforce_policy(scan.report, policy, fmt::format("{} tree {}", name_of(format), root));
  return scan;
}

}  // namespace ragrasp
