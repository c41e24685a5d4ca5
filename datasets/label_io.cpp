#include "datasets/label_io.h"

#include "ragrasp/core/files.h"
#include "ragrasp/core/text.h"

#include <fmt/format.h>
#include <tinyxml2.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace ragrasp {
namespace {

std::runtime_error error(const std::string& path, const std::string& problem) {
  return std::runtime_error(path + ": " + problem);
}

// The text of a child element as a finite number; `where` says which object it belongs to.
double xml_number(const std::string& path, const tinyxml2::XMLElement& parent, const char* name,
                  const std::string& where) {
  const tinyxml2::XMLElement* child = parent.FirstChildElement(name);
  if (!child) throw error(path, fmt::format("{}: missing <{}>", where, name));
  const char* text = child->GetText();
  double value = 0;
  if (!text || !parse_number(text, value))
    throw error(path, fmt::format("{}: <{}> is not a number: '{}' (line {})", where, name, text ? text : "",
                                  child->GetLineNum()));
  if (!std::isfinite(value))
    throw error(path, fmt::format("{}: <{}> is not finite: '{}' (line {})", where, name, text, child->GetLineNum()));
  return value;
}

// The text of a child element as an int >= 0; `where` says which element it belongs to.
int xml_count(const std::string& path, const tinyxml2::XMLElement& parent, const char* name, const std::string& where) {
  const tinyxml2::XMLElement* child = parent.FirstChildElement(name);
  if (!child) throw error(path, fmt::format("{}: missing <{}>", where, name));
  const std::string_view text = trim(child->GetText() ? child->GetText() : "");
  int value = 0;
  if (!parse_integer(text, value) || value < 0)
    throw error(path, fmt::format("{}: <{}> is not a non-negative integer: '{}' (line {})", where, name, text,
                                  child->GetLineNum()));
  return value;
}

// One <object>: a <robndbox>, or an axis-aligned <bndbox> (roLabelImg writes those for unrotated
// boxes), which converts exactly to a rectangle at angle 0.
Grasp xml_grasp(const std::string& path, const tinyxml2::XMLElement& object, int index) {
  const std::string where = fmt::format("object {} (line {})", index, object.GetLineNum());
  Grasp g;
  if (const tinyxml2::XMLElement* box = object.FirstChildElement("robndbox")) {
    g = Grasp{xml_number(path, *box, "cx", where), xml_number(path, *box, "cy", where),
              xml_number(path, *box, "w", where), xml_number(path, *box, "h", where),
              xml_number(path, *box, "angle", where)};
  } else if (const tinyxml2::XMLElement* box = object.FirstChildElement("bndbox")) {
    const double xmin = xml_number(path, *box, "xmin", where), ymin = xml_number(path, *box, "ymin", where);
    const double xmax = xml_number(path, *box, "xmax", where), ymax = xml_number(path, *box, "ymax", where);
    g = Grasp{0.5 * (xmin + xmax), 0.5 * (ymin + ymax), xmax - xmin, ymax - ymin, 0.0};
  } else {
    throw error(path, fmt::format("{}: neither <robndbox> nor <bndbox>", where));
  }
  if (g.w < 0 || g.h < 0) throw error(path, fmt::format("{}: negative width or height", where));
  return g;
}

void check_centre_offset(const std::string& path, double offset, const std::string& where) {
  if (!(offset >= 0 && offset <= 1))
    throw error(path, fmt::format("{}: centre offset {} is outside [0, 1]", where, offset));
}

// The readers reject non-finite values and bad centre offsets, so the writers refuse to produce them.
void check_writable(const std::string& path, const std::vector<Grasp>& grasps, const std::vector<double>& offsets) {
  for (size_t i = 0; i < grasps.size(); ++i) {
    const Grasp& g = grasps[i];
    for (double v : {g.cx, g.cy, g.w, g.h, g.theta})
      if (!std::isfinite(v)) throw error(path, fmt::format("cannot write grasp {}: non-finite value", i));
  }
  if (offsets.empty()) return;
  if (offsets.size() != grasps.size())
    throw error(path, fmt::format("cannot write {} centre offsets for {} grasps", offsets.size(), grasps.size()));
  for (size_t i = 0; i < offsets.size(); ++i) check_centre_offset(path, offsets[i], fmt::format("grasp {}", i));
}

void check_object_ids(const std::string& path, size_t grasps, const std::vector<int>& ids) {
  if (ids.empty()) return;
  if (ids.size() != grasps)
    throw error(path, fmt::format("cannot write {} object ids for {} grasps", ids.size(), grasps));
  for (size_t i = 0; i < ids.size(); ++i)
    if (ids[i] < 0) throw error(path, fmt::format("cannot write grasp {}: negative object id {}", i, ids[i]));
}

}  // namespace

