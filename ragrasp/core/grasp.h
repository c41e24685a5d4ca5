#pragma once
// The grasp rectangle shared by every part of ragrasp (docs/method.md §1).
#include <array>
#include <vector>

namespace ragrasp {

constexpr double kPi = 3.14159265358979323846;

// An oriented grasp rectangle in image pixels (y down). w is the gripper opening (the long side),
// h the finger width, theta the angle of the w edge to +x in radians, clockwise on screen.
struct Grasp {
  double cx = 0, cy = 0, w = 0, h = 0, theta = 0;
};

struct Point2 {
  double x = 0, y = 0;
};

inline double degrees(double radians) { return radians * 180.0 / kPi; }

// Wraps an angle in radians into [0, pi).
double wrap_pi(double theta);
// Wraps an angle in degrees into [0, 180).
double wrap_180(double degrees);
// The smallest difference of two grasp angles in degrees, modulo 180: in [0, 90].
double angle_distance_deg(double a_deg, double b_deg);

// The four corners in order: the two ends of one w edge, then the other w edge in reverse,
// so that consecutive corners share an edge.
std::array<Point2, 4> corners(const Grasp& g);

// Makes w >= h by swapping and turning by pi/2 where needed, then wraps theta into [0, pi)
// (the authors' labelling rule).
Grasp canonical(Grasp g);

}  // namespace ragrasp
