#include "datasets/label_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

class LabelIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ragrasp_label_io_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << content;
    return path;
  }

  fs::path dir_;
};

std::string xml_with_object(const std::string& robndbox) {
  return "<annotation><filename>a.png</filename><size><width>640</width><height>480</height></size>"
         "<object><robndbox><cx>1</cx><cy>2</cy><w>3</w><h>4</h><angle>0.5</angle></robndbox></object>"
         "<object>" +
         robndbox + "</object></annotation>";
}

// The message must name the file and contain the given problem.
template <typename Read>
void expect_error(Read read, const std::string& path, const std::string& problem) {
  try {
    read(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find(problem), std::string::npos) << message;
  }
}

void expect_same(const Grasp& a, const Grasp& b) {
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.w, b.w);
  EXPECT_EQ(a.h, b.h);
  EXPECT_EQ(a.theta, b.theta);
}

TEST_F(LabelIo, ReadsNbmodXml) {
  const XmlLabels labels = read_xml_labels(RAGRASP_TEST_DATA "/eval_case/labels_xml/000001r.xml");
  EXPECT_EQ(labels.filename, "000001r.png");
  EXPECT_EQ(labels.size.width, 640);
  EXPECT_EQ(labels.size.height, 480);
  ASSERT_EQ(labels.grasps.size(), 8u);
  expect_same(labels.grasps[0], Grasp{509.0606, 399.8794, 194.4178, 36.2384, 2.686204});
  expect_same(labels.grasps[2], Grasp{292.3928, 91.8502, 56.4791, 154.1214, 0.422395});  // h > w, kept raw
}

TEST_F(LabelIo, XmlRoundTripIsExact) {
  XmlLabels labels;
  labels.filename = "a&b<c>.png";
  labels.size = {1280, 720};
  labels.grasps = {{1.0 / 3.0, 2e-7, 123.456789012345678, 0.1, 3.1415926}, {640, 480, 50, 60, 0}};
  const std::string path = (dir_ / "labels.xml").string();
  write_xml_labels(path, labels);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const XmlLabels back = read_xml_labels(path);
  EXPECT_EQ(back.filename, labels.filename);
  EXPECT_EQ(back.size.width, 1280);
  EXPECT_EQ(back.size.height, 720);
  ASSERT_EQ(back.grasps.size(), 2u);
  for (size_t i = 0; i < 2; ++i) expect_same(back.grasps[i], labels.grasps[i]);
}

TEST_F(LabelIo, XmlWithoutSizeFilenameOrObjects) {
  const XmlLabels labels = read_xml_labels(write("bare.xml", "<annotation/>"));
  EXPECT_EQ(labels.filename, "");
  EXPECT_EQ(labels.size.width, 0);
  EXPECT_EQ(labels.size.height, 0);
  EXPECT_TRUE(labels.grasps.empty());
}

TEST_F(LabelIo, XmlBndboxBecomesAnUnrotatedRectangle) {
  const XmlLabels labels =
      read_xml_labels(write("box.xml",
                            "<annotation><object><bndbox><xmin>10</xmin><ymin>20</ymin><xmax>50</xmax>"
                            "<ymax>30</ymax></bndbox></object></annotation>"));
  ASSERT_EQ(labels.grasps.size(), 1u);
  expect_same(labels.grasps[0], Grasp{30, 25, 40, 10, 0});
}

TEST_F(LabelIo, XmlWriteReplacesAnExistingFile) {
  const std::string path = write("old.xml", "not xml at all");
  write_xml_labels(path, XmlLabels{"x.png", {640, 480}, {{1, 2, 3, 4, 0.5}}});
  EXPECT_EQ(read_xml_labels(path).grasps.size(), 1u);
}

