#pragma once
// Which label an anchor learns when several fall on it (the same cell and angle bin): the last in file order
// (the authors' code); the central one, whose targets tx, ty, ttheta are smallest in squares (the label
// nearest the middle of the cell and of the bin; the first of equals); or, at each step, the nearest one: the
// label the anchor's predicted offsets are closest to (least squared error over the five), as in a
// multiple-choice loss. File order is the annotator's, so the last label is an arbitrary one of the anchor's;
// the central one is a function of the geometry alone. Each is a correct answer for the rectangle metric, and
// the nearest one does not ask the net to tell which of them the geometry picks: in a cluttered scene the
// central free grasp depends on which of its neighbours an obstacle blocks.

namespace ragrasp {

enum class LabelAssignment { kLast, kCentral, kNearest };

}  // namespace ragrasp
