#include "ragrasp/eval/predictions_io.h"

#include <fmt/format.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string_view>

#include "datasets/label_io.h"
#include "datasets/letterbox.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader = "image,cx,cy,w,h,theta_deg";
constexpr ImageSize kNbmodImageSize{640, 480};  // for XMLs without <size>

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> fields;
  for (size_t start = 0;;) {
    const size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// Locale-independent and strict: the whole field must be the number.
bool parse_number(std::string_view field, double& value) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), value);
  return !field.empty() && ec == std::errc() && end == field.data() + field.size();
}

}  // namespace

std::vector<Prediction> read_predictions_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open file ({})", path, std::strerror(errno)));
  std::string line;
  if (!std::getline(in, line) || trim(line) != kHeader)
    throw std::runtime_error(fmt::format("{}: line 1: expected the header '{}', got '{}'", path, kHeader, trim(line)));

  constexpr const char* kColumns[] = {"image", "cx", "cy", "w", "h", "theta_deg"};
  std::vector<Prediction> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> fields = split_commas(line);
    if (fields.size() != 6)
      throw std::runtime_error(fmt::format("{}: line {}: expected 6 fields, got {}", path, number, fields.size()));
    if (fields[0].empty()) throw std::runtime_error(fmt::format("{}: line {}: empty image name", path, number));
    double v[5];
    for (int i = 0; i < 5; ++i) {
      if (!parse_number(fields[i + 1], v[i]))
        throw std::runtime_error(
            fmt::format("{}: line {}: {} is not a number: '{}'", path, number, kColumns[i + 1], fields[i + 1]));
      if (!std::isfinite(v[i]))
        throw std::runtime_error(
            fmt::format("{}: line {}: {} is not finite: '{}'", path, number, kColumns[i + 1], fields[i + 1]));
    }
    rows.push_back(
        Prediction{std::string(fields[0]), Grasp{v[0], v[1], v[2], v[3], wrap_pi(v[4] * kPi / 180.0)}, number});
  }
  if (in.bad()) throw std::runtime_error(fmt::format("{}: cannot read file", path));
  return rows;
}

std::vector<Grasp> read_model_space_labels(const std::string& labels_dir, const std::string& image, int input_size) {
  const fs::path xml = fs::path(labels_dir) / (image + ".xml");
  const fs::path txt = fs::path(labels_dir) / (image + ".txt");
  const bool has_xml = fs::exists(xml), has_txt = fs::exists(txt);
  if (has_xml && has_txt)
    throw std::runtime_error(
        fmt::format("image '{}': both {} and {} exist; keep one", image, xml.string(), txt.string()));
  if (has_txt) return read_txt_labels(txt.string());
  if (!has_xml)
    throw std::runtime_error(fmt::format("image '{}': no label file ({} or {})", image, xml.string(), txt.string()));

  const XmlLabels raw = read_xml_labels(xml.string());
  const ImageSize size = raw.size.width > 0 && raw.size.height > 0 ? raw.size : kNbmodImageSize;
  const Letterbox box = letterbox_for(size, input_size);
  std::vector<Grasp> grasps;
  for (const Grasp& g : raw.grasps) grasps.push_back(to_model_space(g, box));
  return grasps;
}

MetricAccumulator score_predictions(const std::string& csv_path, const std::string& labels_dir, int input_size) {
  const std::vector<Prediction> rows = read_predictions_csv(csv_path);
  if (rows.empty()) throw std::runtime_error(fmt::format("{}: no prediction rows", csv_path));
  MetricAccumulator metric;
  std::set<std::string> scored;
  for (const Prediction& p : rows) {
    if (!scored.insert(p.image).second) continue;  // a later, less confident box of the same image
    std::vector<Grasp> labels;
    try {
      labels = read_model_space_labels(labels_dir, p.image, input_size);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(fmt::format("{}: line {}: {}", csv_path, p.line, e.what()));
    }
    const size_t slash = p.image.rfind('/');
    metric.add(p.grasp, labels, slash == std::string::npos ? std::string() : p.image.substr(0, slash));
  }
  return metric;
}

}  // namespace ragrasp
