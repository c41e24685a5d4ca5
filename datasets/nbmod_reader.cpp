#include "datasets/nbmod_reader.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;

namespace ragrasp {
namespace {

// One stem of one subset as found on disk, before any file is opened.
struct Candidate {
  std::string subset, stem;
  std::string image_path, label_path, depth_path;  // empty where the file is absent
};

struct Checked {
  NbmodSample sample;
  std::vector<DataIssue> issues;
};

// Exceptions from the label reader start with the path, which the issue already names.
std::string without_path(const std::string& message, const std::string& path) {
  const std::string prefix = path + ": ";
  return message.compare(0, prefix.size(), prefix) == 0 ? message.substr(prefix.size()) : message;
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

std::string stem_without_r(const std::string& stem) {
  return !stem.empty() && stem.back() == 'r' ? stem.substr(0, stem.size() - 1) : stem;
}

// Files of one folder with the given extension, by stem; other non-hidden files go to `others`.
std::map<std::string, std::string> list_files(const fs::path& dir, const std::string& extension,
                                              std::vector<std::string>& others) {
  std::map<std::string, std::string> by_stem;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const fs::path& p = entry.path();
    if (p.filename().string().front() == '.') continue;
    if (entry.is_regular_file() && p.extension() == extension)
      by_stem[p.stem().string()] = p.string();
    else
      others.push_back(p.string());
  }
  return by_stem;
}

std::vector<DataIssue> check_grasps(const std::string& label_path, const XmlLabels& labels, ImageSize image) {
  std::vector<DataIssue> issues;
  if (labels.size.width > 0 && labels.size.height > 0 &&
      (labels.size.width != image.width || labels.size.height != image.height))
    issues.push_back({label_path, fmt::format("<size> {}x{} differs from the image's {}x{}", labels.size.width,
                                              labels.size.height, image.width, image.height)});
  for (std::string& problem : grasp_problems(labels.grasps, image)) issues.push_back({label_path, std::move(problem)});
  return issues;
}

// Opens every file of a candidate that has an image and a label file. Never throws.
Checked check(const Candidate& c) {
  Checked out;
  out.sample = NbmodSample{c.subset, c.stem, c.image_path, c.label_path, c.depth_path, {}, {}, {}, {}, {}};
  try {
    const cv::Mat image = cv::imread(c.image_path, cv::IMREAD_COLOR);
    if (image.empty()) {
      out.issues.push_back({c.image_path, "image does not decode (corrupt or not an image)"});
    } else {
      out.sample.image_size = ImageSize{image.cols, image.rows};
    }
  } catch (const std::exception& e) {
    out.issues.push_back({c.image_path, fmt::format("image does not decode: {}", e.what())});
  }
  XmlLabels labels;
  bool parsed = false;
  try {
    labels = read_xml_labels(c.label_path);
    parsed = true;
  } catch (const std::exception& e) {
    out.issues.push_back({c.label_path, fmt::format("bad label file: {}", without_path(e.what(), c.label_path))});
  }
  if (parsed && out.sample.image_size.width > 0) {
    std::vector<DataIssue> grasp_issues = check_grasps(c.label_path, labels, out.sample.image_size);
    out.issues.insert(out.issues.end(), grasp_issues.begin(), grasp_issues.end());
    out.sample.grasps = std::move(labels.grasps);
    out.sample.centre_offsets = std::move(labels.centre_offsets);
    out.sample.object_ids = std::move(labels.object_ids);
  }
  if (!c.depth_path.empty() && out.sample.image_size.width > 0)
    if (std::optional<DataIssue> issue = depth_issue(c.depth_path, out.sample.image_size))
      out.issues.push_back(std::move(*issue));
  return out;
}

}  // namespace

std::optional<DataIssue> depth_issue(const std::string& depth_path, ImageSize image) {
  try {
    const cv::Mat depth = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
    if (depth.empty()) return DataIssue{depth_path, "depth image does not decode"};
    if (depth.cols != image.width || depth.rows != image.height)
      return DataIssue{depth_path, fmt::format("depth is {}x{}, the image {}x{}", depth.cols, depth.rows, image.width,
                                               image.height)};
  } catch (const std::exception& e) {
    return DataIssue{depth_path, fmt::format("depth image does not decode: {}", e.what())};
  }
  return std::nullopt;
}

const std::vector<std::string>& nbmod_subsets() {
  static const std::vector<std::string> subsets = {kSingleSimpleFolder, kSingleComplexFolder, kMultiObjectFolder};
  return subsets;
}

namespace {
// The paper's code of each subset folder, in the order of nbmod_subsets().
constexpr const char* kSubsetCodes[] = {"SSS", "NSS", "MOS"};
}  // namespace

std::string nbmod_subset_folder(const std::string& name_or_code) {
  for (std::size_t i = 0; i < nbmod_subsets().size(); ++i)
    if (name_or_code == kSubsetCodes[i]) return nbmod_subsets()[i];
  return name_or_code;
}

std::vector<std::string> nbmod_subset_folders(const std::vector<std::string>& names_or_codes) {
  std::vector<std::string> folders;
  for (const std::string& s : names_or_codes) folders.push_back(nbmod_subset_folder(s));
  return folders;
}

std::string subset_code(const std::string& folder) {
  for (std::size_t i = 0; i < nbmod_subsets().size(); ++i)
    if (folder == nbmod_subsets()[i]) return kSubsetCodes[i];
  return folder;
}

std::string nbmod_depth_path(const std::string& root, const std::string& pattern, const std::string& subset,
                             const std::string& stem) {
  if (pattern.empty()) return "";
  std::string relative = pattern;
  replace_all(relative, "{subset}", subset);
  replace_all(relative, "{stem_without_r}", stem_without_r(stem));
  replace_all(relative, "{stem}", stem);
  return (fs::path(root) / relative).string();
}

NbmodScan scan_nbmod(const std::string& root, const NbmodReaderOptions& options) {
  if (!fs::is_directory(root)) throw std::runtime_error(fmt::format("NBMOD root {}: not a folder", root));
  NbmodScan scan;
  std::vector<Candidate> candidates;  // complete pairs, to be opened
  std::vector<DataIssue> listing_issues;
  std::set<std::string> depth_files;  // claimed by a sample: not "unexpected" in img/
  std::vector<std::string> others;

  for (const std::string& requested : options.subsets) {
    const std::string subset = nbmod_subset_folder(requested);
    const fs::path img_dir = fs::path(root) / "img" / subset, label_dir = fs::path(root) / "label" / subset;
    std::map<std::string, std::string> images, labels;
    for (const fs::path& dir : {img_dir, label_dir}) {
      if (!fs::is_directory(dir)) listing_issues.push_back({dir.string(), "subset folder missing"});
    }
    if (fs::is_directory(img_dir)) images = list_files(img_dir, ".png", others);
    if (fs::is_directory(label_dir)) labels = list_files(label_dir, ".xml", others);

    // A PNG in img/ whose stem does not end in 'r' is not an RGB image (it may be a depth image).
    for (auto it = images.begin(); it != images.end();) {
      if (it->first.back() != 'r') {
        others.push_back(it->second);
        it = images.erase(it);
      } else {
        ++it;
      }
    }
    std::set<std::string> stems;
    for (const auto& kv : images) stems.insert(kv.first);
    for (const auto& kv : labels) stems.insert(kv.first);
    for (const std::string& stem : stems) {
      const auto image = images.find(stem), label = labels.find(stem);
      if (label == labels.end()) {
        listing_issues.push_back(
            {image->second, fmt::format("no label file (expected {})", (label_dir / (stem + ".xml")).string())});
        ++scan.report.skipped;
        continue;
      }
      if (image == images.end()) {
        listing_issues.push_back(
            {label->second, fmt::format("no image (expected {})", (img_dir / (stem + ".png")).string())});
        ++scan.report.skipped;
        continue;
      }
      Candidate c{subset, stem, image->second, label->second, ""};
      const std::string depth = nbmod_depth_path(root, options.depth_pattern, subset, stem);
      if (!depth.empty() && fs::is_regular_file(depth)) {
        c.depth_path = fs::path(depth).lexically_normal().string();
        depth_files.insert(c.depth_path);
      }
      candidates.push_back(std::move(c));
    }
  }
  for (const std::string& other : others) {
    if (depth_files.count(fs::path(other).lexically_normal().string())) continue;
    listing_issues.push_back({other,
                              "unexpected file: neither an RGB image (<stem>r.png) nor a label file "
                              "(<stem>.xml) nor the depth of a sample (check the depth pattern)"});
    ++scan.report.skipped;
  }

  std::vector<Checked> checked(candidates.size());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads)
  for (long i = 0; i < static_cast<long>(candidates.size()); ++i) checked[i] = check(candidates[i]);

  std::vector<DataIssue> issues = std::move(listing_issues);
  for (Checked& c : checked) {
    if (c.issues.empty()) {
      scan.samples.push_back(std::move(c.sample));
    } else {
      issues.insert(issues.end(), c.issues.begin(), c.issues.end());
      ++scan.report.skipped;
    }
  }
  // By path: the problems of one file stay together, whatever stage found them.
  std::stable_sort(issues.begin(), issues.end(),
                   [](const DataIssue& a, const DataIssue& b) { return a.file < b.file; });
  scan.report.issues = std::move(issues);
  scan.report.kept = scan.samples.size();
  enforce_policy(scan.report, options.policy, fmt::format("NBMOD tree {}", root));
  return scan;
}

}  // namespace ragrasp
