#include "datasets/prepare.h"

#include <omp.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "datasets/grasp_drawing.h"
#include "datasets/label_io.h"
#include "datasets/letterbox.h"
#include "datasets/nbmod_reader.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"

namespace fs = std::filesystem;

namespace ragrasp {
namespace {

const char* const kDepthExtensions[] = {".png", ".tiff", ".tif"};
const char* const kInfoFile = "dataset.json";

void create_folder(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create folder: {}", dir.string(), ec.message()));
}

// Reads the raw files of a scanned sample.
SampleImages read_sample_images(const NbmodSample& s) {
  SampleImages images;
  images.image = read_image(s.image_path);
  if (!s.depth_path.empty()) {
    images.depth = read_image(s.depth_path, cv::IMREAD_UNCHANGED);
    images.depth_extension = fs::path(s.depth_path).extension().string();
  }
  return images;
}

nlohmann::json issues_json(const std::vector<DataIssue>& issues) {
  nlohmann::json out = nlohmann::json::array();
  for (const DataIssue& i : issues) out.push_back({{"file", i.file}, {"problem", i.problem}});
  return out;
}

}  // namespace

std::vector<Grasp> prepare_sample(const NbmodSample& s, const SampleImages& images, const std::string& out_root,
                                  ImageSize input_size) {
  write_image(prepared_image_path(out_root, s.subset, s.stem),
              letterbox_image(images.image, input_size, cv::INTER_AREA), Flush::kByCaller);
  if (!images.depth.empty())
    // INTER_NEAREST_EXACT samples at pixel centres, like the area resize of the RGB image; plain
    // INTER_NEAREST takes floor(x / scale), which shifts the depth by up to a source pixel.
    write_image(prepared_depth_path(out_root, s.subset, s.stem, images.depth_extension),
                letterbox_image(images.depth, input_size, cv::INTER_NEAREST_EXACT), Flush::kByCaller);
  const Letterbox box = letterbox_for(s.image_size, input_size);
  std::vector<Grasp> grasps;
  grasps.reserve(s.grasps.size());
  for (const Grasp& g : s.grasps) grasps.push_back(to_model_space(g, box));
  write_txt_labels(prepared_label_path(out_root, s.subset, s.stem), grasps, &s.centre_offsets, Flush::kByCaller);
  return grasps;
}

void create_prepared_folders(const std::string& out_root, const std::vector<std::string>& subsets,
                             const std::set<std::string>& with_depth) {
  const fs::path info = fs::path(out_root) / kInfoFile;
  std::error_code ec;
  // Flushed, so that a power cut cannot bring the old file back over the new samples.
  if (fs::remove(info, ec)) flush_filesystem(out_root);
  if (ec)
    throw std::runtime_error(fmt::format("{}: cannot remove the old set's file: {}", info.string(), ec.message()));
  std::vector<fs::path> folders;
  for (const std::string& subset : subsets) {
    folders.push_back(fs::path(out_root) / "images" / subset);
    folders.push_back(fs::path(out_root) / "labels" / subset);
  }
  for (const std::string& subset : with_depth) folders.push_back(fs::path(out_root) / "depth" / subset);
  for (const fs::path& folder : folders) {
    create_folder(folder);
    remove_stale_temporaries(folder.string());
  }
}

std::string prepared_image_path(const std::string& root, const std::string& subset, const std::string& stem) {
  return (fs::path(root) / "images" / subset / (stem + ".png")).string();
}

std::string prepared_label_path(const std::string& root, const std::string& subset, const std::string& stem) {
  return (fs::path(root) / "labels" / subset / (stem + ".txt")).string();
}

std::string prepared_depth_path(const std::string& root, const std::string& subset, const std::string& stem,
                                const std::string& extension) {
  return (fs::path(root) / "depth" / subset / (stem + extension)).string();
}

std::string find_prepared_depth(const std::string& root, const std::string& subset, const std::string& stem) {
  for (const char* ext : kDepthExtensions) {
    const std::string path = prepared_depth_path(root, subset, stem, ext);
    if (fs::is_regular_file(path)) return path;
  }
  return "";
}

void check_prepare_options(const PrepareOptions& options) {
  if (options.input_size.width <= 0 || options.input_size.height <= 0)
    throw std::invalid_argument("prepare: input_size must be positive");
  if (options.subsets.empty()) throw std::invalid_argument("prepare: no subsets");
  if (!is_share(options.test_share))
    throw std::invalid_argument(fmt::format("prepare: a test share of {} (allowed: [0, 1))", options.test_share));
}

PrepareResult prepare_dataset(const std::string& raw_root, const std::string& out_root, const PrepareOptions& options) {
  check_prepare_options(options);
  const GraspSetFormat format = options.format ? *options.format : detect_format(raw_root);
  std::vector<std::string> subsets;
  NbmodScan scan;
  if (format == GraspSetFormat::kNbmod) {
    NbmodReaderOptions scan_options;
    scan_options.subsets = nbmod_subset_folders(options.subsets);
    scan_options.depth_pattern = options.depth_pattern;
    scan_options.policy = options.policy;
    scan_options.threads = options.threads;
    scan = scan_nbmod(raw_root, scan_options);
    subsets = scan_options.subsets;
  } else {
    scan = scan_grasp_set(raw_root, format, options.policy);
    subsets = {name_of(format)};
  }

  const Split split = split_samples(scan.samples, subsets, options);
  std::set<std::string> with_depth;
  for (const NbmodSample& s : scan.samples)
    if (!s.depth_path.empty()) with_depth.insert(s.subset);
  create_prepared_folders(out_root, subsets, with_depth);

  // Each iteration writes only its own files and its own slot: the output does not depend on the schedule.
  const long n = static_cast<long>(scan.samples.size());
  std::vector<std::vector<Grasp>> model_grasps(n);
  std::vector<std::string> errors(n);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    try {
      model_grasps[i] =
          prepare_sample(scan.samples[i], read_sample_images(scan.samples[i]), out_root, options.input_size);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const std::string& e : errors)
    if (!e.empty()) throw std::runtime_error(fmt::format("prepare {} -> {}: {}", raw_root, out_root, e));

  return finish_prepared_set(std::move(scan), split, model_grasps, raw_root, name_of(format), out_root, options);
}

Split split_samples(const std::vector<NbmodSample>& samples, const std::vector<std::string>& subsets,
                    const PrepareOptions& options) {
  std::map<std::string, std::vector<std::string>> stems;
  for (const std::string& subset : subsets) stems[subset];
  for (const NbmodSample& s : samples) stems[s.subset].push_back(s.stem);
  SplitOptions split_options;
  split_options.seed = options.seed;
  split_options.test_per_subset = options.test_per_subset;
  split_options.test_share = options.test_share;
  split_options.validation_share = options.validation_share;
  return make_split(stems, split_options);
}

PrepareResult finish_prepared_set(NbmodScan scan, const Split& split,
                                  const std::vector<std::vector<Grasp>>& model_grasps, const std::string& source,
                                  const std::string& format, const std::string& out_root,
                                  const PrepareOptions& options) {
  const long n = static_cast<long>(scan.samples.size());
  DatasetInfo info;
  info.input_size = options.input_size;
  info.source = source;
  info.format = format;
  info.skipped = scan.report.issues;
  double sum_w = 0, sum_h = 0;
  std::size_t n_train = 0;
  for (long i = 0; i < n; ++i) {
    const NbmodSample& s = scan.samples[i];
    const SubsetSplit& lists = split.subsets.at(s.subset);
    const auto holds = [&](const std::vector<std::string>& list) {
      return std::binary_search(list.begin(), list.end(), s.stem);
    };
    const char* part = holds(lists.test) ? "test" : holds(lists.validation) ? "validation" : "train";
    SplitCounts& c = info.counts[s.subset][part];
    ++c.images;
    c.grasps += model_grasps[i].size();
    info.grasps += model_grasps[i].size();
    if (part != std::string("train")) continue;
    for (const Grasp& g : model_grasps[i]) {
      sum_w += g.w;
      sum_h += g.h;
      ++n_train;
    }
  }
  if (n_train == 0)
    throw std::runtime_error(
        fmt::format("prepare {}: no training labels left to compute the anchors from (test_per_subset {})", source,
                    options.test_per_subset));
  info.anchor_w = sum_w / static_cast<double>(n_train);
  info.anchor_h = sum_h / static_cast<double>(n_train);

  flush_filesystem(out_root);  // the samples' files, before anything that marks the set as written
  write_split((fs::path(out_root) / "split.json").string(), split);
  nlohmann::json objects = nlohmann::json::object();
  for (const NbmodSample& s : scan.samples)
    if (!s.object.empty()) objects[s.subset][s.stem] = s.object;
  if (!objects.empty()) write_file_atomically((fs::path(out_root) / "objects.json").string(), objects.dump(1) + "\n");
  for (long i = 0; options.draw > 0 && i < std::min<long>(n, options.draw); ++i) {
    const NbmodSample& s = scan.samples[static_cast<std::size_t>(i * n / std::min<long>(n, options.draw))];
    const long index = &s - scan.samples.data();
    cv::Mat image = read_image(prepared_image_path(out_root, s.subset, s.stem));
    draw_grasps(image, model_grasps[index], GraspStyle{{0, 0, 255}, {255, 128, 0}, 1});
    create_folder(fs::path(out_root) / "labels-drawn");
    write_image((fs::path(out_root) / "labels-drawn" / (s.subset + "_" + s.stem + ".png")).string(), image);
  }
  write_dataset_info((fs::path(out_root) / kInfoFile).string(), info);
  return PrepareResult{std::move(info), split, std::move(scan.report)};
}

void write_dataset_info(const std::string& path, const DatasetInfo& info) {
  nlohmann::json counts = nlohmann::json::object();
  for (const auto& [subset, splits] : info.counts)
    for (const auto& [name, c] : splits) counts[subset][name] = {{"images", c.images}, {"grasps", c.grasps}};
  nlohmann::json j = {{"input_size", info.input_size},
                      {"anchor_w", info.anchor_w},
                      {"anchor_h", info.anchor_h},
                      {"counts", counts},
                      {"grasps", info.grasps},
                      {"source", info.source},
                      {"format", info.format},
                      {"augmentation", info.augmentation},
                      {"skipped", issues_json(info.skipped)}};
  write_file_atomically(path, j.dump(1) + "\n");
}

DatasetInfo read_dataset_info(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open (not a prepared set?)", path));
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    DatasetInfo info;
    info.input_size = j.at("input_size").get<ImageSize>();
    info.anchor_w = j.at("anchor_w").get<double>();
    info.anchor_h = j.at("anchor_h").get<double>();
    for (const auto& [subset, splits] : j.at("counts").items())
      for (const auto& [name, c] : splits.items())
        info.counts[subset][name] = SplitCounts{c.at("images").get<std::size_t>(), c.at("grasps").get<std::size_t>()};
    info.grasps = j.at("grasps").get<std::size_t>();
    info.source = j.value("source", "");
    info.format = j.value("format", "nbmod");
    info.augmentation = j.value("augmentation", "");
    for (const nlohmann::json& i : j.at("skipped"))
      info.skipped.push_back({i.at("file").get<std::string>(), i.at("problem").get<std::string>()});
    if (info.input_size.width <= 0 || info.input_size.height <= 0 || !(info.anchor_w > 0) || !(info.anchor_h > 0))
      throw std::runtime_error(fmt::format("{}: input_size and anchors must be positive", path));
    return info;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a dataset.json: {}", path, e.what()));
  }
}

