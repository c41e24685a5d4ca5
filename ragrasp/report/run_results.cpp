#include "ragrasp/report/run_results.h"

#include <fmt/format.h>

#include <filesystem>

#include "ragrasp/core/files.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp {

namespace fs = std::filesystem;

void write_results(const std::string& run_dir, const RunResults& r) {
  std::string md = fmt::format("# Results: {}\n\n", r.model);
  md += fmt::format("Run `{}`, {} epochs; evaluated `{}` (epoch {}), the most confident grasp of each test image.\n\n",
                    r.run_dir, r.epochs, r.checkpoint, r.epoch);
  md += fmt::format("Test images: SSS {}, NSS {}.\n\n", r.sss.images, r.nss.images);
  for (const std::string& note : r.notes) md += "Note: " + note + "\n\n";
  md += "## Accuracy (angle <= 30 deg, IoU >= 0.25)\n\n" + accuracy_table_markdown({{r.model, r.sss, r.nss}}) + "\n";
  md += "## Angle sweep (IoU >= 0.25)\n\n" + angle_sweep_markdown(r.sss, r.nss) + "\n";
  md += "## IoU sweep (angle <= 30 deg)\n\n" + iou_sweep_markdown(r.sss, r.nss);
  write_file_atomically((fs::path(run_dir) / "results.md").string(), md);

  nlohmann::ordered_json json = {{"model", r.model},
                                 {"run", r.run_dir},
                                 {"checkpoint", r.checkpoint},
                                 {"epoch", r.epoch},
                                 {"epochs", r.epochs},
                                 {"sss", sweep_json(r.sss)},
                                 {"nss", sweep_json(r.nss)},
                                 {"mean", sweep_json(r.mean)},
                                 {"overall", sweep_json(r.overall)},
                                 {"training", r.training},
                                 {"notes", r.notes}};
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
    r.sss = sweep_from_json(json.at("sss"));
    r.nss = sweep_from_json(json.at("nss"));
    if (json.contains("mean")) r.mean = sweep_from_json(json.at("mean"));
    if (json.contains("overall")) r.overall = sweep_from_json(json.at("overall"));
    if (json.contains("training")) r.training = json.at("training");
    if (json.contains("notes")) r.notes = json.at("notes").get<std::vector<std::string>>();
    return r;
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a results file ({})", path, e.what()));
  }
}

}  // namespace ragrasp
