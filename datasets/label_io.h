#pragma once
// Grasp label files: roLabelImg XML (NBMOD, pixels of the raw image) and the authors' intermediate TXT
// (one "cx cy w h theta_rad" line per grasp, model-input space).
#include <string>
#include <vector>

#include "ragrasp/grasp.h"

namespace ragrasp {

struct ImageSize {
  int width = 0, height = 0;
};

struct XmlLabels {
  std::string filename;   // <filename>, empty when absent
  ImageSize size;         // <size>, zero when absent
  std::vector<Grasp> grasps;
};

// Reads a roLabelImg XML file. Throws std::runtime_error naming the file and the problem
// (unreadable, malformed XML, a missing or non-numeric field, NaN or infinite values).
XmlLabels read_xml_labels(const std::string& path);
// Writes a roLabelImg XML file atomically (temporary file, then rename).
void write_xml_labels(const std::string& path, const XmlLabels& labels);

// Reads the authors' TXT format. Throws std::runtime_error naming the file and line on bad input.
std::vector<Grasp> read_txt_labels(const std::string& path);
void write_txt_labels(const std::string& path, const std::vector<Grasp>& grasps);

}  // namespace ragrasp
