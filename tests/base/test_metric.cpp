#include "ragrasp/core/metric.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "ragrasp/core/rotated_iou.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp {
namespace {

double rad(double degrees) { return degrees * kPi / 180.0; }

const Grasp kSquare{200, 200, 100, 100, 0};

// The square shifted along x so that its IoU with kSquare is `iou`: (100 - d) / (100 + d).
Grasp shifted_for_iou(double iou) {
  Grasp g = kSquare;
  g.cx += 100 * (1 - iou) / (1 + iou);
  return g;
}

Grasp turned(double degrees) {
  Grasp g = kSquare;
  g.theta = wrap_pi(rad(degrees));
  return g;
}

TEST(Metric, CorrectNeedsOneLabelPassingBothTests) {
  const Grasp label{200, 200, 120, 30, rad(40)};
  EXPECT_TRUE(is_correct(label, {label}));
  EXPECT_FALSE(is_correct(label, {}));

  Grasp rotated = label;
  rotated.theta = rad(40 + 31);
  EXPECT_FALSE(is_correct(rotated, {label}));            // 31 degrees off
  EXPECT_TRUE(is_correct(rotated, {label}, 35.0, 0.0));  // a looser angle, any overlap

  Grasp far = label;
  far.cx += 200;
  EXPECT_FALSE(is_correct(far, {label}));

  // One label has the angle, another the overlap: not correct.
  const Grasp same_place_wrong_angle{200, 200, 120, 30, rad(130)};
  const Grasp right_angle_elsewhere{400, 400, 120, 30, rad(40)};
  EXPECT_FALSE(is_correct(label, {same_place_wrong_angle, right_angle_elsewhere}));
  EXPECT_TRUE(is_correct(label, {same_place_wrong_angle, right_angle_elsewhere, label}));
}

TEST(Metric, AngleDistanceIsModulo180) {
  const Grasp label{200, 200, 100, 100, rad(1)};
  EXPECT_TRUE(is_correct(turned(179), {label}, 2.0 + 1e-9, 0.25));
  EXPECT_FALSE(is_correct(turned(179), {label}, 2.0 - 1e-9, 0.25));
}

// A prediction exactly at 30° and one at IoU exactly 0.25 are correct, in is_correct and in the sweeps, and the
// next doubles beyond are not.
TEST(Metric, ThresholdsAreInclusive) {
  // 10° and 40° are whole in degrees(rad(.)), so these two are 30.0° apart to the bit.
  const Grasp label = turned(10), at30 = turned(40);
  ASSERT_EQ(angle_distance_deg(degrees(at30.theta), degrees(label.theta)), 30.0);
  Grasp beyond30 = at30;
  beyond30.theta = std::nextafter(beyond30.theta, 1.0);
  ASSERT_GT(angle_distance_deg(degrees(beyond30.theta), degrees(label.theta)), 30.0);
  EXPECT_TRUE(is_correct(at30, {label}, 30.0, 0.25));
  EXPECT_FALSE(is_correct(beyond30, {label}, 30.0, 0.25));

  const Grasp quarter{260, 200, 100, 100, 0};  // overlap 40 x 100 of a union of 16,000
  ASSERT_EQ(rotated_iou(quarter, kSquare), 0.25);
  EXPECT_TRUE(is_correct(quarter, {kSquare}, 30.0, 0.25));
  EXPECT_FALSE(is_correct(quarter, {kSquare}, 30.0, std::nextafter(0.25, 1.0)));

  MetricAccumulator metric;
  metric.add(at30, {label});
  metric.add(beyond30, {label});
  metric.add(quarter, {kSquare});
  const SweepResult r = metric.overall();
  EXPECT_EQ(r.angle_correct, (std::array<int, 5>{2, 1, 1, 1, 1}));  // at30 at 30° only; quarter at every angle
  EXPECT_EQ(r.iou_correct, (std::array<int, 5>{2, 1, 1, 1, 1}));    // quarter at 0.25 only; at30 at every IoU
}

TEST(Metric, AngleSweep) {
  MetricAccumulator metric;
  // Squares turned about their centre keep IoU above 0.7; only the angle decides.
  for (double degrees : {5.0, 12.0, 17.0, 22.0, 27.0, 40.0, -8.0, 186.0}) metric.add(turned(degrees), {kSquare});
  const SweepResult r = metric.overall();
  EXPECT_EQ(r.images, 8);
  // Distances 5, 12, 17, 22, 27, 40, 8, 6.
  EXPECT_EQ(r.angle_correct, (std::array<int, 5>{7, 6, 5, 4, 3}));
  EXPECT_EQ(r.iou_correct, (std::array<int, 5>{7, 7, 7, 7, 7}));
  EXPECT_DOUBLE_EQ(r.angle_accuracy[0], 7.0 / 8.0);
  EXPECT_DOUBLE_EQ(r.angle_accuracy[4], 3.0 / 8.0);
  EXPECT_DOUBLE_EQ(r.accuracy(), 7.0 / 8.0);
}

TEST(Metric, IouSweep) {
  MetricAccumulator metric;
  for (double iou : {0.27, 0.32, 0.37, 0.42, 0.47, 0.2}) metric.add(shifted_for_iou(iou), {kSquare});
  const SweepResult r = metric.overall();
  EXPECT_EQ(r.images, 6);
  EXPECT_EQ(r.iou_correct, (std::array<int, 5>{5, 4, 3, 2, 1}));
  EXPECT_EQ(r.angle_correct, (std::array<int, 5>{5, 5, 5, 5, 5}));
  EXPECT_DOUBLE_EQ(r.iou_accuracy[1], 4.0 / 6.0);
}

TEST(Metric, SweepsUseTheBestLabelForEachThreshold) {
  MetricAccumulator metric;
  // Label A: exact angle, IoU 0.3; label B: 20 degrees off, IoU near 1.
  const Grasp a = shifted_for_iou(0.3);
  const Grasp b{kSquare.cx, kSquare.cy, 100, 100, rad(20)};
  metric.add(kSquare, {a, b});
  const SweepResult r = metric.overall();
  EXPECT_EQ(r.angle_correct, (std::array<int, 5>{1, 1, 1, 1, 1}));  // A passes IoU 0.25 at every angle
  EXPECT_EQ(r.iou_correct, (std::array<int, 5>{1, 1, 1, 1, 1}));    // B passes 30 degrees at every IoU
}

TEST(Metric, SubsetsAndTheirMean) {
  MetricAccumulator metric;
  metric.add(kSquare, {kSquare}, "SSS");
  metric.add(shifted_for_iou(0.1), {kSquare}, "SSS");
  for (int i = 0; i < 3; ++i) metric.add(kSquare, {kSquare}, "NSS");
  metric.add(kSquare, {kSquare});  // overall only

  EXPECT_EQ(metric.subsets(), (std::vector<std::string>{"NSS", "SSS"}));
  EXPECT_EQ(metric.subset("SSS").images, 2);
  EXPECT_DOUBLE_EQ(metric.subset("SSS").accuracy(), 0.5);
  EXPECT_DOUBLE_EQ(metric.subset("NSS").accuracy(), 1.0);
  EXPECT_EQ(metric.overall().images, 6);
  EXPECT_DOUBLE_EQ(metric.overall().accuracy(), 5.0 / 6.0);

  const SweepResult mean = metric.subset_mean();  // of accuracies, not pooled
  EXPECT_EQ(mean.images, 5);
  EXPECT_EQ(mean.angle_correct[0], 4);
  EXPECT_DOUBLE_EQ(mean.accuracy(), 0.75);
  EXPECT_DOUBLE_EQ(mean.iou_accuracy[4], 0.75);

  EXPECT_THROW(metric.subset("MOS"), std::out_of_range);
  EXPECT_THROW(MetricAccumulator().subset_mean(), std::invalid_argument);
  EXPECT_EQ(MetricAccumulator().overall().accuracy(), 0.0);
}

// The headline figure: the subsets' mean with several subsets, all images with one subset or none.
TEST(Metric, TheMeanRowIsTheSubsetsMeanOnlyWhenThereAreSeveral) {
  MetricAccumulator several;
  several.add(kSquare, {kSquare}, "SSS");
  several.add(shifted_for_iou(0.1), {kSquare}, "SSS");
  for (int i = 0; i < 3; ++i) several.add(kSquare, {kSquare}, "NSS");
  EXPECT_DOUBLE_EQ(several.mean_row().accuracy(), 0.75);  // (0.5 + 1) / 2, where all images give 0.8

  MetricAccumulator one;
  one.add(shifted_for_iou(0.1), {kSquare}, "NSS");
  one.add(kSquare, {kSquare});  // overall only
  EXPECT_EQ(one.mean_row().images, 2);
  EXPECT_DOUBLE_EQ(one.mean_row().accuracy(), 0.5);

  MetricAccumulator none;
  none.add(kSquare, {kSquare});
  EXPECT_DOUBLE_EQ(none.mean_row().accuracy(), 1.0);
}

// Two runs' test sets as one: counts summed, accuracies of the sums (not the mean of unequal runs' accuracies).
TEST(Metric, PooledSetsSumTheCountsAndTakeTheAccuraciesOfTheSums) {
  const SweepResult a = test::sweep_counts(100, {90, 80, 70, 60, 50}, {90, 85, 80, 75, 70});
  const SweepResult b = test::sweep_counts(300, {150, 120, 90, 60, 30}, {150, 140, 130, 120, 110});
  const SweepResult p = pooled({a, b});
  EXPECT_EQ(p.images, 400);
  EXPECT_EQ(p.angle_correct, (std::array<int, 5>{240, 200, 160, 120, 80}));
  EXPECT_EQ(p.iou_correct, (std::array<int, 5>{240, 225, 210, 195, 180}));
  EXPECT_DOUBLE_EQ(p.accuracy(), 0.6);
  EXPECT_DOUBLE_EQ(p.angle_accuracy[4], 0.2);
  EXPECT_DOUBLE_EQ(p.iou_accuracy[4], 0.45);
  const SweepResult none = pooled({});
  EXPECT_EQ(none.images, 0);
  EXPECT_EQ(none.accuracy(), 0.0);
}

// Shards scored apart and pooled through their counts give the accumulator of all images (data-parallel ranks).
TEST(Metric, CountsOfShardsAddUpToTheWhole) {
  const std::vector<std::pair<Grasp, std::string>> images{{kSquare, "SSS"},
                                                          {shifted_for_iou(0.1), "SSS"},
                                                          {turned(20), "NSS"},
                                                          {kSquare, "NSS"},
                                                          {shifted_for_iou(0.3), "NSS"}};
  const std::vector<std::string> subsets{"MOS", "NSS", "SSS"};  // MOS: in the list, no images
  MetricAccumulator whole, pooled;
  std::vector<double> sum(MetricAccumulator::kCountsPerEntry * (subsets.size() + 1), 0.0);
  for (int shard = 0; shard < 2; ++shard) {
    MetricAccumulator part;
    for (std::size_t i = shard; i < images.size(); i += 2) part.add(images[i].first, {kSquare}, images[i].second);
    const std::vector<double> counts = part.counts(subsets);
    ASSERT_EQ(counts.size(), sum.size());
    for (std::size_t k = 0; k < sum.size(); ++k) sum[k] += counts[k];
  }
  for (const auto& [g, subset] : images) whole.add(g, {kSquare}, subset);
  pooled.add_counts(subsets, sum);
  EXPECT_EQ(pooled.subsets(), (std::vector<std::string>{"NSS", "SSS"}));
  EXPECT_EQ(pooled.overall().images, 5);
  for (const std::string& name : {"NSS", "SSS"}) {
    EXPECT_EQ(pooled.subset(name).angle_correct, whole.subset(name).angle_correct) << name;
    EXPECT_EQ(pooled.subset(name).iou_correct, whole.subset(name).iou_correct) << name;
  }
  EXPECT_DOUBLE_EQ(pooled.subset_mean().accuracy(), whole.subset_mean().accuracy());
  EXPECT_THROW(pooled.add_counts(subsets, {1.0, 2.0}), std::invalid_argument);
}

TEST(EvalReport, JsonHasTheExactLayout) {
  const SweepResult r = test::sweep_counts(200, {156, 154, 150, 143, 135}, {156, 148, 143, 138, 130});
  EXPECT_EQ(sweep_json(r).dump(),
            R"({"images":200,"angle_sweep":{"30":0.78,"25":0.77,"20":0.75,"15":0.715,"10":0.675},)"
            R"("iou_sweep":{"0.25":0.78,"0.30":0.74,"0.35":0.715,"0.40":0.69,"0.45":0.65}})");
}

TEST(EvalReport, AccuracyTableInTable3Layout) {
  const SweepResult sss = test::sweep_counts(500, {496, 0, 0, 0, 0}, {}),
                    nss = test::sweep_counts(500, {494, 0, 0, 0, 0}, {});
  const SweepResult rast_sss = test::sweep_counts(500, {488, 0, 0, 0, 0}, {}),
                    rast_nss = test::sweep_counts(500, {486, 0, 0, 0, 0}, {});
  EXPECT_EQ(accuracy_table_markdown({{"RAGT-3/3", sss, nss}, {"RAST-9", rast_sss, rast_nss}}),
            "| Model | SSS (%) | NSS (%) | Mean (%) |\n"
            "|---|---|---|---|\n"
            "| RAGT-3/3 | 99.2 | 98.8 | 99.0 |\n"
            "| RAST-9 | 97.6 | 97.2 | 97.4 |\n");
}

TEST(EvalReport, SensitivityTables) {
  const SweepResult sss = test::sweep_counts(500, {497, 496, 496, 488, 420}, {497, 494, 492, 488, 480});
  const SweepResult nss = test::sweep_counts(500, {493, 492, 492, 482, 394}, {493, 490, 488, 484, 475});
  EXPECT_EQ(angle_sweep_markdown(sss, nss),
            "| Subset | 30° | 25° | 20° | 15° | 10° |\n"
            "|---|---|---|---|---|---|\n"
            "| SSS | 99.4 | 99.2 | 99.2 | 97.6 | 84.0 |\n"
            "| NSS | 98.6 | 98.4 | 98.4 | 96.4 | 78.8 |\n"
            "| Mean | 99.0 | 98.8 | 98.8 | 97.0 | 81.4 |\n");
  EXPECT_EQ(iou_sweep_markdown(sss, nss),
            "| Subset | 0.25 | 0.30 | 0.35 | 0.40 | 0.45 |\n"
            "|---|---|---|---|---|---|\n"
            "| SSS | 99.4 | 98.8 | 98.4 | 97.6 | 96.0 |\n"
            "| NSS | 98.6 | 98.0 | 97.6 | 96.8 | 95.0 |\n"
            "| Mean | 99.0 | 98.4 | 98.0 | 97.2 | 95.5 |\n");
}

}  // namespace
}  // namespace ragrasp
