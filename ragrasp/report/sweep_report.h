#pragma once
// The report of a sweep of trained models. An experiments script writes SWEEP_DIR/models.tsv: the header
// `model\tconfig\tstatus\trun\tseconds`, then one line per model with status done, failed or pending;
// `run` is the run folder (holding results.json) of a done model and the reason of a failed one. Lines
// under one model name are runs of that model (seeds): the report gives their mean and range. The
// report is SWEEP_DIR/report.md, with the paper's Table 3, accuracy against the number of anchors
// (SWEEP_DIR/accuracy_vs_anchors.png) and, for the models asked for, the sensitivity tables of the
// paper's Tables 4 to 7.
#include <array>
#include <opencv2/core.hpp>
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

// Throws std::runtime_error naming the file, and the line where one is malformed.
std::vector<SweepLine> read_sweep_tsv(const std::string& path);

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

// Reads models.tsv and every run it names. Relative paths in the tsv are taken from SWEEP_DIR when they
// exist there, else from the current folder.
std::vector<SweepModel> load_sweep(const std::string& sweep_dir);

// report.md. `sensitivity` names models of the sweep (as in the tsv, or sanitised: "ragt-3-3" for
// "RAGT-3/3"); throws std::runtime_error for a name that is not in it.
std::string sweep_report_markdown(const std::string& title, const std::vector<SweepModel>& models,
                                  const std::vector<std::string>& sensitivity);

// One 640x420 panel of mean, SSS and NSS accuracy against anchors when the done models are of one
// architecture; else three such panels side by side (mean, SSS, NSS) with one series per architecture.
cv::Mat accuracy_vs_anchors_chart(const std::vector<SweepModel>& models);

// Reads the sweep and writes report.md and accuracy_vs_anchors.png into it, each atomically.
std::vector<SweepModel> write_sweep_report(const std::string& sweep_dir, const std::vector<std::string>& sensitivity);

}  // namespace ragrasp
