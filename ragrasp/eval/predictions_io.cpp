#include "ragrasp/eval/predictions_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "datasets/label_io.h"
#include "datasets/letterbox.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/text.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader = "image,cx,cy,w,h,theta_deg";
constexpr const char* kHeaderWithConfidence = "image,cx,cy,w,h,theta_deg,confidence";
constexpr ImageSize kNbmodImageSize{640, 480};  // for XMLs without <size>

// The subset of an image named `<dir>/<stem>`: `<dir>`; none for a bare stem.
std::string subset_of(const std::string& image) {
  const std::size_t slash = image.rfind('/');
  return slash == std::string::npos ? std::string() : image.substr(0, slash);
}

std::runtime_error label_error(const std::string& path, const std::vector<std::string>& problems) {
  std::string message = path + ": ";
  for (std::size_t i = 0; i < problems.size() && i < 5; ++i) message += (i ? "; " : "") + problems[i];
  if (problems.size() > 5) message += fmt::format("; and {} more", problems.size() - 5);
  return std::runtime_error(message);
}

}  // namespace

std::vector<Prediction> read_predictions_csv(const std::string& path) {
  std::istringstream in(read_text_file(path));
  std::string line;
  std::getline(in, line);
  const std::string_view header = trim(line);
  if (header != kHeader && header != kHeaderWithConfidence)
    throw std::runtime_error(fmt::format("{}: line 1: expected the header '{}' (or '{}'), got '{}'", path, kHeader,
                                         kHeaderWithConfidence, header));
  const bool with_confidence = header == kHeaderWithConfidence;
  constexpr const char* kColumns[] = {"image", "cx", "cy", "w", "h", "theta_deg", "confidence"};
  const std::size_t columns = with_confidence ? 7 : 6;
  std::vector<Prediction> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> fields = split(line, ',');
    if (fields.size() != columns)
      throw std::runtime_error(
          fmt::format("{}: line {}: expected {} fields, got {}", path, number, columns, fields.size()));
    if (fields[0].empty()) throw std::runtime_error(fmt::format("{}: line {}: empty image name", path, number));
    double v[6] = {0, 0, 0, 0, 0, 0};
    for (std::size_t i = 1; i < columns; ++i) {
      if (!parse_number(fields[i], v[i - 1]))
        throw std::runtime_error(
            fmt::format("{}: line {}: {} is not a number: '{}'", path, number, kColumns[i], fields[i]));
      if (!std::isfinite(v[i - 1]))
        throw std::runtime_error(
            fmt::format("{}: line {}: {} is not finite: '{}'", path, number, kColumns[i], fields[i]));
    }
    if (v[2] < 0 || v[3] < 0)
      throw std::runtime_error(fmt::format("{}: line {}: a negative side (w {}, h {})", path, number, v[2], v[3]));
    // One name for one image: "./SSS/a" and "SSS//a" are "SSS/a", as labelled_images names it.
    const fs::path name = fs::path(std::string(fields[0])).lexically_normal();
    if (name.is_absolute() || name.empty() || *name.begin() == ".." || name == ".")
      throw std::runtime_error(
          fmt::format("{}: line {}: image '{}' is not a name inside the labels folder (e.g. SSS/000035r)", path, number,
                      fields[0]));
    rows.push_back(
        Prediction{name.generic_string(), Grasp{v[0], v[1], v[2], v[3], wrap_pi(v[4] * kPi / 180.0)}, v[5], number});
  }
  return rows;
}

std::vector<Grasp> read_model_space_labels(const std::string& labels_dir, const std::string& image,
                                           ImageSize input_size) {
  const fs::path xml = fs::path(labels_dir) / (image + ".xml");
  const fs::path txt = fs::path(labels_dir) / (image + ".txt");
  const bool has_xml = fs::exists(xml), has_txt = fs::exists(txt);
  if (has_xml && has_txt)
    throw std::runtime_error(
        fmt::format("image '{}': both {} and {} exist; keep one", image, xml.string(), txt.string()));
  if (!has_xml && !has_txt)
    throw std::runtime_error(fmt::format("image '{}': no label file ({} or {})", image, xml.string(), txt.string()));
  if (has_txt) {
    std::vector<Grasp> grasps = read_txt_labels(txt.string());
    const std::vector<std::string> problems = grasp_problems(grasps, input_size);
    if (!problems.empty()) throw label_error(txt.string(), problems);
    return grasps;
  }
  const XmlLabels raw = read_xml_labels(xml.string());
  const ImageSize size = raw.size.width > 0 && raw.size.height > 0 ? raw.size : kNbmodImageSize;
  const std::vector<std::string> problems = grasp_problems(raw.grasps, size);
  if (!problems.empty()) throw label_error(xml.string(), problems);
  const Letterbox box = letterbox_for(size, input_size);
  std::vector<Grasp> grasps;
  for (const Grasp& g : raw.grasps) grasps.push_back(to_model_space(g, box));
  return grasps;
}

std::vector<std::string> labelled_images(const std::string& labels_dir) {
  if (!fs::is_directory(labels_dir)) throw std::runtime_error(fmt::format("{}: no such labels folder", labels_dir));
  std::vector<std::string> images;
  for (const auto& entry : fs::recursive_directory_iterator(labels_dir)) {
    const std::string extension = entry.path().extension().string();
    if (!entry.is_regular_file() || (extension != ".xml" && extension != ".txt")) continue;
    images.push_back(fs::relative(entry.path(), labels_dir).replace_extension().generic_string());
  }
  std::sort(images.begin(), images.end());
  images.erase(std::unique(images.begin(), images.end()), images.end());
  return images;
}

PredictionScore score_predictions(const std::string& csv_path, const std::string& labels_dir, ImageSize input_size,
                                  DuplicateRows duplicates) {
  const std::vector<Prediction> rows = read_predictions_csv(csv_path);
  if (rows.empty()) throw std::runtime_error(fmt::format("{}: no prediction rows", csv_path));
  PredictionScore out;
  out.rows = rows.size();
  // The row scored for each image: the first, or the more confident of two.
  std::map<std::string, const Prediction*> scored;
  for (const Prediction& p : rows) {
    auto [it, first] = scored.emplace(p.image, &p);
    if (first) continue;
    if (duplicates == DuplicateRows::kRefuse)
      throw std::runtime_error(fmt::format(
          "{}: line {}: a second row for image '{}' (the first is line {}): the metric scores one box per image "
          "(--duplicates most-confident keeps the most confident)",
          csv_path, p.line, p.image, it->second->line));
    ++out.dropped;
    if (p.confidence > it->second->confidence) it->second = &p;
  }
  for (const auto& [image, p] : scored) {
    std::vector<Grasp> labels;
    try {
      labels = read_model_space_labels(labels_dir, image, input_size);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(fmt::format("{}: line {}: {}", csv_path, p->line, e.what()));
    }
    out.metric.add(p->grasp, labels, subset_of(image));
  }
  for (const std::string& image : labelled_images(labels_dir)) {
    if (scored.count(image)) continue;
    out.missing.push_back(image);
    out.metric.add_miss(subset_of(image));
  }
  return out;
}

}  // namespace ragrasp
