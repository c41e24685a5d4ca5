#pragma once
// Twenty fruit-like kinds for the synthetic NBMOD scenes. Each fruit is a body of revolution around a
// gently bent spine, seen from above: a radius profile along the spine gives both its outline and a
// height field, which shades it, casts its shadow and goes into the depth image.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/synth_canvas.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

// How NBMOD labels a kind: round fruit get a star of grasps through the centre, long fruit parallel
// grasps across the body.
enum class FruitClass { Round, Long };

enum class FruitProfile { Sphere, Lemon, Pear, Capsule, Taper, Banana, Eggplant, Corn, Tuber };

// The surface pattern, and which stem, calyx or tip is painted on.
enum class FruitSkin {
  Apple,
  Citrus,
  Peach,
  Tomato,
  Plum,
  Kiwi,
  Pear,
  Persimmon,
  Pomegranate,
  Mango,
  Banana,
  Cucumber,
  Carrot,
  Eggplant,
  Corn,
  Zucchini,
  SweetPotato,
  Chili
};

struct FruitKind {
  const char* name;
  FruitClass cls;
  FruitProfile profile;
  FruitSkin skin;
  double radius_min, radius_max;  // the body's largest radius, raw-image pixels at scale 1
  double aspect_min, aspect_max;  // half length over that radius
  double bend_max;                // spine sag at the ends, as a fraction of the half length
  cv::Vec3f colour_a, colour_b;   // two skin colours, RGB in [0, 1], mixed by the skin pattern
  float specular, shininess;
  float flatten;  // height over radius of the cross-section (1: round)
};

// The twenty kinds, round ones first.
const std::vector<FruitKind>& fruit_kinds();

// One fruit placed in the image. Local frame: u along the spine (the long axis, at angle theta), v across;
// t = u / half_length runs from -1 to 1; the spine is v = bend * t^2.
struct FruitBody {
  int kind = 0;
  Point2 origin;  // spine point at t = 0: the centre of a round fruit's star of grasps
  double theta = 0;
  double radius = 0;
  double half_length = 0;
  double bend = 0;  // pixels
  float tint = 0;   // per-fruit shift of the colour mix in [-1, 1]
  uint32_t skin_seed = 0;

  const FruitKind& info() const { return fruit_kinds()[static_cast<size_t>(kind)]; }
  // Radius at t in pixels; zero outside [-1, 1].
  double radius_at(double t) const;
  Point2 spine_point(double t) const;
  // Direction of the spine at t, radians.
  double tangent_at(double t) const;
  // A rectangle that holds the whole fruit.
  cv::Rect bounds() const;
};

// Draws the size, aspect, bend and colour of a fruit of the given kind; scale multiplies its size.
FruitBody make_fruit(int kind, Point2 origin, double theta, double scale, SynthRng& rng);

// Renders a fruit lying on a support base_height pixels above the table.
Layer render_fruit(const FruitBody& fruit, const Light& light, float base_height);

}  // namespace ragrasp
