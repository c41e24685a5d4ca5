#pragma once
// Scans a raw NBMOD tree (docs/method.md §2) and checks every sample:
//   <root>/img/<subset>/<stem>.png      RGB image, stem ends in 'r' (e.g. 000035r)
//   <root>/label/<subset>/<stem>.xml    roLabelImg XML, pixels of the raw image
//   depth (optional)                    a pattern relative to <root>, see NbmodReaderOptions
// Bad data goes into a DataReport; the policy decides whether it is skipped or refused.
#include <optional>
#include <string>
#include <vector>

#include "datasets/data_issues.h"
#include "datasets/label_io.h"
#include "datasets/nbmod_subsets.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

// The authors' folder names, in the order SSS, NSS, MOS.
const std::vector<std::string>& nbmod_subsets();
// Maps the paper's codes SSS, NSS, MOS to folder names; any other name is returned unchanged.
std::string nbmod_subset_folder(const std::string& name_or_code);
// The same for each of a list, in its order.
std::vector<std::string> nbmod_subset_folders(const std::vector<std::string>& names_or_codes);
// The inverse: a folder name to its code SSS, NSS or MOS; other names unchanged.
std::string subset_code(const std::string& folder);

struct NbmodSample {
  std::string subset;  // folder name, e.g. "single-simple"
  std::string stem;    // file name without extension, e.g. "000035r"
  std::string image_path;
  std::string label_path;
  std::string depth_path;  // empty when the sample has no depth image
  ImageSize image_size;
  std::vector<Grasp> grasps;           // raw-image pixels, as written in the XML (no swap, no wrap)
  std::vector<double> centre_offsets;  // one per grasp when the XML has them, else empty
  std::string object;                  // the object shown, where the data set says (not NBMOD); else empty
  std::vector<int> object_ids;         // which object of the scene each grasp is, when the XML says; else empty
};

// Where NBMOD's depth images are looked for by default: a pattern of NbmodReaderOptions::depth_pattern.
inline constexpr const char* kDefaultDepthPattern = "depth/{subset}/{stem_without_r}d.png";

struct NbmodReaderOptions {
  // Subset folders (or codes SSS/NSS/MOS) to scan, in this order.
  std::vector<std::string> subsets = nbmod_subsets();
  // Depth path relative to the root. Placeholders: {subset}, {stem} (000035r), {stem_without_r} (000035).
  // NBMOD does not document its depth naming; for depth beside the RGB image, use
  // "img/{subset}/{stem_without_r}d.png". Empty: no depth. A missing depth file is not an error.
  std::string depth_pattern = kDefaultDepthPattern;
  BadDataPolicy policy = BadDataPolicy::skip;
  int threads = 0;  // images are decoded in parallel; 0: OpenMP's default
};

struct NbmodScan {
  std::vector<NbmodSample> samples;  // the good ones: subsets in option order, stems sorted
  DataReport report;
};

// Every image is decoded and every label file parsed. A sample is bad (reported, then skipped or
// refused) when: the image does not decode; the label file is missing or does not parse; a grasp has a
// non-finite value, a non-positive side or a centre outside [0, width] x [0, height]; the label file has
// no grasps; the XML's <size> disagrees with the image; the depth file exists but does not decode or has
// another size. A label file without an image, a file in img/ or label/ that is neither (hidden files
// are ignored) and a missing subset folder are reported as well.
// Throws std::runtime_error when the root does not exist, or, under refuse, when anything was reported.
NbmodScan scan_nbmod(const std::string& root, const NbmodReaderOptions& options = {});

// The problem with a sample's depth file, if any: it does not decode, or its size is not the image's. Never
// throws: a reader reports the problem under its policy.
std::optional<DataIssue> depth_issue(const std::string& depth_path, ImageSize image);

// The depth path that `pattern` gives for one sample ("" when the pattern is empty).
std::string nbmod_depth_path(const std::string& root, const std::string& pattern, const std::string& subset,
                             const std::string& stem);

}  // namespace ragrasp
