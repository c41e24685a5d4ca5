#pragma once
// Scoring a predictions file against a labels directory (docs/method.md §5).
//
// The CSV: header `image,cx,cy,w,h,theta_deg`, then one row per box, in model-input pixels (416 space),
// theta in degrees (any value: it is wrapped into [0, 180)). No quoting: image names hold no commas.
// `image` names the label file without its extension, e.g. `000035r` or `single-simple/000035r`.
// Several rows for one image are allowed; the first of them is taken as the most confident box and
// the others are ignored, as the metric scores one box per image.
#include <string>
#include <vector>

#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/metric.h"

namespace ragrasp {

struct Prediction {
  std::string image;
  Grasp grasp;   // model-input space, theta in radians in [0, pi)
  int line = 0;  // its line in the CSV, for messages
};

// Every row in file order. Throws std::runtime_error naming the file and line on bad input.
std::vector<Prediction> read_predictions_csv(const std::string& path);

// The labels of one image in model-input space, from <labels_dir>/<image>.xml (NBMOD XML in raw-image
// pixels: converted with letterbox_for(its <size>, or 640x480 when absent) and to_model_space) or from
// <labels_dir>/<image>.txt (the authors' format, already in model space). Throws std::runtime_error when
// neither or both exist.
std::vector<Grasp> read_model_space_labels(const std::string& labels_dir, const std::string& image, int input_size);

// Scores the first row of every image in the CSV. An image named `<dir>/<stem>` is also counted under
// the subset `<dir>`. Throws std::runtime_error naming the CSV, line and image when an image has no
// label file, and when the CSV has no rows.
MetricAccumulator score_predictions(const std::string& csv_path, const std::string& labels_dir,
                                    int input_size = kPaperInputSize);

}  // namespace ragrasp
