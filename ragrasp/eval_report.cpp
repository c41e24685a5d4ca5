#include "ragrasp/eval_report.h"

#include <fmt/format.h>

namespace ragrasp {
namespace {

std::string angle_key(double degrees) { return fmt::format("{:g}", degrees); }
std::string iou_key(double iou) { return fmt::format("{:.2f}", iou); }
std::string percent(double fraction) { return fmt::format("{:.1f}", 100.0 * fraction); }

std::string sweep_table(const std::vector<std::string>& headers, const SweepResult& sss, const SweepResult& nss,
                        std::array<double, 5> SweepResult::*accuracies) {
  std::string table = "| Subset |";
  std::string rule = "|---|";
  for (const std::string& h : headers) {
    table += " " + h + " |";
    rule += "---|";
  }
  table += "\n" + rule + "\n";
  const SweepResult mean = mean_of_subsets({sss, nss});
  for (const auto& [name, result] : {std::pair{"SSS", &sss}, std::pair{"NSS", &nss}, std::pair{"Mean", &mean}}) {
    table += fmt::format("| {} |", name);
    for (double a : result->*accuracies) table += " " + percent(a) + " |";
    table += "\n";
  }
  return table;
}

}  // namespace

nlohmann::ordered_json sweep_json(const SweepResult& result) {
  nlohmann::ordered_json angle = nlohmann::ordered_json::object(), iou = nlohmann::ordered_json::object();
  for (size_t i = 0; i < kAngleSweepDeg.size(); ++i) angle[angle_key(kAngleSweepDeg[i])] = result.angle_accuracy[i];
  for (size_t i = 0; i < kIouSweep.size(); ++i) iou[iou_key(kIouSweep[i])] = result.iou_accuracy[i];
  nlohmann::ordered_json json;
  json["images"] = result.images;
  json["angle_sweep"] = angle;
  json["iou_sweep"] = iou;
  return json;
}

std::string accuracy_table_markdown(const std::vector<ModelResults>& models) {
  std::string table = "| Model | SSS (%) | NSS (%) | Mean (%) |\n|---|---|---|---|\n";
  for (const ModelResults& m : models)
    table += fmt::format("| {} | {} | {} | {} |\n", m.model, percent(m.sss.accuracy()), percent(m.nss.accuracy()),
                         percent(mean_of_subsets({m.sss, m.nss}).accuracy()));
  return table;
}

std::string angle_sweep_markdown(const SweepResult& sss, const SweepResult& nss) {
  std::vector<std::string> headers;
  for (double a : kAngleSweepDeg) headers.push_back(angle_key(a) + "°");
  return sweep_table(headers, sss, nss, &SweepResult::angle_accuracy);
}

std::string iou_sweep_markdown(const SweepResult& sss, const SweepResult& nss) {
  std::vector<std::string> headers;
  for (double t : kIouSweep) headers.push_back(iou_key(t));
  return sweep_table(headers, sss, nss, &SweepResult::iou_accuracy);
}

}  // namespace ragrasp
