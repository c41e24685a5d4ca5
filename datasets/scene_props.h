#pragma once
// What surrounds the fruit in the synthetic scenes: the backdrop (a round white table over a floor, or a
// textured surface) and distractor objects (books, boxes, tape, remotes, tools...), none of them labelled.
#include <cstdint>

#include <opencv2/core.hpp>

#include "datasets/synth_canvas.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

enum class BackdropStyle {
  PlainTable,  // white table, mild tint and texture (NBMOD's single-simple look)
  PaperTable,  // the table with coloured paper discs and sheets lying on it
  FoamMat,     // a coloured puzzle foam mat filling the view
  WoodTable,   // wood grain
};

struct Backdrop {
  cv::Mat colour;  // CV_32FC3, RGB in [0, 1]
  cv::Mat height;  // CV_32F pixels relative to the table top: 0 on the table, negative on the floor
};

// Paints out, reusing its buffers.
void render_backdrop(BackdropStyle style, cv::Size size, SynthRng& rng, Backdrop& out);

enum class PropKind { Book, Box, Tape, Remote, Calculator, Pliers, Wrench, Can, Marker, Multimeter };
constexpr int kPropKinds = 10;

// Books lie flat (a fruit may rest on one; fingers can close over one); the rest stand up and block fingers.
bool prop_blocks(PropKind kind);

struct Prop {
  PropKind kind = PropKind::Box;
  Point2 centre;
  double theta = 0;  // direction of its length, radians
  double length = 0, width = 0;
  float height = 0;   // top above the table, pixels
  uint64_t seed = 0;  // its colours and details
  // A circle around the centre that holds the whole prop.
  double reach() const;
};

Prop make_prop(PropKind kind, Point2 centre, double theta, double scale, SynthRng& rng);

// view runs from the prop's centre to the point right under the camera, in pixels: the top of a tall prop
// shifts away from that point, showing the sides that face it.
Layer render_prop(const Prop& prop, Point2 view);

}  // namespace ragrasp
