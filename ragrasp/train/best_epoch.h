#pragma once
// Which epoch best.ckpt holds: the rule that weighs a new epoch's validation scores against the best epoch's.
#include "ragrasp/train/run_folder.h"

namespace ragrasp {

// Whether, and on what, a new epoch takes best.ckpt from the best epoch so far.
enum class BestEpochChoice {
  kStays,         // the best epoch keeps it
  kHigherMean,    // a higher validation mean accuracy
  kHigherSweeps,  // an equal mean, and a higher mean over the sensitivity sweeps
  kLater,         // equal in both: the later epoch, which has trained longer
};

// Weighs `later`, an epoch after `best`: a higher validation mean accuracy takes best.ckpt; at an equal one, a higher
// mean over the sensitivity sweeps (its grasps right more often at the stricter thresholds too); equal in both, the
// later epoch. A few hundred validation images make equal means common between neighbouring epochs. A sweep mean
// that is not known (NaN: a table written before it was recorded) breaks no tie: the earlier epoch stays. Figures
// within 1e-6 count as equal, as epochs.csv rounds them to six decimals and a resumed run weighs the best epoch's
// figures as read back from it.
BestEpochChoice weigh_against_best(const EpochRow& later, const EpochRow& best);

}  // namespace ragrasp
