#pragma once
// Synthetic NBMOD-like scenes (docs/method.md §2) for training and testing without the real data set: one
// fruit on a plain table (single-simple), one fruit among unlabelled clutter that may hide part of it
// and block some grasps (single-complex), or several labelled fruit (multi-object), with NBMOD's
// labelling rules and grasp sizes. Every image follows from (seed, subset, index) alone.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/fruit_shapes.h"
#include "datasets/label_io.h"
#include "datasets/nbmod_subsets.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/grasp_pose.h"

namespace ragrasp {

constexpr int kSynthWidth = 640, kSynthHeight = 480;

enum class SynthSubset { SingleSimple, SingleComplex, MultiObject };

// NBMOD's folder name of the subset (datasets/nbmod_subsets.h).
const char* synth_subset_folder(SynthSubset subset);

struct SynthFruit {
  int kind = 0;  // index into fruit_kinds()
  FruitClass cls = FruitClass::Round;
  Point2 centre;              // round fruit: the centre of its star of grasps; long fruit: the spine's middle
  double axis = 0;            // direction of the long axis, radians in [0, pi)
  double half_length = 0;     // from the middle to a tip along the axis, pixels
  std::vector<Point2> spine;  // the centreline from end to end, image pixels
  std::vector<Grasp> grasps;  // its labels, canonical, raw-image pixels
  int candidates = 0;         // grasps proposed before obstacles and the image border removed some
};

struct SynthScene {
  cv::Mat rgb;              // CV_8UC3 640x480 in RGB order (cv::imwrite wants BGR)
  cv::Mat depth;            // CV_16U millimetres from the camera; 0 where the sensor gives no reading
  cv::Mat surface;          // CV_32F millimetres: the depth before sensor noise, dropouts and invalid bands
  Camera camera;            // the camera that `depth` and `surface` are seen through (the same for every scene)
  cv::Mat fruit_ids;        // CV_8U: i + 1 where fruit i is visible, 0 elsewhere
  cv::Mat distractor_mask;  // CV_8U: 255 where an unlabelled object (book, box, tool...) is visible
  cv::Mat obstacle_mask;    // CV_8U: 255 under objects that block fingers; no label rectangle touches it
  std::vector<SynthFruit> fruits;

  // Every label of the scene, fruit by fruit.
  std::vector<Grasp> grasps() const;
  // The centre offset of each of those labels (datasets/label_io.h): the distance of its centre from the
  // fruit's middle along the long axis, over the half length, capped at 1; 0 for round fruit.
  std::vector<double> centre_offsets() const;
};

// Renders image `index` of a subset. The same arguments give the same pixels and labels on every run.
SynthScene render_scene(SynthSubset subset, int index, uint64_t seed);

struct SynthOptions {
  uint64_t seed = 42;
  int sss = 0, nss = 0, mos = 0;  // images per subset
  // Depth images go to <root>/<depth_dir>/<subset>/<stem>.png with the stem's trailing 'r' replaced by
  // depth_suffix: img/single-simple/000035r.png pairs with depth/single-simple/000035d.png.
  std::string depth_dir = "depth";
  std::string depth_suffix = "d";
  int threads = 0;  // 0: OpenMP's default
};

struct SynthSummary {
  int sss = 0, nss = 0, mos = 0;  // images written
  long fruits = 0, grasps = 0;
  double mean_w = 0, mean_h = 0;  // raw-image pixels (x 0.65 for the 416 model input)
};

// One image of a generated set: the scene it shows and its file stem.
struct SynthImage {
  SynthSubset subset;
  int index;  // within its subset: render_scene(subset, index, seed)
  std::string stem;
};

// The images that options ask for, in file order. Stems number them across subsets, six digits and 'r':
// single-simple 000000r.., then single-complex, then multi-object. Throws std::invalid_argument for a
// negative count.
std::vector<SynthImage> synth_images(const SynthOptions& options);

// The label file of a rendered scene: its grasps (raw pixels, fruit by fruit), their centre offsets and, as
// each grasp's object id, the index of its fruit in SynthScene::fruits.
XmlLabels synth_labels(const SynthScene& scene, const std::string& stem);

// Writes the NBMOD layout under root: img/<subset>/<stem>.png (8-bit RGB), the depth images (16-bit
// millimetres) and label/<subset>/<stem>.xml (roLabelImg, radians: synth_labels), stems as synth_images
// gives them. The files do not depend on the number of threads. Throws std::runtime_error when a file cannot be
// written, and, before writing anything, when root's img/, label/ or depth folder holds a file that this run
// does not write (an earlier, larger run's: it would be prepared with the new scenes); the files of a killed run
// of the same options are written over. <root>/camera.yaml, written once with save_camera, is the camera of every
// depth image (SynthScene::camera).
SynthSummary generate_synthetic_nbmod(const std::string& root, const SynthOptions& options);

}  // namespace ragrasp
