#include "ragrasp/deploy/int8_calibration.h"

#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

#include "datasets/letterbox.h"
#include "datasets/prepare.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/even_spread.h"
#include "ragrasp/deploy/int8_quantization.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/io/image_folder.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/io/run_record.h"
#include "ragrasp/io/run_split.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> image_paths(const std::vector<PreparedSample>& samples) {
  std::vector<std::string> out;
  for (const PreparedSample& s : samples) out.push_back(s.image_path);
  return out;
}

std::string with_count(std::size_t picked, std::size_t of, const std::string& what) {
  return picked == of ? fmt::format("the {} {}", of, what) : fmt::format("{} of the {} {}", picked, of, what);
}

}  // namespace

Int8Calibration calibration_for(const std::string& weights, const std::string& dir) {
  Int8Calibration c;
  std::vector<std::string> all;
  std::string what;
  if (!dir.empty()) {
    if (!fs::is_directory(dir)) throw std::runtime_error(fmt::format("{}: --calibrate: no such folder", dir));
    if (fs::is_regular_file(fs::path(dir) / "dataset.json")) {
      all = image_paths(load_prepared(dir).train);
      what = "training images of " + dir;
    } else {
      all = image_files(dir);
      what = "images in " + dir;
    }
  } else {
    const fs::path run = fs::is_directory(weights) ? fs::path(weights) : fs::path(weights).parent_path();
    if (weights.empty() || !fs::is_regular_file(run / "run.json"))
      throw std::invalid_argument(fmt::format(
          "--precision int8 needs calibration images: {} is not in a run folder (no run.json beside it) whose "
          "training images could serve; name a folder of images or a prepared set with --calibrate DIR",
          weights.empty() ? "random weights are" : weights));
    const RunRecord record = read_run_record(run.string());
    all = image_paths(split_for_run(load_prepared(record.data), record).train);
    what = "training images of the run " + run.string();
  }
  if (all.empty()) throw std::invalid_argument(fmt::format("int8 calibration: no images among the {}", what));
  c.images = spread_evenly(all, kCalibrationImages);
  c.source = with_count(c.images.size(), all.size(), what);
  if (!weights.empty() && !fs::is_directory(weights) && fs::path(weights).extension() == ".ckpt")
    c.cache = (fs::path(weights).parent_path() / (fs::path(weights).stem().string() + ".int8.pt")).string();
  else if (fs::is_directory(weights))
    c.cache = (fs::path(weights) / "best.int8.pt").string();
  return c;
}

std::vector<torch::Tensor> calibration_tensors(const Int8Calibration& calibration, ImageSize input_size) {
  std::vector<torch::Tensor> out;
  for (const std::string& f : calibration.images)
    out.push_back(image_to_tensor(letterbox_image(read_image(f), input_size)).unsqueeze(0));
  return out;
}

torch::jit::Module calibrated_int8(const ModelConfig& config, models::GraspNet& net, const AnchorConfig& anchors,
                                   const Int8Calibration& calibration, bool* from_cache) {
  const std::string key = int8_key(net, calibration.images);
  if (from_cache) *from_cache = false;
  if (!calibration.cache.empty() && fs::is_regular_file(calibration.cache)) {
    ArchiveInfo info;
    try {
      torch::jit::Module kept = load_archive(calibration.cache, &info);
      if (info.int8_key == key && info.input_size == anchors.input_size) {
        if (from_cache) *from_cache = true;
        return kept;
      }
    } catch (const std::runtime_error&) {
      // An unreadable file is made again below.
    }
  }
  torch::jit::Module quantised =
      quantise_int8(config, net, anchors, calibration_tensors(calibration, anchors.input_size));
  if (!calibration.cache.empty()) {
    ArchiveInfo info = archive_info_of(config.name, anchors);
    info.frozen = true;
    info.precision = Precision::kInt8;
    info.calibration = calibration.source;
    info.int8_key = key;
    try {
      save_archive(quantised, info, calibration.cache);
    } catch (const std::runtime_error&) {
      // A read-only run folder: the calibration is made again next time.
    }
  }
  return quantised;
}

}  // namespace ragrasp
