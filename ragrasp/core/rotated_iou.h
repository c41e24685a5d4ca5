#pragma once
// Exact IoU of two oriented rectangles (docs/method.md §5), in double precision. OpenCV 4.6's
// rotatedRectangleIntersection loses area when edges are collinear (opencv issue 23546), a case that
// same-angle anchors make common, so the intersection is computed here as a convex polygon.
#include "ragrasp/core/grasp.h"

namespace ragrasp {

// Area of the intersection of the two rectangles: the edge-pair crossings plus the corners of each
// rectangle that lie inside (or on) the other, ordered by angle around their centroid, shoelace area.
double intersection_area(const Grasp& a, const Grasp& b);

// Intersection over union; 0 when the union has no area.
double rotated_iou(const Grasp& a, const Grasp& b);

}  // namespace ragrasp
