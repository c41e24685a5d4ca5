// The NBMOD reader: pairing, depth patterns, and every bad-data path under both policies.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <stdexcept>

#include "datasets/nbmod_reader.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

using test::TempDir;
using test::write_sample;
using test::write_text;
using test::xml_text;

const std::string kSss = "single-simple";

// One good sample and one of each kind of bad data, all in single-simple.
void write_bad_tree(const std::string& root) {
  write_sample(root, kSss, "000001r", {{100, 120, 80, 20, 0.5}, {300, 200, 30, 90, 2.0}});
  // Corrupt PNG: random bytes under a .png name, with a good label file.
  std::mt19937 rng(7);
  std::string junk(3000, '\0');
  for (char& c : junk) c = static_cast<char>(rng() & 0xff);
  write_text(root + "/img/single-simple/000002r.png", junk);
  write_text(root + "/label/single-simple/000002r.xml", xml_text(std::vector<Grasp>{{100, 100, 50, 10, 0.1}}));
  // Malformed XML.
  write_sample(root, kSss, "000003r", {});
  write_text(root + "/label/single-simple/000003r.xml", "<annotation><object><robndbox><cx>1</cx></object>");
  // A grasp whose centre is outside the 640x480 image.
  write_sample(root, kSss, "000004r", {{100, 100, 50, 10, 0.1}, {700, 100, 50, 10, 0.1}});
  // NaN in a field.
  write_sample(root, kSss, "000005r", {});
  write_text(root + "/label/single-simple/000005r.xml", xml_text({{"10", "20", "nan", "10", "0.3"}}));
  // An image without a label file.
  write_sample(root, kSss, "000006r", {{100, 100, 50, 10, 0.1}});
  std::filesystem::remove(root + "/label/single-simple/000006r.xml");
  // A label file without an image.
  write_text(root + "/label/single-simple/000007r.xml", xml_text(std::vector<Grasp>{{100, 100, 50, 10, 0.1}}));
}

NbmodReaderOptions sss_only(BadDataPolicy policy) {
  NbmodReaderOptions options;
  options.subsets = {"SSS"};
  options.policy = policy;
  options.threads = 2;
  return options;
}

const DataIssue* find_issue(const DataReport& report, const std::string& file_end) {
  for (const DataIssue& issue : report.issues)
    if (issue.file.size() >= file_end.size() &&
        issue.file.compare(issue.file.size() - file_end.size(), file_end.size(), file_end) == 0)
      return &issue;
  return nullptr;
}

TEST(NbmodReader, GoodSampleHasPathsSizeAndRawGrasps) {
  TempDir dir("reader_good");
  write_sample(dir.str(), kSss, "000009r", {{10.5, 20.25, 80, 30, 2.5}});
  write_sample(dir.str(), kSss, "000008r", {{5, 6, 7, 8, 0.5}});
  const NbmodScan scan = scan_nbmod(dir.str(), sss_only(BadDataPolicy::refuse));
  ASSERT_EQ(scan.samples.size(), 2u);
  EXPECT_TRUE(scan.report.clean());
  EXPECT_EQ(scan.report.kept, 2u);
  const NbmodSample& s = scan.samples[1];  // stems sorted
  EXPECT_EQ(s.subset, kSss);
  EXPECT_EQ(s.stem, "000009r");
  EXPECT_EQ(s.image_path, dir / "img/single-simple/000009r.png");
  EXPECT_EQ(s.label_path, dir / "label/single-simple/000009r.xml");
  EXPECT_EQ(s.depth_path, "");
  EXPECT_EQ(s.image_size.width, 640);
  EXPECT_EQ(s.image_size.height, 480);
  ASSERT_EQ(s.grasps.size(), 1u);
  EXPECT_DOUBLE_EQ(s.grasps[0].cx, 10.5);
  EXPECT_DOUBLE_EQ(s.grasps[0].cy, 20.25);
  EXPECT_DOUBLE_EQ(s.grasps[0].w, 80);
  EXPECT_DOUBLE_EQ(s.grasps[0].h, 30);
  EXPECT_DOUBLE_EQ(s.grasps[0].theta, 2.5);  // raw: no wrap, no swap
}

