#pragma once
// A raw grasp data set (NBMOD, Cornell or Jacquard) -> model-ready set (docs/method.md §2), and the reader of
// such a set.
//
// Layout of a prepared set:
//   images/<subset>/<stem>.png    letterboxed to the input size (area interpolation)
//   depth/<subset>/<stem>.<ext>   letterboxed with INTER_NEAREST_EXACT (pixel centres), same extension as
//                                 the raw depth (optional)
//   labels/<subset>/<stem>.txt    the authors' TXT format, model-input pixels, w >= h, theta in [0, pi),
//                                 and each grasp's centre offset when the raw labels have them
//   split.json                    the seeded train/validation/test split (datasets/split.h)
//   objects.json                  {subset: {stem: object}}, when the data set says which object each image shows
//   labels-drawn/<subset>_<stem>.png  a few prepared images with their labels drawn (PrepareOptions::draw)
//   dataset.json                  input size, anchors, counts, skipped files; written last, so its
//                                 presence means the set is complete
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/data_issues.h"
#include "datasets/realdata_reader.h"
#include "datasets/split.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

struct PrepareOptions {
  // The raw tree's format (datasets/realdata_reader.h); none: detected from the tree.
  std::optional<GraspSetFormat> format;
  ImageSize input_size = square_input(kPaperInputSize);
  std::size_t test_per_subset = kDefaultTestPerSubset;
  // > 0: the test images are this share of each subset instead (Cornell and Jacquard have no fixed split).
  double test_share = 0;
  // Of each subset's non-test images, held out as validation (datasets/split.h).
  double validation_share = kDefaultValidationShare;
  std::uint64_t seed = kDefaultSplitSeed;
  // The paper's accuracy tables use SSS and NSS only. Folder names or codes (SSS, NSS, MOS); MOS, when
  // listed, goes to training only.
  std::vector<std::string> subsets = {kSingleSimpleFolder, kSingleComplexFolder};
  BadDataPolicy policy = BadDataPolicy::skip;
  int threads = 0;  // OpenMP threads over images; 0: OpenMP's default. The output does not depend on it.
  std::string depth_pattern = kDefaultDepthPattern;  // see NbmodReaderOptions
  // > 0: so many prepared images, spread over the set, are drawn with their labels into labels-drawn/, to
  // see that a conversion put the grasps on the objects.
  int draw = 0;
};

struct SplitCounts {
  std::size_t images = 0, grasps = 0;
};

// The content of dataset.json.
struct DatasetInfo {
  ImageSize input_size;               // in dataset.json one number for a square, else [width, height]
  double anchor_w = 0, anchor_h = 0;  // mean w and h of the training labels, model-input pixels
  std::map<std::string, std::map<std::string, SplitCounts>> counts;  // subset -> "train"/"validation"/"test" -> counts
  std::size_t grasps = 0;                                            // over every split and subset
  std::string source;              // the raw root (or the prepared set an augmented one came from)
  std::string format;              // of the raw tree: nbmod, cornell or jacquard
  std::string augmentation;        // empty, or what augment_offline did
  std::vector<DataIssue> skipped;  // files left out, with the reason
};

struct PrepareResult {
  DatasetInfo info;
  Split split;
  DataReport report;  // for the caller to print
};

// Throws std::runtime_error under refuse when the scan found bad data (nothing is written then), when no
// training label is left to compute anchors from, or when a file cannot be written.
PrepareResult prepare_dataset(const std::string& raw_root, const std::string& out_root,
                              const PrepareOptions& options = {});

// The steps of prepare_dataset, for a source that holds its samples' images in memory (datasets/synthetic_set.h).
// A sample's decoded images: RGB in OpenCV's BGR order, and its depth (empty: none), written with depth_extension.
struct SampleImages {
  cv::Mat image, depth;
  std::string depth_extension = ".png";
};
// Throws std::invalid_argument for options that no set can be prepared by (a size or test share out of range, no
// subsets).
void check_prepare_options(const PrepareOptions& options);
// The seeded split of the samples' stems (datasets/split.h); every subset listed has an entry.
Split split_samples(const std::vector<NbmodSample>& samples, const std::vector<std::string>& subsets,
                    const PrepareOptions& options);
// Removes the dataset.json of a set that out_root held before, so that a run that stops midway does not leave
// an old dataset.json over a mix of old and new files; then creates images/ and labels/ for each subset, depth/
// for those in with_depth, with any temporary files that a killed run left there removed. Call it before
// writing any sample.
void create_prepared_folders(const std::string& out_root, const std::vector<std::string>& subsets,
                             const std::set<std::string>& with_depth);
// Writes one sample's letterboxed image, depth and model-space labels; returns those labels. The sample's
// grasps are in the pixels of its image_size. Thread-safe across samples. The files are flushed to the disk by
// finish_prepared_set, all at once (Flush::kByCaller).
std::vector<Grasp> prepare_sample(const NbmodSample& s, const SampleImages& images, const std::string& out_root,
                                  ImageSize input_size);
// Once prepare_sample has written every sample of scan (model_grasps[i] what it returned for scan.samples[i]):
// their files flushed to the disk, the anchors and counts, split.json, objects.json, the drawings, and
// dataset.json last, so that a set with a dataset.json has all its files on the disk. `source` and `format`
// go into dataset.json.
PrepareResult finish_prepared_set(NbmodScan scan, const Split& split,
                                  const std::vector<std::vector<Grasp>>& model_grasps, const std::string& source,
                                  const std::string& format, const std::string& out_root,
                                  const PrepareOptions& options);

void write_dataset_info(const std::string& path, const DatasetInfo& info);
DatasetInfo read_dataset_info(const std::string& path);

struct PreparedSample {
  std::string subset, stem;
  std::string object;  // the object the image shows (objects.json); empty when the set does not say
  std::string image_path;
  std::string depth_path;              // empty when the set has no depth for it
  std::vector<Grasp> grasps;           // model-input pixels
  std::vector<double> centre_offsets;  // one per grasp when the labels have them, else empty
};

struct PreparedDataset {
  std::string root;
  DatasetInfo info;
  Split split;
  std::vector<PreparedSample> train, validation, test;  // subsets in name order, stems sorted
  std::vector<PreparedSample> all() const;              // train, validation and test, in that order
};

// Reads dataset.json, split.json and every label file the split names.
// Throws std::runtime_error naming a missing or bad file.
PreparedDataset load_prepared(const std::string& root);

// The samples of one subset, in order.
std::vector<PreparedSample> of_subset(const std::vector<PreparedSample>& samples, const std::string& subset);

// Paths inside a prepared set.
std::string prepared_image_path(const std::string& root, const std::string& subset, const std::string& stem);
std::string prepared_label_path(const std::string& root, const std::string& subset, const std::string& stem);
// The depth file of a sample if one exists ("" otherwise).
std::string find_prepared_depth(const std::string& root, const std::string& subset, const std::string& stem);
std::string prepared_depth_path(const std::string& root, const std::string& subset, const std::string& stem,
                                const std::string& extension);

}  // namespace ragrasp
