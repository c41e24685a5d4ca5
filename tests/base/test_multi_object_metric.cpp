// The multi-object metric: objects from overlapping labels, the top-N counts on a hand-made case, and the
// object ids that the synthetic multi-object scenes write.
#include "ragrasp/core/multi_object_metric.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <set>
#include <stdexcept>
#include <vector>

#include "datasets/label_io.h"
#include "datasets/nbmod_reader.h"
#include "datasets/synth_scenes.h"
#include "ragrasp/core/rotated_iou.h"
#include "test_support.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

using Ids = std::vector<int>;
using Counts = std::array<int, kMaxTopN>;

using test::moved;
using test::rad;
using test::turned;

TEST(MultiObjectMetric, ChainsOfOverlapsAreOneObject) {
  // a meets b, b meets c, a does not meet c; d is apart. b comes last, so c joins a only through it.
  const Grasp a{100, 100, 80, 20, 0}, b = moved(a, 70, 0), c = moved(a, 140, 0), d{400, 400, 80, 20, rad(45)};
  ASSERT_EQ(intersection_area(a, c), 0);
  EXPECT_EQ(group_labels_into_objects({a, d, c, b}), (Ids{0, 1, 0, 0}));
  EXPECT_EQ(group_labels_into_objects({d, c, b, a}), (Ids{0, 1, 1, 1}));
  // A cross of two labels is one object.
  EXPECT_EQ(group_labels_into_objects({a, turned(a, 90)}), (Ids{0, 0}));
}

TEST(MultiObjectMetric, DisjointGroupsAreNumberedByTheirFirstLabel) {
  const Grasp a{100, 100, 80, 20, 0}, b{300, 100, 80, 20, 0}, c{500, 300, 60, 20, rad(120)};
  EXPECT_EQ(group_labels_into_objects({b, a, turned(b, 60), c, moved(a, 5, 5), c}), (Ids{0, 1, 0, 2, 1, 2}));
  EXPECT_EQ(group_labels_into_objects({a, b, c}), (Ids{0, 1, 2}));
  // Boxes 1 pixel apart, and boxes of no area, do not join.
  EXPECT_EQ(group_labels_into_objects({a, moved(a, 81, 0)}), (Ids{0, 1}));
  EXPECT_EQ(group_labels_into_objects({a, Grasp{100, 100, 80, 0, 0}}), (Ids{0, 1}));
  EXPECT_TRUE(group_labels_into_objects({}).empty());
}

// Scene 1: objects 3 (label A) and 9 (labels B and B across), five grasps. Scene 2: object 0 (a cross of two
// labels), two grasps only. Per n = 1..5, scene 1 returns 1..5 grasps, 1 2 2 3 4 correct, finds 1 1 1 2 2
// objects; scene 2 returns 1 2 2 2 2 grasps, 0 1 1 1 1 correct, finds 0 1 1 1 1.
MultiObjectResult hand_made_case() {
  const Grasp label_a{100, 100, 80, 20, 0}, label_b{400, 300, 80, 20, 0}, label_c{300, 200, 80, 20, rad(60)};
  const Grasp nowhere{600, 40, 80, 20, 0};
  MultiObjectAccumulator metric;
  metric.add({label_a, moved(label_a, 4, 0), nowhere, moved(label_b, 0, 3), turned(label_b, 85)},
             {label_a, label_b, turned(label_b, 90)}, {3, 9, 9});
  metric.add({nowhere, turned(label_c, 95)}, {label_c, turned(label_c, 90)}, {0, 0});
  return metric.result();
}

TEST(MultiObjectMetric, CountsTheTopNOfAHandMadeCase) {
  const MultiObjectResult r = hand_made_case();
  EXPECT_EQ(r.scenes, 2);
  EXPECT_EQ(r.objects, 3);
  EXPECT_EQ(r.grasps_returned, (Counts{2, 4, 5, 6, 7}));
  EXPECT_EQ(r.grasps_correct, (Counts{1, 3, 3, 4, 5}));
  EXPECT_EQ(r.objects_found, (Counts{1, 2, 2, 3, 3}));
  EXPECT_EQ(r.scenes_complete, (Counts{0, 1, 1, 2, 2}));
  const double recall[] = {1.0 / 3, 2.0 / 3, 2.0 / 3, 1, 1};
  const double precision[] = {1.0 / 2, 3.0 / 4, 3.0 / 5, 4.0 / 6, 5.0 / 7};
  const double complete[] = {0, 0.5, 0.5, 1, 1};
  for (int n = 1; n <= kMaxTopN; ++n) {
    EXPECT_DOUBLE_EQ(r.object_recall(n), recall[n - 1]) << n;
    EXPECT_DOUBLE_EQ(r.grasp_precision(n), precision[n - 1]) << n;
    EXPECT_DOUBLE_EQ(r.scene_complete(n), complete[n - 1]) << n;
  }
  EXPECT_THROW(r.object_recall(0), std::out_of_range);
  EXPECT_THROW(r.grasp_precision(kMaxTopN + 1), std::out_of_range);
}