TEST_F(LabelIo, XmlErrorsNameTheFileAndProblem) {
  const auto read = [](const std::string& p) { read_xml_labels(p); };
  expect_error(read, (dir_ / "missing.xml").string(), "cannot open");
  // tinyxml2 reports the line of the element left open.
  expect_error(read, write("broken.xml", "<annotation>\n<object>\n</annotation>"), "malformed XML at line 2");
  expect_error(read, write("root.xml", "<labels/>"), "no <annotation> root");
  expect_error(read,
               write("nocy.xml", xml_with_object("<robndbox><cx>1</cx><w>3</w><h>4</h><angle>0</angle></robndbox>")),
               "object 1 (line 1): missing <cy>");
  expect_error(read,
               write("text.xml", xml_with_object("<robndbox><cx>1</cx><cy>2</cy><w>wide</w><h>4</h>"
                                                 "<angle>0</angle></robndbox>")),
               "object 1 (line 1): <w> is not a number: 'wide'");
  expect_error(read,
               write("empty.xml", xml_with_object("<robndbox><cx>1</cx><cy>2</cy><w/><h>4</h>"
                                                  "<angle>0</angle></robndbox>")),
               "<w> is not a number");
  expect_error(read,
               write("nan.xml", xml_with_object("<robndbox><cx>nan</cx><cy>2</cy><w>3</w><h>4</h>"
                                                "<angle>0</angle></robndbox>")),
               "object 1 (line 1): <cx> is not finite");
  expect_error(read,
               write("inf.xml", xml_with_object("<robndbox><cx>1</cx><cy>2</cy><w>3</w><h>4</h>"
                                                "<angle>-inf</angle></robndbox>")),
               "<angle> is not finite");
  expect_error(read,
               write("neg.xml", xml_with_object("<robndbox><cx>1</cx><cy>2</cy><w>-3</w><h>4</h>"
                                                "<angle>0</angle></robndbox>")),
               "object 1 (line 1): negative width or height");
  expect_error(read, write("polygon.xml", xml_with_object("<polygon/>")),
               "object 1 (line 1): neither <robndbox> nor <bndbox>");
  expect_error(read, write("size.xml", "<annotation><size><width>640</width><height>big</height></size></annotation>"),
               "<size>: <height> is not a non-negative integer: 'big'");
  expect_error(read, write("nowidth.xml", "<annotation><size><height>480</height></size></annotation>"),
               "<size>: missing <width>");
}

TEST_F(LabelIo, XmlObjectIdsRoundTrip) {
  XmlLabels labels{
      "a.png", {640, 480}, {{1, 2, 3, 4, 0.5}, {5, 6, 7, 8, 1.5}, {9, 10, 11, 12, 2.5}}, {0, 0.5, 1}, {0, 7, 0}};
  const std::string path = (dir_ / "ids.xml").string();
  write_xml_labels(path, labels);
  const XmlLabels back = read_xml_labels(path);
  EXPECT_EQ(back.object_ids, (std::vector<int>{0, 7, 0}));
  EXPECT_EQ(back.centre_offsets, (std::vector<double>{0, 0.5, 1}));
  ASSERT_EQ(back.grasps.size(), 3u);
  for (size_t i = 0; i < 3; ++i) expect_same(back.grasps[i], labels.grasps[i]);

  labels.object_ids.clear();  // none written, none read
  write_xml_labels(path, labels);
  EXPECT_TRUE(read_xml_labels(path).object_ids.empty());
  EXPECT_TRUE(read_xml_labels(RAGRASP_TEST_DATA "/eval_case/labels_xml/000001r.xml").object_ids.empty());
}

