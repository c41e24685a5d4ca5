#include "ragrasp/train/best_epoch.h"

#include <cmath>

namespace ragrasp {
namespace {

constexpr double kSame = 1e-6;

// 1, -1 or 0 as a is above, below or within kSame of b.
int compare(double a, double b) { return a > b + kSame ? 1 : a < b - kSame ? -1 : 0; }

}  // namespace

BestEpochChoice weigh_against_best(const EpochRow& later, const EpochRow& best) {
  if (const int c = compare(later.mean_acc, best.mean_acc))
    return c > 0 ? BestEpochChoice::kHigherMean : BestEpochChoice::kStays;
  if (std::isnan(later.sweeps_acc) || std::isnan(best.sweeps_acc)) return BestEpochChoice::kStays;
  if (const int c = compare(later.sweeps_acc, best.sweeps_acc))
    return c > 0 ? BestEpochChoice::kHigherSweeps : BestEpochChoice::kStays;
  return BestEpochChoice::kLater;
}

}  // namespace ragrasp
