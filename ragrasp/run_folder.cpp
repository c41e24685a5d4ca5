#include "ragrasp/run_folder.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "ragrasp/eval_report.h"
#include "ragrasp/file_io.h"
#include "ragrasp/line_chart.h"

namespace ragrasp {

namespace fs = std::filesystem;

const char* const kEpochsCsvHeader =
    "epoch,loss,loss_pos,loss_neg,loss_reg,sss_acc,nss_acc,mean_acc,images_per_s,seconds";

std::string sanitise_model_name(const std::string& name) {
  std::string out;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!out.empty() && out.back() != '-') {
      out += '-';
    }
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "model" : out;
}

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
    out += fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6f},{:.6f},{:.6f},{:.3f},{:.2f}\n", r.epoch, r.loss,
                       r.loss_pos, r.loss_neg, r.loss_reg, r.sss_acc, r.nss_acc, r.mean_acc, r.images_per_s, r.seconds);
  return out;
}

std::vector<EpochRow> read_epochs_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::string line;
  if (!std::getline(in, line) || line != kEpochsCsvHeader)
    throw std::runtime_error(fmt::format("{}: not an epochs file (expected the header {})", path, kEpochsCsvHeader));
  std::vector<EpochRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<double> v;
    bool numbers = true;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) {
      std::size_t used = 0;
      try {
        v.push_back(std::stod(field, &used));
      } catch (const std::exception&) {
        numbers = false;
      }
      numbers = numbers && used == field.size();
    }
    if (!numbers || v.size() != 10 || v[0] != std::floor(v[0]))
      throw std::runtime_error(
          fmt::format("{}:{}: not a row of the ten numbers of {}", path, number, kEpochsCsvHeader));
    const EpochRow r{static_cast<int>(v[0]), v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]};
    rows.push_back(r);
  }
  return rows;
}

void write_curves_png(const std::string& path, const std::vector<EpochRow>& rows) {
  LineChart loss{"Training loss", "epoch", "loss (log scale)", {}, {}, true};
  LineChart accuracy{"Test accuracy (angle <= 30 deg, IoU >= 0.25)", "epoch", "accuracy (%)", {}, {}, false, 0, 100};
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
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error(fmt::format("{}: cannot encode the curves", path));
  write_file_atomically(path, std::string(png.begin(), png.end()));
}

namespace {

// A YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// The shortest text that reads back as the same double.
std::string number(double v) { return fmt::format("{}", v); }

}  // namespace

std::string resolved_config_yaml(const Config& c) {
  const ModelConfig& m = c.model;
  const TrainConfig& t = c.train;
  std::string out = fmt::format("# Resolved from {}: every key, as this run used it.\nmodel:\n", c.path);
  out += fmt::format("  name: {}\n  architecture: {}\n  anchors: {}\n", quoted(m.name),
                     architecture_name(m.architecture), m.anchors);
  out += fmt::format("  anchor_w: {}\n  anchor_h: {}\n  input_size: {}\n  dropout: {}\n  init: {}\n",
                     number(m.anchor_w), number(m.anchor_h), m.input_size, number(m.dropout),
                     initialisation_name(m.init));
  if (!m.pretrained.empty()) out += fmt::format("  pretrained: {}\n", quoted(m.pretrained));
  if (!m.head.empty()) {
    out += "  head:\n";
    for (const auto& [key, value] : m.head) out += fmt::format("    {}: {}\n", key, value);
  }
  out += fmt::format("train:\n  batch_size: {}\n  epochs: {}\n  lambda_pos: {}\n  lambda_neg: {}\n  lambda_reg: {}\n",
                     t.batch_size, t.epochs, number(t.lambda_pos), number(t.lambda_neg), number(t.lambda_reg));
  out += fmt::format(
      "  seed: {}\n  ema_decay: {}\n  precision: {}\n  fp32_epochs: {}\n  assignment: {}\n  optimizer:\n    lr: {}\n    beta1: {}\n    beta2: {}\n    eps: {}\n"
      "    weight_decay: {}\n    clip_grad_norm: {}\n",
      t.seed, number(t.ema_decay), precision_name(t.precision), t.fp32_epochs,
      assignment_name(t.assignment), number(t.optimizer.lr), number(t.optimizer.beta1), number(t.optimizer.beta2), number(t.optimizer.eps),
      number(t.optimizer.weight_decay), number(t.optimizer.clip_grad_norm));
  out += fmt::format("  schedule:\n    decay: {}\n    warmup_steps: {}\n    final_ratio: {}\n",
                     lr_decay_name(t.schedule.decay), t.schedule.warmup_steps, number(t.schedule.final_ratio));
  out += fmt::format("  label_weights:\n    enabled: {}\n    centre_zone: {}\n    outer_weight: {}\n",
                     t.label_weights.enabled, number(t.label_weights.centre_zone),
                     number(t.label_weights.outer_weight));
  return out;
}

void write_run_record(const std::string& run_dir, const RunRecord& r) {
  const nlohmann::ordered_json json = {{"data", fs::absolute(r.data).lexically_normal().string()},
                                       {"train_limit", r.train_limit},
                                       {"test_limit", r.test_limit},
                                       {"augment", r.augment}};
  write_file_atomically((fs::path(run_dir) / "run.json").string(), json.dump(1) + "\n");
}

RunRecord read_run_record(const std::string& run_dir) {
  const std::string path = (fs::path(run_dir) / "run.json").string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open (not a run folder?)", path));
  try {
    const auto json = nlohmann::json::parse(in);
    return RunRecord{json.at("data").get<std::string>(), json.at("train_limit").get<std::size_t>(),
                     json.at("test_limit").get<std::size_t>(), json.at("augment").get<bool>()};
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a complete run record: {}", path, e.what()));
  }
}

void write_results(const std::string& run_dir, const RunResults& r) {
  std::string md = fmt::format("# Results: {}\n\n", r.model);
  md += fmt::format("Run `{}`, {} epochs; evaluated `{}` (epoch {}), the most confident grasp of each test image.\n\n",
                    r.run_dir, r.epochs, r.checkpoint, r.epoch);
  md += fmt::format("Test images: SSS {}, NSS {}.\n\n", r.sss.images, r.nss.images);
  md += "## Accuracy (angle <= 30 deg, IoU >= 0.25)\n\n" + accuracy_table_markdown({{r.model, r.sss, r.nss}}) + "\n";
  md += "## Angle sweep (IoU >= 0.25)\n\n" + angle_sweep_markdown(r.sss, r.nss) + "\n";
  md += "## IoU sweep (angle <= 30 deg)\n\n" + iou_sweep_markdown(r.sss, r.nss);
  write_file_atomically((fs::path(run_dir) / "results.md").string(), md);

  nlohmann::ordered_json json = {
      {"model", r.model},         {"run", r.run_dir},           {"checkpoint", r.checkpoint},
      {"epoch", r.epoch},         {"epochs", r.epochs},         {"sss", sweep_json(r.sss)},
      {"nss", sweep_json(r.nss)}, {"mean", sweep_json(r.mean)}, {"overall", sweep_json(r.overall)},
      {"training", r.training}};
  write_file_atomically((fs::path(run_dir) / "results.json").string(), json.dump(1) + "\n");
}

}  // namespace ragrasp
