#include "ragrasp/report/run_results.h"

#include <fmt/format.h>

#include <filesystem>

#include "ragrasp/core/files.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

nlohmann::ordered_json score_json(const SweepResult& sss, const SweepResult& nss, const SweepResult& mean,
                                  const SweepResult& overall) {
  return {
      {"sss", sweep_json(sss)}, {"nss", sweep_json(nss)}, {"mean", sweep_json(mean)}, {"overall", sweep_json(overall)}};
}

nlohmann::ordered_json score_json(const TestScore& s) { return score_json(s.sss, s.nss, s.mean, s.overall); }

TestScore score_from_json(const nlohmann::json& j) {
  return TestScore{sweep_from_json(j.at("sss")), sweep_from_json(j.at("nss")), sweep_from_json(j.at("mean")),
                   sweep_from_json(j.at("overall"))};
}

}  // namespace

void write_results(const std::string& run_dir, const RunResults& r) {
  const bool nbmod = r.sss.images + r.nss.images > 0;  // else a data set without SSS and NSS: all images
  std::string md = fmt::format("# Results: {}\n\n", r.model);
  md += fmt::format("Run `{}`, {} epochs. `{}` (epoch {}) was chosen on {}.\n\n", r.run_dir, r.epochs, r.checkpoint,
                    r.epoch, r.selection.empty() ? "the test images" : r.selection);
  if (!r.weights_start.empty()) md += fmt::format("Weights: {}.\n\n", r.weights_start);
  md += nbmod ? fmt::format("Test images: SSS {}, NSS {}; the most confident grasp of each.\n\n", r.sss.images,
                            r.nss.images)
              : fmt::format("Test images: {}; the most confident grasp of each.\n\n", r.overall.images);
  if (r.single_pass)
    md +=
        "Each image averaged with its three flips (model.flip_average: four passes an image, ragrasp's "
        "test-time augmentation, not the paper's); the row marked one pass is best.ckpt the paper's way.\n\n";
  for (const std::string& note : r.notes) md += "Note: " + note + "\n\n";
  md += fmt::format("## Accuracy (angle <= {:g} deg, IoU >= {:g})\n\n", kAngleThresholdDeg, kIouThreshold);
  if (nbmod) {
    std::vector<ModelResults> rows = {{r.model, r.sss, r.nss}};  // best.ckpt: the run's result
    if (r.last) rows.push_back({fmt::format("{}, last.ckpt (epoch {})", r.model, r.epochs), r.last->sss, r.last->nss});
    if (r.single_pass) rows.push_back({r.model + ", best.ckpt in one pass", r.single_pass->sss, r.single_pass->nss});
    md += accuracy_table_markdown(rows) + "\n";
    md += fmt::format("## Angle sweep (IoU >= {:g}), best.ckpt\n\n", kIouThreshold) +
          angle_sweep_markdown(r.sss, r.nss) + "\n";
    md += fmt::format("## IoU sweep (angle <= {:g} deg), best.ckpt\n\n", kAngleThresholdDeg) +
          iou_sweep_markdown(r.sss, r.nss);
  } else {
    md += "| Checkpoint | Images | Accuracy (%) |\n|---|---|---|\n";
    md += fmt::format("| best.ckpt (epoch {}) | {} | {} |\n", r.epoch, r.overall.images, percent(r.overall.accuracy()));
    if (r.last)
      md += fmt::format("| last.ckpt (epoch {}) | {} | {} |\n", r.epochs, r.last->overall.images,
                        percent(r.last->overall.accuracy()));
    if (r.single_pass)
      md += fmt::format("| best.ckpt in one pass | {} | {} |\n", r.single_pass->overall.images,
                        percent(r.single_pass->overall.accuracy()));
  }
  write_file_atomically((fs::path(run_dir) / "results.md").string(), md);

  nlohmann::ordered_json json = {
      {"model", r.model},   {"run", r.run_dir},         {"checkpoint", r.checkpoint},      {"epoch", r.epoch},
      {"epochs", r.epochs}, {"selection", r.selection}, {"weights_start", r.weights_start}};
  json.update(score_json(r.sss, r.nss, r.mean, r.overall));
  if (r.last) json["last"] = score_json(*r.last);
  json["flip_average"] = r.single_pass.has_value();
  if (r.single_pass) json["single_pass"] = score_json(*r.single_pass);
  json["training"] = r.training;
  json["notes"] = r.notes;
  write_file_atomically((fs::path(run_dir) / "results.json").string(), json.dump(1) + "\n");
}

RunResults read_results(const std::string& run_dir) {
  const std::string path = (fs::path(run_dir) / "results.json").string();
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: missing (the run did not finish?)", path));
  try {
    const auto json = nlohmann::json::parse(read_text_file(path));
    RunResults r;
    r.model = json.at("model").get<std::string>();
    r.run_dir = json.value("run", "");
    r.checkpoint = json.value("checkpoint", "");
    r.epoch = json.value("epoch", 0);
    r.epochs = json.value("epochs", 0);
    r.selection = json.value("selection", "");
    r.weights_start = json.value("weights_start", "");
    r.sss = sweep_from_json(json.at("sss"));
    r.nss = sweep_from_json(json.at("nss"));
    if (json.contains("mean")) r.mean = sweep_from_json(json.at("mean"));
    if (json.contains("overall")) r.overall = sweep_from_json(json.at("overall"));
    if (json.contains("last")) r.last = score_from_json(json.at("last"));
    if (json.contains("single_pass")) r.single_pass = score_from_json(json.at("single_pass"));
    if (json.contains("training")) r.training = json.at("training");
    if (json.contains("notes")) r.notes = json.at("notes").get<std::vector<std::string>>();
    return r;
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a results file ({})", path, e.what()));
  }
}

}  // namespace ragrasp