TEST_F(LabelIo, XmlObjectIdErrorsNameTheFileAndObject) {
  const auto read = [](const std::string& p) { read_xml_labels(p); };
  const auto two_objects = [](const std::string& first_id, const std::string& second_id) {
    const std::string box = "<robndbox><cx>1</cx><cy>2</cy><w>3</w><h>4</h><angle>0.5</angle></robndbox>";
    return "<annotation>\n<object>" + box + first_id + "</object>\n<object>" + box + second_id +
           "</object>\n</annotation>";
  };
  expect_error(read, write("some.xml", two_objects("", "<object_id>1</object_id>")),
               "1 of 2 objects have an <object_id>, but not object 0 (line 2): all or none must");
  expect_error(read, write("some2.xml", two_objects("<object_id>1</object_id>", "")),
               "1 of 2 objects have an <object_id>, but not object 1 (line 3): all or none must");
  expect_error(read, write("negative.xml", two_objects("<object_id>0</object_id>", "<object_id>-1</object_id>")),
               "object 1 (line 3): <object_id> is not a non-negative integer: '-1' (line 3)");
  expect_error(read, write("fraction.xml", two_objects("<object_id>1.5</object_id>", "<object_id>1</object_id>")),
               "object 0 (line 2): <object_id> is not a non-negative integer: '1.5'");
  expect_error(read, write("text.xml", two_objects("<object_id>two</object_id>", "<object_id>1</object_id>")),
               "<object_id> is not a non-negative integer: 'two'");
  expect_error(read, write("empty.xml", two_objects("<object_id/>", "<object_id>1</object_id>")),
               "object 0 (line 2): <object_id> is not a non-negative integer: ''");
  expect_error(read, write("huge.xml", two_objects("<object_id>99999999999</object_id>", "<object_id>1</object_id>")),
               "<object_id> is not a non-negative integer: '99999999999'");
  // Spaces around the number are fine.
  EXPECT_EQ(read_xml_labels(write("spaced.xml", two_objects("<object_id> 4 </object_id>", "<object_id>+2</object_id>")))
                .object_ids,
            (std::vector<int>{4, 2}));

  const std::string path = (dir_ / "bad_ids.xml").string();
  const auto write_ids = [&](std::vector<int> ids) {
    write_xml_labels(path, XmlLabels{"", {}, {{1, 2, 3, 4, 0}, {5, 6, 7, 8, 0}}, {}, std::move(ids)});
  };
  const auto expect_write_error = [&](std::vector<int> ids, const std::string& problem) {
    try {
      write_ids(std::move(ids));
      ADD_FAILURE() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": " + problem), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(path + ".tmp"));
  };
  expect_write_error({0}, "cannot write 1 object ids for 2 grasps");
  expect_write_error({0, -3}, "cannot write grasp 1: negative object id -3");
}

TEST_F(LabelIo, TxtRoundTripIsExact) {
  const std::vector<Grasp> grasps{{330.889408, 259.921642, 126.37155, 23.55497, 2.68620423},
                                  {1.0 / 7.0, 1e-9, 416, 0.5, 0}};
  const std::string path = (dir_ / "labels.txt").string();
  write_txt_labels(path, grasps);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const std::vector<Grasp> back = read_txt_labels(path);
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) expect_same(back[i], grasps[i]);
}

TEST_F(LabelIo, TxtAllowsBlankLinesAndCrlf) {
  const std::vector<Grasp> grasps = read_txt_labels(write("crlf.txt", "\n1 2 3 4 0.5\r\n   \r\n\t5 6 7 8 1.5  \r\n\n"));
  ASSERT_EQ(grasps.size(), 2u);
  expect_same(grasps[0], Grasp{1, 2, 3, 4, 0.5});
  expect_same(grasps[1], Grasp{5, 6, 7, 8, 1.5});
  EXPECT_TRUE(read_txt_labels(write("empty.txt", "")).empty());
}

TEST_F(LabelIo, TxtErrorsNameTheFileAndLine) {
  const auto read = [](const std::string& p) { read_txt_labels(p); };
  expect_error(read, (dir_ / "missing.txt").string(), "cannot open");
  expect_error(read, write("short.txt", "1 2 3 4 0.5\n1 2 3 4\n"), "line 2: expected 5 values");
  expect_error(read, write("long.txt", "1 2 3 4 0.5 0.2 7\n"), "line 1: expected 5 values");
  expect_error(read, write("offset.txt", "1 2 3 4 0.5 6\n"), "line 1: centre offset 6 is outside [0, 1]");
  expect_error(read, write("text.txt", "1 2 3 4 0.5\n\n1 2 x 4 0.5\n"), "line 3: value 3 is not a number: 'x'");
  expect_error(read, write("comma.txt", "1,2 3 4 0.5 6\n"), "line 1: value 1 is not a number: '1,2'");
  expect_error(read, write("nan.txt", "1 2 3 4 nan\n"), "line 1: value 5 is not finite");
  expect_error(read, write("inf.txt", "inf 2 3 4 0\n"), "line 1: value 1 is not finite");
}

TEST_F(LabelIo, WritesFailWithThePathAndLeaveNothingBehind) {
  const std::string path = (dir_ / "no_such_dir" / "labels.txt").string();
  try {
    write_txt_labels(path, {{1, 2, 3, 4, 0}});
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  const std::string nan_path = (dir_ / "nan.xml").string();
  EXPECT_THROW(write_xml_labels(nan_path, XmlLabels{"", {}, {{std::nan(""), 2, 3, 4, 0}}}), std::runtime_error);
  EXPECT_FALSE(fs::exists(nan_path));
  EXPECT_FALSE(fs::exists(nan_path + ".tmp"));
}

}  // namespace
}  // namespace ragrasp