TEST(NbmodReader, ReportNamesEveryBadFileAndItsProblem) {
  TempDir dir("reader_bad");
  write_bad_tree(dir.str());
  const NbmodScan scan = scan_nbmod(dir.str(), sss_only(BadDataPolicy::skip));
  const DataReport& report = scan.report;
  struct Expected {
    std::string file, problem;
  };
  const std::vector<Expected> expected = {
      {"img/single-simple/000002r.png", "does not decode"},
      {"label/single-simple/000003r.xml", "malformed XML"},
      {"label/single-simple/000004r.xml", "object 1: centre (700, 100) outside the 640x480 image"},
      {"label/single-simple/000005r.xml", "not finite"},
      {"img/single-simple/000006r.png", "no label file"},
      {"label/single-simple/000007r.xml", "no image"},
  };
  for (const Expected& e : expected) {
    const DataIssue* issue = find_issue(report, e.file);
    ASSERT_NE(issue, nullptr) << "no issue for " << e.file << "\n" << report.format();
    EXPECT_NE(issue->problem.find(e.problem), std::string::npos) << e.file << ": " << issue->problem;
  }
  EXPECT_EQ(report.issues.size(), expected.size()) << report.format();
  const std::string text = report.format();
  for (const Expected& e : expected) EXPECT_NE(text.find(e.file), std::string::npos);
}

TEST(NbmodReader, SkipKeepsExactlyTheGoodSampleAndCountsTheRest) {
  TempDir dir("reader_skip");
  write_bad_tree(dir.str());
  const NbmodScan scan = scan_nbmod(dir.str(), sss_only(BadDataPolicy::skip));
  ASSERT_EQ(scan.samples.size(), 1u);
  EXPECT_EQ(scan.samples[0].stem, "000001r");
  EXPECT_EQ(scan.samples[0].grasps.size(), 2u);
  EXPECT_EQ(scan.report.kept, 1u);
  EXPECT_EQ(scan.report.skipped, 6u);
  EXPECT_NE(scan.report.format().find("1 samples kept, 6 skipped"), std::string::npos);
}

TEST(NbmodReader, RefuseThrowsListingEveryProblem) {
  TempDir dir("reader_refuse");
  write_bad_tree(dir.str());
  try {
    scan_nbmod(dir.str(), sss_only(BadDataPolicy::refuse));
    FAIL() << "refuse did not throw";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    for (const char* file : {"000002r.png", "000003r.xml", "000004r.xml", "000005r.xml", "000006r.png", "000007r.xml"})
      EXPECT_NE(message.find(file), std::string::npos) << file << " missing from:\n" << message;
    EXPECT_EQ(message.find("000001r"), std::string::npos);
  }
}

TEST(NbmodReader, MoreLabelProblems) {
  TempDir dir("reader_more");
  write_sample(dir.str(), kSss, "000001r", {});                             // no grasps
  write_sample(dir.str(), kSss, "000002r", {{10, 10, 0, 5, 0}});            // zero side
  write_sample(dir.str(), kSss, "000003r", {{10, 10, 5, 5, 0}}, 320, 240);  // fine
  write_text(dir / "label/single-simple/000003r.xml",
             xml_text(std::vector<Grasp>{{10, 10, 5, 5, 0}}, 640, 480));  // <size> disagrees
  write_sample(dir.str(), kSss, "000004r", {{640, 480, 5, 5, 0}});        // on the far corner: inside
  const NbmodScan scan = scan_nbmod(dir.str(), sss_only(BadDataPolicy::skip));
  ASSERT_EQ(scan.samples.size(), 1u) << scan.report.format();
  EXPECT_EQ(scan.samples[0].stem, "000004r");
  EXPECT_NE(find_issue(scan.report, "000001r.xml")->problem.find("no grasps"), std::string::npos);
  EXPECT_NE(find_issue(scan.report, "000002r.xml")->problem.find("non-positive side"), std::string::npos);
  EXPECT_NE(find_issue(scan.report, "000003r.xml")->problem.find("differs from the image's 320x240"),
            std::string::npos);
}

