#include "ragrasp/core/grasp.h"

#include <cmath>
#include <utility>

namespace ragrasp {

double wrap_pi(double theta) {
  double t = std::fmod(theta, kPi);
  if (t < 0) t += kPi;
  if (t >= kPi) t -= kPi;  // fmod of a value just below a multiple can round up
  return t;
}

double wrap_180(double degrees) {
  double t = std::fmod(degrees, 180.0);
  if (t < 0) t += 180.0;
  if (t >= 180.0) t -= 180.0;
  return t;
}

double angle_distance_deg(double a_deg, double b_deg) {
  const double d = std::fabs(wrap_180(a_deg) - wrap_180(b_deg));
  return std::min(d, 180.0 - d);
}

std::array<Point2, 4> corners(const Grasp& g) {
  const double c = std::cos(g.theta), s = std::sin(g.theta);
  const double wx = 0.5 * g.w * c, wy = 0.5 * g.w * s;   // half the w edge
  const double hx = -0.5 * g.h * s, hy = 0.5 * g.h * c;  // half the h edge
  return {Point2{g.cx - wx - hx, g.cy - wy - hy}, Point2{g.cx + wx - hx, g.cy + wy - hy},
          Point2{g.cx + wx + hx, g.cy + wy + hy}, Point2{g.cx - wx + hx, g.cy - wy + hy}};
}

Grasp canonical(Grasp g) {
  if (g.h > g.w) {
    std::swap(g.w, g.h);
    g.theta += kPi / 2;
  }
  g.theta = wrap_pi(g.theta);
  return g;
}

}  // namespace ragrasp
