#pragma once
// Readers for the field's two public grasp sets, Cornell and Jacquard (samples with their SOURCE.md in
// tests/data/realdata/): their label files, and their trees as the raw samples that prepare_dataset takes.
//
// ragrasp's theta turns clockwise on screen (docs/method.md §1). Cornell's preprocessed angle turns
// counter-clockwise on screen (y flipped), so theta = wrap_pi(-angle), as its SOURCE.md says. Jacquard's
// angle, in image coordinates (y down), already turns clockwise: theta = wrap_pi(angle). Its SOURCE.md
// says the opposite; the data does not: in the copied sample, 99 % of the opening's ends fall off the
// object mask with +angle and 29 % with -angle, and GG-CNN's Jacquard loader (angle -theta in its own
// counter-clockwise convention) reads it the same way. tests/base/test_realdata.cpp measures both.
// Neither set applies the w >= h rule: prepare does.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "datasets/data_issues.h"
#include "datasets/nbmod_reader.h"
#include "ragrasp/core/choices.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

// The grasp data sets `ragrasp prepare` reads besides NBMOD.
enum class GraspSetFormat { kNbmod, kCornell, kJacquard };
constexpr std::array<Choice<GraspSetFormat>, 3> choice_names(GraspSetFormat) {
  return {{{GraspSetFormat::kNbmod, "nbmod"},
           {GraspSetFormat::kCornell, "cornell"},
           {GraspSetFormat::kJacquard, "jacquard"}}};
}

// Which format the tree at `root` holds: NBMOD (img/ and label/), Cornell (pcdXXXXcpos.txt files, or the
// preprocessed Images/ + Annotations/ crops) or Jacquard (<k>_<id>_grasps.txt files). Throws
// std::runtime_error naming the folder when it is none of them.
GraspSetFormat detect_format(const std::string& root);

// Jacquard "_grasps.txt": one "x;y;theta_deg;opening;jaw_size" line per grasp (CRLF allowed);
// w = opening, h = jaw size. Throws std::runtime_error naming the file and line.
std::vector<Grasp> read_jacquard_grasps(const std::string& path);
// Cornell preprocessed by the ivalab scripts: "cls x_min y_min x_max y_max" with the unrotated box around
// the centre; w = x_max - x_min is the first Cornell edge (the opening), h = y_max - y_min, and the angle
// is (cls - 1) * 10 - 90 degrees, quantised to 10-degree bins. Class 0 (no orientation) is refused.
std::vector<Grasp> read_cornell_preprocessed(const std::string& path);
// Cornell's own "pcdXXXXcpos.txt": four "x y" lines per rectangle, its corners in order; the first edge is
// the opening (w), the second the jaw (h), theta the first edge's angle in image coordinates (clockwise on
// screen, as ragrasp's). Throws std::runtime_error naming the file and line (a NaN corner among them).
std::vector<Grasp> read_cornell_cpos(const std::string& path);
// Cornell's "z.txt": one "<image number> <object id> [name ...]" line per image. Returns image number ->
// object id. Throws std::runtime_error naming the file and line.
std::map<int, std::string> read_cornell_objects(const std::string& path);

// The samples of a Cornell or Jacquard tree in the raw-sample form prepare takes (every image decoded, its
// labels and depth checked as NBMOD's are), one subset named after the format ("cornell", "jacquard"), stems
// sorted, each with the object it shows: Jacquard's object folder; Cornell's object from a z.txt in the tree
// where there is one, else the source image (pcdXXXX), so that the crops of one image stay together. Bad
// files are reported; `policy` decides whether they are skipped or refused.
//   Jacquard: <root>/<object id>/<k>_<object id>_RGB.png with _grasps.txt and, when present,
//             _perfect_depth.tiff.
//   Cornell:  pcdXXXXr.png with pcdXXXXcpos.txt and, when present, pcdXXXXd.tiff, in any folder below root;
//             or <root>/Images/<stem>.png with <root>/Annotations/<stem>.txt (the preprocessed crops).
NbmodScan scan_grasp_set(const std::string& root, GraspSetFormat format, BadDataPolicy policy = BadDataPolicy::skip);

}  // namespace ragrasp
