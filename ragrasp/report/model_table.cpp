#include "ragrasp/report/model_table.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <set>

#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/report/paper_results.h"

namespace ragrasp {

std::optional<BenchBest> read_bench_best(const std::string& path, const std::string& model) {
  const std::string text = read_text_file(path);
  std::optional<BenchBest> best;
  std::string measured;
  try {
    const auto json = nlohmann::json::parse(text);
    measured = json.at("model").get<std::string>();
    const ImageSize input = json.at("input").get<ImageSize>();
    const std::string device = json.value("device", "");
    for (const auto& row : json.at("rows")) {
      if (row.at("batch").get<int>() != 1) continue;
      const double speed = row.at("images_per_s").get<double>();
      if (!best || speed > best->images_per_s)
        best = BenchBest{row.at("path").get<std::string>(), input, speed, device};
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a ragrasp bench file ({})", path, e.what()));
  }
  if (!same_model(measured, model))
    throw std::runtime_error(fmt::format("{}: the bench of {}, not of {}", path, measured, model));
  return best;
}

std::string model_table_markdown(const std::vector<ModelTableRow>& rows) {
  std::set<std::string> inputs;
  for (const auto& r : rows) inputs.insert(input_size_name(r.input_size));
  std::string sizes;
  for (const std::string& s : inputs) sizes += (sizes.empty() ? "" : ", ") + s;
  std::string md = fmt::format(
      "Parameters as PyTorch counts them; GMACs of one forward pass at the config's input size ({} px), counted "
      "as the paper's thop does; images/s: the fastest path of `ragrasp bench` at batch 1 on this machine. The "
      "paper measured on an NVIDIA A40.\n\n",
      sizes);
  md +=
      "| Model | Parameters (M) | GMACs | Images/s | Measured with | Paper parameters (M) | Paper GMACs | "
      "Paper images/s (A40) |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    md += fmt::format("| {} | {:.2f} | {:.2f} |", r.model, r.parameters / 1e6, r.macs / 1e9);
    md += r.bench ? fmt::format(" {:.1f} | {}, {} px{} |", r.bench->images_per_s, r.bench->path,
                                input_size_name(r.bench->input), r.bench->device.empty() ? "" : ", " + r.bench->device)
                  : std::string(" - | - |");
    const PaperModelSize* paper = paper_entry(kPaperTable2, r.model);
    md += paper ? fmt::format(" {:.2f} | {:.2f} | {:.1f} |\n", paper->parameters_m, paper->gmacs, paper->images_per_s)
                : std::string(" | | |\n");
  }
  return md;
}

}  // namespace ragrasp