PreparedDataset load_prepared(const std::string& root) {
  PreparedDataset set;
  set.root = root;
  set.info = read_dataset_info((fs::path(root) / kInfoFile).string());
  set.split = read_split((fs::path(root) / "split.json").string());
  nlohmann::json objects = nlohmann::json::object();
  const fs::path objects_path = fs::path(root) / "objects.json";
  if (fs::is_regular_file(objects_path)) {
    try {
      objects = nlohmann::json::parse(read_text_file(objects_path.string()));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(fmt::format("{}: not an objects file: {}", objects_path.string(), e.what()));
    }
  }
  for (const auto& [subset, s] : set.split.subsets) {
    for (const auto& [list, out] :
         {std::pair{&s.train, &set.train}, std::pair{&s.validation, &set.validation}, std::pair{&s.test, &set.test}}) {
      for (const std::string& stem : *list) {
        PreparedSample sample{
            subset, stem, "", prepared_image_path(root, subset, stem), find_prepared_depth(root, subset, stem), {}, {}};
        if (objects.contains(subset) && objects[subset].contains(stem)) {
          const nlohmann::json& object = objects[subset][stem];
          if (!object.is_string())
            throw std::runtime_error(fmt::format("{}: the object of {}/{} is {}, not a name", objects_path.string(),
                                                 subset, stem, object.dump()));
          sample.object = object.get<std::string>();
        }
        if (!fs::is_regular_file(sample.image_path))
          throw std::runtime_error(fmt::format("{}: image named by the split is missing", sample.image_path));
        const std::string label_path = prepared_label_path(root, subset, stem);
        sample.grasps = read_txt_labels(label_path, &sample.centre_offsets);
        // prepare writes only labels that pass these checks: a failure is a file edited or damaged since.
        if (const std::vector<std::string> problems = grasp_problems(sample.grasps, set.info.input_size);
            !problems.empty())
          throw std::runtime_error(fmt::format("{}: {}", label_path, problems.front()));
        out->push_back(std::move(sample));
      }
    }
  }
  return set;
}

std::vector<PreparedSample> PreparedDataset::all() const {
  std::vector<PreparedSample> out = train;
  out.insert(out.end(), validation.begin(), validation.end());
  out.insert(out.end(), test.begin(), test.end());
  return out;
}

std::vector<PreparedSample> of_subset(const std::vector<PreparedSample>& samples, const std::string& subset) {
  std::vector<PreparedSample> out;
  std::copy_if(samples.begin(), samples.end(), std::back_inserter(out),
               [&](const PreparedSample& s) { return s.subset == subset; });
  return out;
}

}  // namespace ragrasp