XmlLabels read_xml_labels(const std::string& path) { return parse_xml_labels(read_text_file(path), path); }

XmlLabels parse_xml_labels(const std::string& text, const std::string& path) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.c_str(), text.size()) != tinyxml2::XML_SUCCESS)
    throw error(path, fmt::format("malformed XML at line {}: {}", doc.ErrorLineNum(), doc.ErrorStr()));
  const tinyxml2::XMLElement* root = doc.FirstChildElement("annotation");
  if (!root) throw error(path, "no <annotation> root element");

  XmlLabels labels;
  if (const tinyxml2::XMLElement* name = root->FirstChildElement("filename"); name && name->GetText())
    labels.filename = std::string(trim(name->GetText()));
  if (const tinyxml2::XMLElement* size = root->FirstChildElement("size"))
    labels.size = ImageSize{xml_count(path, *size, "width", "<size>"), xml_count(path, *size, "height", "<size>")};
  int index = 0, with_offset = 0, with_id = 0;
  std::string without_id;  // the first object that has no <object_id>
  for (const tinyxml2::XMLElement* object = root->FirstChildElement("object"); object;
       object = object->NextSiblingElement("object"), ++index) {
    labels.grasps.push_back(xml_grasp(path, *object, index));
    const std::string where = fmt::format("object {} (line {})", index, object->GetLineNum());
    if (object->FirstChildElement("centre_offset")) {
      const double offset = xml_number(path, *object, "centre_offset", where);
      check_centre_offset(path, offset, where);
      labels.centre_offsets.resize(labels.grasps.size());
      labels.centre_offsets.back() = offset;
      ++with_offset;
    }
    if (object->FirstChildElement("object_id")) {
      labels.object_ids.resize(labels.grasps.size());
      labels.object_ids.back() = xml_count(path, *object, "object_id", where);
      ++with_id;
    } else if (without_id.empty()) {
      without_id = where;
    }
  }
  if (with_offset > 0 && with_offset != index)
    throw error(path, fmt::format("{} of {} objects have a <centre_offset>: all or none must", with_offset, index));
  if (with_id > 0 && with_id != index)
    throw error(path, fmt::format("{} of {} objects have an <object_id>, but not {}: all or none must", with_id, index,
                                  without_id));
  return labels;
}

void write_xml_labels(const std::string& path, const XmlLabels& labels, Flush flush) {
  write_file_atomically(path, format_xml_labels(labels, path), flush);
}

std::string format_xml_labels(const XmlLabels& labels, const std::string& path) {
  check_writable(path, labels.grasps, labels.centre_offsets);
  check_object_ids(path, labels.grasps.size(), labels.object_ids);
  // "{}" prints the shortest text that reads back to the same double, so a round trip is exact.
  std::string xml = "<annotation>\n";
  if (!labels.filename.empty()) {
    tinyxml2::XMLPrinter escaped(nullptr, true);
    escaped.PushText(labels.filename.c_str());
    xml += fmt::format("  <filename>{}</filename>\n", escaped.CStr());
  }
  if (labels.size.width > 0 || labels.size.height > 0)
    xml += fmt::format("  <size>\n    <width>{}</width>\n    <height>{}</height>\n  </size>\n", labels.size.width,
                       labels.size.height);
  for (size_t i = 0; i < labels.grasps.size(); ++i) {
    const Grasp& g = labels.grasps[i];
    xml += fmt::format(
        "  <object>\n    <type>robndbox</type>\n    <name>grasp</name>\n    <robndbox>\n      <cx>{}</cx>\n"
        "      <cy>{}</cy>\n      <w>{}</w>\n      <h>{}</h>\n      <angle>{}</angle>\n    </robndbox>\n",
        g.cx, g.cy, g.w, g.h, g.theta);
    if (!labels.centre_offsets.empty())
      xml += fmt::format("    <centre_offset>{}</centre_offset>\n", labels.centre_offsets[i]);
    if (!labels.object_ids.empty()) xml += fmt::format("    <object_id>{}</object_id>\n", labels.object_ids[i]);
    xml += "  </object>\n";
  }
  xml += "</annotation>\n";
  return xml;
}

