#pragma once
// Scoring a predictions file against a labels directory (docs/method.md §5).
//
// The CSV: header `image,cx,cy,w,h,theta_deg` (or with a last column `confidence`), then one row per box, in
// model-input pixels (416 space), theta in degrees (any value: it is wrapped into [0, 180)); w and h must not
// be negative. No quoting: image names hold no commas. `image` names the label file without its extension,
// relative to the labels folder, e.g. `000035r` or `single-simple/000035r` (`./single-simple/000035r` is the
// same image; a name outside the folder is refused).
//
// The metric scores one box per image: an image with several rows is refused (a file of junk rows ahead of
// the real ones would score the junk) unless DuplicateRows::kMostConfident asks to keep the most confident
// row (the highest `confidence`, or without that column the first row, the file's order then being the
// confidence order), counting the rows it dropped. Every labelled image counts: one without a row is scored
// as wrong, so that skipping hard images cannot raise the accuracy.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/metric.h"

namespace ragrasp {

struct Prediction {
  std::string image;
  Grasp grasp;            // model-input space, theta in radians in [0, pi)
  double confidence = 0;  // 0 when the CSV has no confidence column
  int line = 0;           // its line in the CSV, for messages
};

// Every row in file order. Throws std::runtime_error naming the file and line on bad input.
std::vector<Prediction> read_predictions_csv(const std::string& path);

// The labels of one image in model-input space, from <labels_dir>/<image>.xml (NBMOD XML in raw-image
// pixels: converted with letterbox_for(its <size>, or 640x480 when absent) and to_model_space) or from
// <labels_dir>/<image>.txt (the authors' format, already in model space). Both are held to the same rules
// (datasets/label_io.h: grasp_problems). Throws std::runtime_error naming the file when neither or both
// exist, or when the labels break a rule.
std::vector<Grasp> read_model_space_labels(const std::string& labels_dir, const std::string& image,
                                           ImageSize input_size);

// The images that `labels_dir` labels: the relative paths of its .xml and .txt files (any depth) without the
// extension, sorted.
std::vector<std::string> labelled_images(const std::string& labels_dir);

enum class DuplicateRows { kRefuse, kMostConfident };
constexpr std::array<Choice<DuplicateRows>, 2> choice_names(DuplicateRows) {
  return {{{DuplicateRows::kRefuse, "refuse"}, {DuplicateRows::kMostConfident, "most-confident"}}};
}

struct PredictionScore {
  MetricAccumulator metric;          // every labelled image: those with a row and those without
  std::size_t rows = 0;              // rows in the CSV
  std::size_t dropped = 0;           // rows left out as less confident boxes of an image (kMostConfident)
  std::vector<std::string> missing;  // labelled images without a row, each scored as wrong
};

// An image named `<dir>/<stem>` is also counted under the subset `<dir>`. Throws std::runtime_error naming the
// CSV, its line and the image when an image has no label file or bad labels, when an image has several rows
// and `duplicates` is kRefuse, and when the CSV has no rows.
PredictionScore score_predictions(const std::string& csv_path, const std::string& labels_dir,
                                  ImageSize input_size = square_input(kPaperInputSize),
                                  DuplicateRows duplicates = DuplicateRows::kRefuse);

}  // namespace ragrasp
