#pragma once
// Readers for two public grasp sets, Cornell and Jacquard (samples with their SOURCE.md in
// tests/data/realdata/), and an export of their samples as a raw NBMOD tree, so that prepare_dataset can take
// them.
//
// ragrasp's theta turns clockwise on screen (docs/method.md §1). Cornell's preprocessed angle turns
// counter-clockwise on screen (y flipped), so theta = wrap_pi(-angle), as its SOURCE.md says. Jacquard's
// angle, in image coordinates (y down), already turns clockwise: theta = wrap_pi(angle). Its SOURCE.md
// says the opposite; the data does not: in the copied sample, 99 % of the opening's ends fall off the
// object mask with +angle and 29 % with -angle, and GG-CNN's Jacquard loader (angle -theta in its own
// counter-clockwise convention) reads it the same way. tests/base/test_realdata.cpp measures both.
// Neither set applies the w >= h rule: prepare does.
#include <string>
#include <vector>

#include "ragrasp/core/grasp.h"

namespace ragrasp {

struct RealSample {
  std::string stem;  // "<k>_<object id>" (Jacquard), "pcd0100r_preprocessed_1" (Cornell)
  std::string image_path;
  std::string depth_path;     // empty when the set has none
  std::vector<Grasp> grasps;  // pixels of the image
};

// Jacquard "_grasps.txt": one "x;y;theta_deg;opening;jaw_size" line per grasp (CRLF allowed);
// w = opening, h = jaw size. Throws std::runtime_error naming the file and line.
std::vector<Grasp> read_jacquard_grasps(const std::string& path);
// Cornell preprocessed by the ivalab scripts: "cls x_min y_min x_max y_max" with the unrotated box around
// the centre; w = x_max - x_min is the first Cornell edge (the opening), h = y_max - y_min, and the angle
// is (cls - 1) * 10 - 90 degrees, quantised to 10-degree bins. Class 0 (no orientation) is refused.
std::vector<Grasp> read_cornell_preprocessed(const std::string& path);

// <root>/<object id>/<k>_<object id>_RGB.png with _grasps.txt and, when present, _perfect_depth.tiff.
// Sorted by stem. Throws std::runtime_error when an image has no grasp file.
std::vector<RealSample> scan_jacquard(const std::string& root);
// <root>/Images/<stem>.png with <root>/Annotations/<stem>.txt. Sorted by stem.
std::vector<RealSample> scan_cornell_preprocessed(const std::string& root);

// Writes img/<subset>/<stem>r.png (a copy), label/<subset>/<stem>r.xml and, for samples with depth,
// depth/<subset>/<stem>d<depth extension>: for Jacquard, read it with the depth pattern
// "depth/{subset}/{stem_without_r}d.tiff". Throws std::runtime_error naming a file it cannot read or write.
void export_as_nbmod(const std::vector<RealSample>& samples, const std::string& raw_root, const std::string& subset);

}  // namespace ragrasp
