#pragma once
// The NBMOD paper's own numbers that docs/method.md gives, for the reports to set beside the measured ones.
#include <array>
#include <string>

#include "ragrasp/core/config.h"
#include "ragrasp/core/text.h"

namespace ragrasp {

// The order in which the paper's tables list the architectures.
inline constexpr std::array<Architecture, 4> kPaperArchitectureOrder{Architecture::kRara, Architecture::kRast,
                                                                     Architecture::kRagt2, Architecture::kRagt3};
// The position of `a` in kPaperArchitectureOrder.
inline int paper_order(Architecture a) {
  for (std::size_t i = 0; i < kPaperArchitectureOrder.size(); ++i)
    if (kPaperArchitectureOrder[i] == a) return static_cast<int>(i);
  return static_cast<int>(kPaperArchitectureOrder.size());
}

// Table 2 (NVIDIA A40).
struct PaperModelSize {
  const char* model;
  double parameters_m, gmacs, images_per_s;
};
inline constexpr std::array<PaperModelSize, 4> kPaperTable2{{{"RARA-3", 17.96, 13.45, 815.2},
                                                             {"RAST-3", 19.64, 10.55, 669.6},
                                                             {"RAGT-2/3", 17.94, 6.88, 844.0},
                                                             {"RAGT-3/3", 17.77, 8.39, 742.4}}};

// Table 3, in %.
struct PaperAccuracy {
  const char* model;
  double sss, nss, mean;
};
inline constexpr std::array<PaperAccuracy, 4> kPaperTable3{{{"RARA-3", 98.2, 94.8, 96.5},
                                                            {"RAST-9", 97.6, 97.2, 97.4},
                                                            {"RAGT-2/3", 98.6, 98.0, 98.3},
                                                            {"RAGT-3/3", 99.2, 98.8, 99.0}}};

// The sensitivity sweeps of RAGT-3/3, the mean of SSS and NSS in %, at kAngleSweepDeg and kIouSweep.
inline constexpr const char* kPaperSweepModel = "RAGT-3/3";
inline constexpr std::array<double, 5> kPaperAngleSweepMean{99.0, 98.8, 98.8, 97.0, 81.4};
inline constexpr std::array<double, 5> kPaperIouSweepMean{99.0, 98.4, 98.0, 97.2, 95.5};

// The entry of `table` for `model`, or nullptr.
template <typename Entry, std::size_t N>
const Entry* paper_entry(const std::array<Entry, N>& table, const std::string& model) {
  for (const Entry& e : table)
    if (same_model(e.model, model)) return &e;
  return nullptr;
}

}  // namespace ragrasp
