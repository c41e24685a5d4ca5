#pragma once
// Grasp label files: roLabelImg XML (NBMOD, pixels of the raw image) and the authors' intermediate TXT
// (one "cx cy w h theta_rad" line per grasp, model-input space).
//
// Both may carry one more value per grasp, its centre offset: how far the grasp lies from the middle of
// its object along the object's long axis, 0 at the middle and 1 at a tip (round fruit: 0). Weighted
// grasp labels (ragrasp/core/label_weighting.h) are computed from it. The synthetic scenes write it as
// <centre_offset> inside each <object> and as a sixth TXT column; NBMOD's own files have none.
//
// XML may also say which object of the scene each grasp belongs to, as a non-negative integer <object_id>
// inside each <object> (the multi-object metric, ragrasp/core/multi_object_metric.h, counts objects by it).
// The synthetic scenes write each label's fruit index; NBMOD's own files have none, and TXT has no column for it.
#include <string>
#include <vector>

#include "ragrasp/core/files.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/image_size.h"

namespace ragrasp {

struct XmlLabels {
  std::string filename;  // <filename>, empty when absent
  ImageSize size;        // <size>, zero when absent
  std::vector<Grasp> grasps;
  std::vector<double> centre_offsets;  // one per grasp, or empty when the file has none
  std::vector<int> object_ids;         // one per grasp, or empty when the file has none
};

// Reads a roLabelImg XML file. Throws std::runtime_error naming the file and the problem
// (unreadable, malformed XML, a missing or non-numeric field, NaN or infinite values, a centre offset
// outside [0, 1], an object id that is not a non-negative integer, or centre offsets or object ids on some
// objects only).
XmlLabels read_xml_labels(const std::string& path);
// The same, of a file's text; errors name `path`.
XmlLabels parse_xml_labels(const std::string& text, const std::string& path);
// Writes a roLabelImg XML file atomically (temporary file, then rename). Throws std::runtime_error naming the
// file, and writes nothing, when a value would not read back: a non-finite one, a centre offset outside [0, 1],
// a negative object id, or centre offsets or object ids that are not one per grasp.
void write_xml_labels(const std::string& path, const XmlLabels& labels, Flush flush = Flush::kEach);
// The text write_xml_labels writes; throws as it does, naming `path`.
std::string format_xml_labels(const XmlLabels& labels, const std::string& path);

// What is wrong with a set of grasps labelled on an image of `size`: no grasps at all, a non-finite value, a
// side that is not positive, or a centre outside [0, width] x [0, height]; one sentence per problem ("object 3:
// centre (1e+09, 2) outside the 416x416 image"), none when they are fine. The NBMOD reader and evaluate hold
// XML and TXT labels to the same rules with it.
std::vector<std::string> grasp_problems(const std::vector<Grasp>& grasps, ImageSize size);

// Reads the authors' TXT format; lines of six values carry a centre offset, which goes to
// `centre_offsets` when given (cleared first; left empty when the file has five values a line). Throws
// std::runtime_error naming the file and line on bad input, or when lines of five and six values mix.
std::vector<Grasp> read_txt_labels(const std::string& path, std::vector<double>* centre_offsets = nullptr);
// Writes five values a line, or six when `centre_offsets` is given and not empty (one per grasp).
void write_txt_labels(const std::string& path, const std::vector<Grasp>& grasps,
                      const std::vector<double>* centre_offsets = nullptr, Flush flush = Flush::kEach);

}  // namespace ragrasp
