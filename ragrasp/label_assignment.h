#pragma once
// Which label an anchor keeps when several fall on it (the same cell and angle bin): the last in file order
// (the authors' code), or the central one, whose targets tx, ty, ttheta are smallest in squares (the label
// nearest the middle of the cell and of the bin; the first of equals). File order is the annotator's, so the
// last label is an arbitrary one of the anchor's; the central one is a function of the geometry alone.

namespace ragrasp {

enum class LabelAssignment { kLast, kCentral };

}  // namespace ragrasp
