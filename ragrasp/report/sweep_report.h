#pragma once
// The report of a sweep of trained models. An experiments script writes SWEEP_DIR/models.tsv: the header
// `model\tconfig\tstatus\trun\tseconds`, then one line per model with status done, failed or pending;
// `run` is the run folder (holding results.json) of a done model and the reason of a failed one. Lines
// under one model name are runs of that model (seeds): the report gives their mean and range. The
// report is SWEEP_DIR/report.md, with the paper's Table 3, accuracy against the number of anchors
// (SWEEP_DIR/accuracy_vs_anchors.png) and, for the models asked for, the sensitivity tables of the
// paper's Tables 4 to 7.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"
#include "ragrasp/core/config.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp {

enum class SweepStatus { kDone, kFailed, kPending };
constexpr std::array<Choice<SweepStatus>, 3> choice_names(SweepStatus) {
  return {{{SweepStatus::kDone, "done"}, {SweepStatus::kFailed, "failed"}, {SweepStatus::kPending, "pending"}}};
}

// One line of models.tsv.
struct SweepLine {
  std::string model, config;
  SweepStatus status = SweepStatus::kPending;
  std::string run;                // done: the run folder; failed: the reason
  std::optional<double> seconds;  // empty or "-" in the file: unknown
};

// A model of the sweep as the report shows it.
struct SweepModel {
  SweepLine line;
  SweepStatus status = SweepStatus::kPending;  // failed also when a done model's results do not read
  std::string failure;                         // why it failed: the tsv's reason, or the unreadable file
  std::optional<Architecture> architecture;    // from the run's config.yaml, else from the tsv's config
  int anchors = 0;                             // 0: unknown (no config read)
  std::optional<ModelResults> results;         // done models; named as in the tsv
  int epoch = 0, epochs = 0;                   // the evaluated checkpoint's epoch, of all trained
};

// Reads the sweep (relative paths in models.tsv are taken from SWEEP_DIR when they exist there, else from the
// current folder) and writes report.md and accuracy_vs_anchors.png into it, each atomically. `sensitivity`
// names models of the sweep (as in the tsv, or sanitised: "ragt-3-3" for "RAGT-3/3"). Throws
// std::runtime_error when models.tsv is missing or malformed (naming the file and line), or for a `sensitivity`
// name that is not in the sweep.
std::vector<SweepModel> write_sweep_report(const std::string& sweep_dir, const std::vector<std::string>& sensitivity);

}  // namespace ragrasp
