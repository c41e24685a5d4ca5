#include "ragrasp/eval/predictions_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

const std::string kCase = RAGRASP_TEST_DATA "/eval_case";
constexpr const char* kHeader = "image,cx,cy,w,h,theta_deg\n";

class Predictions : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ragrasp_predictions_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "labels");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& content) const {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }
  std::string labels() const { return (dir_ / "labels").string(); }

  fs::path dir_;
};

void expect_error_containing(const std::function<void()>& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    for (const std::string& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

void expect_matches_expected_json(const SweepResult& r) {
  std::ifstream in(kCase + "/expected.json");
  const nlohmann::json expected = nlohmann::json::parse(in);
  const nlohmann::json actual = sweep_json(r);
  EXPECT_EQ(actual["images"].get<int>(), expected["images"].get<int>());
  for (const char* sweep : {"angle_sweep", "iou_sweep"}) {
    ASSERT_EQ(actual[sweep].size(), expected[sweep].size()) << sweep;
    for (const auto& [key, value] : expected[sweep].items())
      EXPECT_NEAR(actual[sweep].at(key).get<double>(), value.get<double>(), 1e-9) << sweep << " " << key;
  }
}

TEST_F(Predictions, EvalCaseWithXmlLabelsReproducesExpectedJson) {
  const PredictionScore score = score_predictions(kCase + "/predictions.csv", kCase + "/labels_xml");
  expect_matches_expected_json(score.metric.overall());
  EXPECT_TRUE(score.metric.subsets().empty());
  EXPECT_EQ(score.rows, 200u);
  EXPECT_EQ(score.dropped, 0u);
  EXPECT_TRUE(score.missing.empty());
}

TEST_F(Predictions, EvalCaseWithTxtLabelsReproducesExpectedJson) {
  expect_matches_expected_json(score_predictions(kCase + "/predictions.csv", kCase + "/labels_txt").metric.overall());
}

TEST_F(Predictions, XmlLabelsConvertToTheAuthorsTxt) {
  for (const char* image : {"000001r", "000002r", "000100r"}) {
    const std::vector<Grasp> from_xml = read_model_space_labels(kCase + "/labels_xml", image, square_input(416));
    const std::vector<Grasp> from_txt = read_model_space_labels(kCase + "/labels_txt", image, square_input(416));
    ASSERT_EQ(from_xml.size(), from_txt.size()) << image;
    for (size_t i = 0; i < from_xml.size(); ++i) {
      EXPECT_NEAR(from_xml[i].cx, from_txt[i].cx, 1e-4) << image << " " << i;
      EXPECT_NEAR(from_xml[i].w, from_txt[i].w, 1e-4) << image << " " << i;
      EXPECT_NEAR(from_xml[i].h, from_txt[i].h, 1e-4) << image << " " << i;
      EXPECT_NEAR(from_xml[i].theta, from_txt[i].theta, 1e-5) << image << " " << i;
    }
  }
}

TEST_F(Predictions, ReadsRowsAndWrapsTheta) {
  const std::vector<Prediction> rows = read_predictions_csv(
      write("p.csv", std::string(kHeader) + "a,1,2,3,4,345.5\r\n\nb, 5 ,6,7,8,-90\nc,1,2,3,4,180\n"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].image, "a");
  EXPECT_EQ(rows[0].line, 2);
  EXPECT_DOUBLE_EQ(rows[0].grasp.cx, 1);
  EXPECT_DOUBLE_EQ(rows[0].grasp.h, 4);
  EXPECT_NEAR(rows[0].grasp.theta, 165.5 * kPi / 180, 1e-12);
  EXPECT_EQ(rows[1].line, 4);
  EXPECT_DOUBLE_EQ(rows[1].grasp.cx, 5);
  EXPECT_NEAR(rows[1].grasp.theta, kPi / 2, 1e-12);
  EXPECT_NEAR(rows[2].grasp.theta, 0.0, 1e-12);
}

TEST_F(Predictions, CsvErrorsNameTheFileAndLine) {
  const auto read = [](const std::string& path) { return [path] { read_predictions_csv(path); }; };
  const std::string missing = (dir_ / "missing.csv").string();
  expect_error_containing(read(missing), {missing, "cannot open"});
  const std::string header = write("header.csv", "image,x,y,w,h,theta\na,1,2,3,4,5\n");
  expect_error_containing(read(header), {header, "line 1: expected the header"});
  const std::string fields = write("fields.csv", std::string(kHeader) + "a,1,2,3,4,5\na,1,2,3,4\n");
  expect_error_containing(read(fields), {fields, "line 3: expected 6 fields, got 5"});
  const std::string number = write("number.csv", std::string(kHeader) + "a,1,2,wide,4,5\n");
  expect_error_containing(read(number), {number, "line 2: w is not a number: 'wide'"});
  const std::string nan = write("nan.csv", std::string(kHeader) + "a,1,2,3,4,nan\n");
  expect_error_containing(read(nan), {nan, "line 2: theta_deg is not finite"});
  const std::string unnamed = write("unnamed.csv", std::string(kHeader) + ",1,2,3,4,5\n");
  expect_error_containing(read(unnamed), {unnamed, "line 2: empty image name"});
  const std::string outside = write("outside.csv", std::string(kHeader) + "SSS/../../a,1,2,3,4,5\n");
  expect_error_containing(read(outside),
                          {outside, "line 2: image 'SSS/../../a' is not a name inside the labels folder"});
}

// "./SSS/a" and "SSS//a" name the image "SSS/a": scored once, in subset SSS, not also counted as missing, and a
// second row under another spelling is a second row for the same image.
TEST_F(Predictions, OneImageHasOneNameHoweverThePathIsSpelled) {
  write("labels/SSS/a.txt", "100 100 60 20 0\n");
  const PredictionScore score =
      score_predictions(write("p.csv", std::string(kHeader) + "./SSS/a,100,100,60,20,0\n"), labels());
  EXPECT_TRUE(score.missing.empty());
  EXPECT_EQ(score.metric.overall().images, 1);
  EXPECT_DOUBLE_EQ(score.metric.subset("SSS").accuracy(), 1.0);
  const std::string twice = write("twice.csv", std::string(kHeader) + "SSS/a,100,100,60,20,0\nSSS//a,1,1,60,20,0\n");
  expect_error_containing([&] { score_predictions(twice, labels()); },
                          {twice, "line 3", "a second row for image 'SSS/a'"});
}

// One box per image: a second row is refused unless asked for the most confident, which is the first row
// without a confidence column and the most confident with one; the rows left out are counted.
TEST_F(Predictions, DuplicateRowsAreRefusedOrTheMostConfidentIsKept) {
  write("labels/img.txt", "100 100 60 20 0.5\n");
  const std::string good = "img,100,100,60,20,28.6478897565";  // 0.5 rad
  const std::string bad = "img,300,300,60,20,28.6478897565";
  const std::string twice = write("twice.csv", kHeader + good + "\n" + bad + "\n");
  expect_error_containing([&] { score_predictions(twice, labels()); },
                          {twice, "line 3", "a second row for image 'img'", "line 2", "--duplicates most-confident"});
  const auto most_confident = [&](const std::string& csv) {
    return score_predictions(write("p.csv", csv), labels(), square_input(416), DuplicateRows::kMostConfident);
  };
  const PredictionScore first_good = most_confident(kHeader + good + "\n" + bad + "\n");
  EXPECT_EQ(first_good.metric.overall().images, 1);
  EXPECT_EQ(first_good.metric.overall().angle_correct[0], 1);
  EXPECT_EQ(first_good.rows, 2u);
  EXPECT_EQ(first_good.dropped, 1u);
  const PredictionScore first_bad = most_confident(kHeader + bad + "\n" + good + "\n");
  EXPECT_EQ(first_bad.metric.overall().angle_correct[0], 0);
  const std::string with_confidence = "image,cx,cy,w,h,theta_deg,confidence\n";
  const PredictionScore confident_good =
      most_confident(with_confidence + bad + ",0.4\n" + good + ",0.9\n" + bad + ",0.7\n");
  EXPECT_EQ(confident_good.metric.overall().images, 1);
  EXPECT_EQ(confident_good.metric.overall().angle_correct[0], 1);
  EXPECT_EQ(confident_good.dropped, 2u);
}

// Every labelled image counts: one without a row is scored as wrong and named.
TEST_F(Predictions, LabelledImagesWithoutARowAreMisses) {
  write("labels/SSS/a.txt", "100 100 60 20 0\n");
  write("labels/SSS/b.txt", "100 100 60 20 0\n");
  write("labels/NSS/c.xml",
        "<annotation><size><width>416</width><height>416</height></size><object><robndbox>"
        "<cx>100</cx><cy>100</cy><w>60</w><h>20</h><angle>0</angle></robndbox></object></annotation>");
  const PredictionScore score =
      score_predictions(write("p.csv", std::string(kHeader) + "SSS/a,100,100,60,20,0\n"), labels());
  EXPECT_EQ(score.missing, (std::vector<std::string>{"NSS/c", "SSS/b"}));
  EXPECT_EQ(score.metric.overall().images, 3);
  EXPECT_EQ(score.metric.overall().angle_correct[0], 1);
  EXPECT_DOUBLE_EQ(score.metric.subset("SSS").accuracy(), 0.5);
  EXPECT_DOUBLE_EQ(score.metric.subset("NSS").accuracy(), 0.0);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(score.metric.subset("NSS").iou_correct[i], 0);
  EXPECT_EQ(labelled_images(labels()), (std::vector<std::string>{"NSS/c", "SSS/a", "SSS/b"}));
}

// TXT labels are held to the rules of XML labels: grasps there, positive sides, centres inside the input.
TEST_F(Predictions, TxtLabelsAreCheckedAsXmlLabelsAre) {
  const std::string csv = std::string(kHeader) + "x,100,100,60,20,0\n";
  for (const auto& [content, problem] : std::vector<std::pair<std::string, std::string>>{
           {"", "no grasps"},
           {"100 100 -60 20 0\n", "object 0: non-positive side (w -60, h 20)"},
           {"1e9 100 60 20 0\n", "object 0: centre (1000000000, 100) outside the 416x416 image"}}) {
    const std::string label = write("labels/x.txt", content);
    expect_error_containing([&] { score_predictions(write("p.csv", csv), labels()); }, {label, problem});
  }
  const std::string negative = write("n.csv", std::string(kHeader) + "x,100,100,-60,20,0\n");
  expect_error_containing([&] { read_predictions_csv(negative); }, {negative, "line 2", "a negative side (w -60"});
}

TEST_F(Predictions, XmlLabelsAreConvertedToModelSpace) {
  // Raw 640x480 grasp with h > w: in 416 space it becomes w 65, h 13 at 0.3 + pi/2.
  const std::string object =
      "<object><robndbox><cx>200</cx><cy>300</cy><w>20</w><h>100</h><angle>0.3</angle>"
      "</robndbox></object>";
  write("labels/sized.xml",
        "<annotation><size><width>640</width><height>480</height></size>" + object + "</annotation>");
  write("labels/unsized.xml", "<annotation>" + object + "</annotation>");
  write("labels/big.xml",
        "<annotation><size><width>1280</width><height>960</height></size>" + object + "</annotation>");
  for (const char* image : {"sized", "unsized"}) {
    const std::vector<Grasp> g = read_model_space_labels(labels(), image, square_input(416));
    ASSERT_EQ(g.size(), 1u);
    EXPECT_NEAR(g[0].cx, 130, 1e-9);
    EXPECT_NEAR(g[0].cy, 195, 1e-9);
    EXPECT_NEAR(g[0].w, 65, 1e-9);
    EXPECT_NEAR(g[0].h, 13, 1e-9);
    EXPECT_NEAR(g[0].theta, 0.3 + kPi / 2, 1e-12);
  }
  EXPECT_NEAR(read_model_space_labels(labels(), "big", square_input(416))[0].w, 32.5, 1e-9);

  const double theta_deg = (0.3 + kPi / 2) * 180 / kPi;
  const std::string csv = write("p.csv", std::string(kHeader) + "sized,130,195,65,13," + std::to_string(theta_deg) +
                                             "\nbig,130,195,65,13," + std::to_string(theta_deg) + "\n");
  const PredictionScore score = score_predictions(csv, labels());
  const SweepResult r = score.metric.overall();
  EXPECT_EQ(r.images, 3);            // unsized has no row: a miss
  EXPECT_EQ(r.angle_correct[0], 1);  // the same numbers are another place at 1280x960
  EXPECT_EQ(score.missing, std::vector<std::string>{"unsized"});
}

TEST_F(Predictions, SubsetsComeFromTheImageFolder) {
  write("labels/SSS/a.txt", "100 100 60 20 0\n");
  write("labels/NSS/b.txt", "100 100 60 20 0\n");
  const std::string csv = write("p.csv", std::string(kHeader) + "SSS/a,100,100,60,20,0\nNSS/b,300,300,60,20,0\n");
  const MetricAccumulator metric = score_predictions(csv, labels()).metric;
  EXPECT_EQ(metric.subsets(), (std::vector<std::string>{"NSS", "SSS"}));
  EXPECT_DOUBLE_EQ(metric.subset("SSS").accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(metric.subset("NSS").accuracy(), 0.0);
  EXPECT_DOUBLE_EQ(metric.subset_mean().accuracy(), 0.5);
}

TEST_F(Predictions, LabelFileProblemsNameTheImage) {
  write("labels/known.txt", "100 100 60 20 0\n");
  const std::string csv = write("p.csv", std::string(kHeader) + "known,1,2,3,4,5\nghost,1,2,3,4,5\n");
  expect_error_containing([&] { score_predictions(csv, labels()); }, {csv, "line 3", "image 'ghost'", "no label file"});

  write("labels/both.txt", "100 100 60 20 0\n");
  write("labels/both.xml", "<annotation/>");
  const std::string both = write("both.csv", std::string(kHeader) + "both,1,2,3,4,5\n");
  expect_error_containing([&] { score_predictions(both, labels()); }, {both, "image 'both'", "both"});

  const std::string broken_label = write("labels/broken.txt", "1 2 3\n");
  const std::string broken = write("broken.csv", std::string(kHeader) + "broken,1,2,3,4,5\n");
  expect_error_containing([&] { score_predictions(broken, labels()); }, {broken, broken_label, "line 1"});

  const std::string empty = write("empty.csv", kHeader);
  expect_error_containing([&] { score_predictions(empty, labels()); }, {empty, "no prediction rows"});
}

}  // namespace
}  // namespace ragrasp
