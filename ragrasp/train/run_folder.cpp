#include "ragrasp/train/run_folder.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "ragrasp/core/files.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/core/text.h"
#include "ragrasp/report/line_chart.h"

namespace ragrasp {

namespace fs = std::filesystem;

const char* const kEpochsCsvHeader =
    "epoch,loss,loss_pos,loss_neg,loss_reg,sss_acc,nss_acc,mean_acc,images_per_s,seconds,sweeps_acc";

namespace {
// The layout before sweeps_acc, the last column, was recorded.
constexpr std::string_view kEpochsCsvHeaderWithoutSweeps =
    "epoch,loss,loss_pos,loss_neg,loss_reg,sss_acc,nss_acc,mean_acc,images_per_s,seconds";
// An epoch's number must fit an int ("inf" and 1e10 parse as numbers too).
constexpr double kMaxEpochNumber = std::numeric_limits<int>::max();
}  // namespace

std::string create_run_folder(const std::string& out_root, const std::string& model_name) {
  fs::create_directories(out_root);
  const std::string base = sanitise_model_name(model_name);
  for (int n = 1;; ++n) {
    const fs::path dir = fs::path(out_root) / fmt::format("{}-{}", base, n);
    // create_directory is false when the folder exists: another run (even a concurrent one) has it.
    if (fs::create_directory(dir)) return dir.string();
  }
}

std::string epochs_csv(const std::vector<EpochRow>& rows) {
  std::string out = std::string(kEpochsCsvHeader) + "\n";
  for (const EpochRow& r : rows)
    out += fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6f},{:.6f},{:.6f},{:.3f},{:.2f},{:.6f}\n", r.epoch, r.loss,
                       r.loss_pos, r.loss_neg, r.loss_reg, r.sss_acc, r.nss_acc, r.mean_acc, r.images_per_s, r.seconds,
                       r.sweeps_acc);
  return out;
}

std::vector<EpochRow> read_epochs_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::string line;
  if (!std::getline(in, line) || (line != kEpochsCsvHeader && line != kEpochsCsvHeaderWithoutSweeps))
    throw std::runtime_error(fmt::format("{}: not an epochs file (expected the header {})", path, kEpochsCsvHeader));
  const std::string header = line;
  const std::size_t columns = header == kEpochsCsvHeader ? 11 : 10;
  std::vector<EpochRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<double> v;
    bool numbers = true;
    for (std::string_view field : split(line, ',')) numbers = numbers && parse_number(field, v.emplace_back());
    if (!numbers || v.size() != columns || v[0] != std::floor(v[0]) || !(v[0] >= 1 && v[0] <= kMaxEpochNumber))
      throw std::runtime_error(fmt::format("{}:{}: not a row of the {} numbers of {}", path, number, columns, header));
    const double sweeps = columns == 11 ? v[10] : std::nan("");
    const EpochRow r{static_cast<int>(v[0]), v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], sweeps};
    rows.push_back(r);
  }
  return rows;
}

void write_curves_png(const std::string& path, const std::vector<EpochRow>& rows, bool scored_on_test) {
  LineChart loss{"Training loss", "epoch", "loss (log scale)", {}, {}, true};
  LineChart accuracy{fmt::format("{} accuracy (angle <= {:g} deg, IoU >= {:g})", scored_on_test ? "Test" : "Validation",
                                 kAngleThresholdDeg, kIouThreshold),
                     "epoch",
                     "accuracy (%)",
                     {},
                     {},
                     false,
                     0,
                     100};
  std::vector<double> total, pos, neg, reg, sss, nss, mean;
  for (const EpochRow& r : rows) {
    loss.x.push_back(r.epoch);
    total.push_back(r.loss), pos.push_back(r.loss_pos), neg.push_back(r.loss_neg), reg.push_back(r.loss_reg);
    sss.push_back(100 * r.sss_acc), nss.push_back(100 * r.nss_acc), mean.push_back(100 * r.mean_acc);
  }
  accuracy.x = loss.x;
  loss.series = {{"loss", total, {40, 40, 40}},
                 {"L1 positive conf.", pos, {200, 120, 0}},
                 {"L2 negative conf.", neg, {0, 160, 0}},
                 {"L3 offsets", reg, {0, 0, 200}}};
  accuracy.series = {{"SSS", sss, {200, 120, 0}}, {"NSS", nss, {0, 0, 200}}, {"mean", mean, {40, 40, 40}}};
  const cv::Size panel(640, 420);
  cv::Mat image;
  cv::hconcat(draw_line_chart(loss, panel), draw_line_chart(accuracy, panel), image);
  write_image(path, image);
}

}  // namespace ragrasp