std::vector<std::string> grasp_problems(const std::vector<Grasp>& grasps, ImageSize image) {
  std::vector<std::string> problems;
  if (grasps.empty()) problems.push_back("no grasps in the label file");
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const Grasp& g = grasps[i];
    if (!std::isfinite(g.cx) || !std::isfinite(g.cy) || !std::isfinite(g.w) || !std::isfinite(g.h) ||
        !std::isfinite(g.theta)) {
      problems.push_back(
          fmt::format("object {}: non-finite value ({}, {}, {}, {}, {})", i, g.cx, g.cy, g.w, g.h, g.theta));
    } else if (g.w <= 0 || g.h <= 0) {
      problems.push_back(fmt::format("object {}: non-positive side (w {}, h {})", i, g.w, g.h));
    } else if (g.cx < 0 || g.cx > image.width || g.cy < 0 || g.cy > image.height) {
      problems.push_back(
          fmt::format("object {}: centre ({}, {}) outside the {}x{} image", i, g.cx, g.cy, image.width, image.height));
    }
  }
  return problems;
}

std::vector<Grasp> read_txt_labels(const std::string& path, std::vector<double>* centre_offsets) {
  std::istringstream in(read_text_file(path));
  std::vector<Grasp> grasps;
  std::vector<double> offsets;
  std::size_t columns = 0;  // of the first line; every line must have as many
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::vector<std::string_view> tokens = split_whitespace(line);
    if (tokens.empty()) continue;
    if (tokens.size() != 5 && tokens.size() != 6)
      throw error(path, fmt::format("line {}: expected 5 values 'cx cy w h theta_rad' (and an optional centre "
                                    "offset), got {}",
                                    number, tokens.size()));
    if (columns == 0) columns = tokens.size();
    if (tokens.size() != columns)
      throw error(path, fmt::format("line {}: {} values, but the first line has {}", number, tokens.size(), columns));
    double v[6];
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      if (!parse_number(tokens[i], v[i]))
        throw error(path, fmt::format("line {}: value {} is not a number: '{}'", number, i + 1, tokens[i]));
      if (!std::isfinite(v[i]))
        throw error(path, fmt::format("line {}: value {} is not finite: '{}'", number, i + 1, tokens[i]));
    }
    grasps.push_back(Grasp{v[0], v[1], v[2], v[3], v[4]});
    if (columns == 6) {
      check_centre_offset(path, v[5], fmt::format("line {}", number));
      offsets.push_back(v[5]);
    }
  }
  if (centre_offsets) *centre_offsets = std::move(offsets);
  return grasps;
}

void write_txt_labels(const std::string& path, const std::vector<Grasp>& grasps,
                      const std::vector<double>* centre_offsets, Flush flush) {
  static const std::vector<double> none;
  const std::vector<double>& offsets = centre_offsets ? *centre_offsets : none;
  check_writable(path, grasps, offsets);
  std::string text;
  for (size_t i = 0; i < grasps.size(); ++i) {
    const Grasp& g = grasps[i];
    text += fmt::format("{} {} {} {} {}", g.cx, g.cy, g.w, g.h, g.theta);
    text += offsets.empty() ? "\n" : fmt::format(" {}\n", offsets[i]);
  }
  write_file_atomically(path, text, flush);
}

}  // namespace ragrasp