TEST(NbmodReader, DepthByPatternOptionalAndChecked) {
  TempDir dir("reader_depth");
  write_sample(dir.str(), kSss, "000001r", {{10, 10, 5, 5, 0}});
  write_sample(dir.str(), kSss, "000002r", {{10, 10, 5, 5, 0}});
  write_sample(dir.str(), kSss, "000003r", {{10, 10, 5, 5, 0}});
  std::filesystem::create_directories(dir / "depth/single-simple");
  cv::imwrite(dir / "depth/single-simple/000001d.png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(1234)));
  cv::imwrite(dir / "depth/single-simple/000003d.png", cv::Mat(100, 100, CV_16UC1, cv::Scalar(1)));
  const NbmodScan scan = scan_nbmod(dir.str(), sss_only(BadDataPolicy::skip));
  ASSERT_EQ(scan.samples.size(), 2u);
  EXPECT_EQ(scan.samples[0].depth_path, dir / "depth/single-simple/000001d.png");
  EXPECT_EQ(scan.samples[1].depth_path, "");  // absent depth is fine
  ASSERT_EQ(scan.report.issues.size(), 1u);
  EXPECT_NE(scan.report.issues[0].file.find("000003d.png"), std::string::npos);
  EXPECT_NE(scan.report.issues[0].problem.find("100x100"), std::string::npos);
}

TEST(NbmodReader, DepthBesideTheImageIsClaimedNotReported) {
  TempDir dir("reader_beside");
  write_sample(dir.str(), kSss, "000001r", {{10, 10, 5, 5, 0}});
  cv::imwrite(dir / "img/single-simple/000001d.png", cv::Mat(480, 640, CV_16UC1, cv::Scalar(1234)));
  NbmodReaderOptions options = sss_only(BadDataPolicy::skip);
  const NbmodScan unclaimed = scan_nbmod(dir.str(), options);
  ASSERT_EQ(unclaimed.report.issues.size(), 1u);
  EXPECT_NE(unclaimed.report.issues[0].problem.find("unexpected file"), std::string::npos);
  options.depth_pattern = "img/{subset}/{stem_without_r}d.png";
  const NbmodScan claimed = scan_nbmod(dir.str(), options);
  EXPECT_TRUE(claimed.report.clean()) << claimed.report.format();
  ASSERT_EQ(claimed.samples.size(), 1u);
  EXPECT_EQ(std::filesystem::path(claimed.samples[0].depth_path).filename(), "000001d.png");
}

TEST(NbmodReader, DepthPatternPlaceholders) {
  EXPECT_EQ(nbmod_depth_path("/r", "depth/{subset}/{stem_without_r}d.png", "multi-object", "000035r"),
            "/r/depth/multi-object/000035d.png");
  EXPECT_EQ(nbmod_depth_path("/r", "d/{stem}.tiff", "x", "000035r"), "/r/d/000035r.tiff");
  EXPECT_EQ(nbmod_depth_path("/r", "", "x", "000035r"), "");
}

TEST(NbmodReader, SubsetCodesAndMissingFolders) {
  EXPECT_EQ(nbmod_subset_folder("SSS"), "single-simple");
  EXPECT_EQ(nbmod_subset_folder("NSS"), "single-complex");
  EXPECT_EQ(nbmod_subset_folder("MOS"), "multi-object");
  EXPECT_EQ(nbmod_subset_folder("single-complex"), "single-complex");
  TempDir dir("reader_missing");
  write_sample(dir.str(), kSss, "000001r", {{10, 10, 5, 5, 0}});
  const NbmodScan scan = scan_nbmod(dir.str());  // all three subsets by default
  EXPECT_EQ(scan.samples.size(), 1u);
  EXPECT_EQ(scan.report.issues.size(), 4u);  // img/ and label/ of the two absent subsets
  EXPECT_NE(scan.report.format().find("subset folder missing"), std::string::npos);
  EXPECT_THROW(scan_nbmod(dir / "does-not-exist"), std::runtime_error);
}

TEST(NbmodReader, PolicyNames) {
  EXPECT_EQ(parse_choice<BadDataPolicy>("skip", "bad-data policy"), BadDataPolicy::skip);
  EXPECT_EQ(parse_choice<BadDataPolicy>("refuse", "bad-data policy"), BadDataPolicy::refuse);
  EXPECT_THROW(parse_choice<BadDataPolicy>("ignore", "bad-data policy"), std::invalid_argument);
}

}  // namespace
}  // namespace ragrasp