TEST(MultiObjectMetric, ThresholdsAreThoseGiven) {
  // Turned by 40 degrees a square still covers most of itself: wrong at the headline 30 degrees, right at 45.
  const Grasp label{200, 200, 60, 60, 0};
  ASSERT_GT(rotated_iou(label, turned(label, 40)), 0.5);
  MultiObjectAccumulator strict, loose;
  strict.add({turned(label, 40)}, {label}, {0});
  loose.add({turned(label, 40)}, {label}, {0}, 45.0, 0.25);
  EXPECT_EQ(strict.result().objects_found, (Counts{0, 0, 0, 0, 0}));
  EXPECT_EQ(loose.result().objects_found, (Counts{1, 1, 1, 1, 1}));
  // Moved by 30 along x: IoU 30 / 90, right at the headline 0.25, wrong at 0.5.
  MultiObjectAccumulator headline, tight;
  headline.add({moved(label, 30, 0)}, {label}, {0});
  tight.add({moved(label, 30, 0)}, {label}, {0}, 30.0, 0.5);
  EXPECT_EQ(headline.result().grasps_correct, (Counts{1, 1, 1, 1, 1}));
  EXPECT_EQ(tight.result().grasps_correct, (Counts{0, 0, 0, 0, 0}));
  EXPECT_EQ(tight.result().grasps_returned, (Counts{1, 1, 1, 1, 1}));
}

TEST(MultiObjectMetric, ASceneWithoutGraspsFindsNothing) {
  MultiObjectAccumulator metric;
  metric.add({}, {{100, 100, 80, 20, 0}, {300, 100, 80, 20, 0}}, {1, 2});
  const MultiObjectResult& r = metric.result();
  EXPECT_EQ(r.scenes, 1);
  EXPECT_EQ(r.objects, 2);
  EXPECT_EQ(r.grasps_returned, (Counts{0, 0, 0, 0, 0}));
  EXPECT_EQ(r.scenes_complete, (Counts{0, 0, 0, 0, 0}));
  EXPECT_EQ(r.grasp_precision(1), 0.0);  // nothing returned
  EXPECT_EQ(r.object_recall(5), 0.0);
  const MultiObjectResult empty;
  EXPECT_EQ(empty.object_recall(1), 0.0);
  EXPECT_EQ(empty.scene_complete(1), 0.0);
}

TEST(MultiObjectMetric, RefusesIdsThatDoNotFitTheLabels) {
  const Grasp label{100, 100, 80, 20, 0};
  MultiObjectAccumulator metric;
  EXPECT_THROW(metric.add({label}, {label, label}, {0}), std::invalid_argument);
  EXPECT_THROW(metric.add({label}, {label}, {0, 1}), std::invalid_argument);
  EXPECT_THROW(metric.add({label}, {label}, {-1}), std::invalid_argument);
  EXPECT_THROW(metric.add({label}, {}, {}), std::invalid_argument);
  EXPECT_EQ(metric.result().scenes, 0);  // nothing was counted
  try {
    metric.add({label}, {label, label}, {0});
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "multi-object metric: 2 labels but 1 object ids");
  }
}

TEST(MultiObjectMetric, SyntheticMultiObjectLabelsCarryTheirFruit) {
  const test::TempDir root("mos_object_ids");
  SynthOptions options;
  options.seed = 8;
  options.mos = 1;
  options.threads = 1;
  generate_synthetic_nbmod(root.str(), options);
  const SynthScene scene = render_scene(SynthSubset::MultiObject, 0, options.seed);
  Ids expected;
  for (size_t f = 0; f < scene.fruits.size(); ++f)
    expected.insert(expected.end(), scene.fruits[f].grasps.size(), static_cast<int>(f));
  ASSERT_GE(scene.fruits.size(), 2u);

  const XmlLabels labels = read_xml_labels(root / "label/multi-object/000000r.xml");
  EXPECT_EQ(labels.object_ids, expected);
  EXPECT_EQ(std::set<int>(labels.object_ids.begin(), labels.object_ids.end()).size(), scene.fruits.size());

  NbmodReaderOptions reader;
  reader.subsets = {"MOS"};
  const NbmodScan scan = scan_nbmod(root.str(), reader);
  ASSERT_EQ(scan.samples.size(), 1u);
  EXPECT_EQ(scan.samples[0].object_ids, expected);
  // The labels themselves, as predictions, find every fruit once the top n reaches the number of fruits.
  MultiObjectAccumulator metric;
  std::vector<Grasp> one_per_fruit;
  for (const SynthFruit& f : scene.fruits) one_per_fruit.push_back(f.grasps.front());
  metric.add(one_per_fruit, labels.grasps, labels.object_ids);
  const int fruits = static_cast<int>(scene.fruits.size());
  EXPECT_EQ(metric.result().objects_found[std::min(fruits, kMaxTopN) - 1], std::min(fruits, kMaxTopN));
}

}  // namespace
}  // namespace ragrasp
