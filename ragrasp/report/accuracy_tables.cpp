#include "ragrasp/report/accuracy_tables.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace ragrasp {
namespace {

std::string angle_key(double degrees) { return fmt::format("{:g}", degrees); }
std::string iou_key(double iou) { return fmt::format("{:.2f}", iou); }

std::vector<std::string> angle_headers() {
  std::vector<std::string> headers;
  for (double a : kAngleSweepDeg) headers.push_back(angle_key(a) + "°");
  return headers;
}

std::vector<std::string> iou_headers() {
  std::vector<std::string> headers;
  for (double t : kIouSweep) headers.push_back(iou_key(t));
  return headers;
}

// The header and rule of a sweep table whose first columns are `leading`.
std::string sweep_table_head(const std::vector<std::string>& leading, const std::vector<std::string>& headers) {
  std::string table = "|", rule = "|";
  for (const std::string& h : leading) table += " " + h + " |", rule += "---|";
  for (const std::string& h : headers) table += " " + h + " |", rule += "---|";
  return table + "\n" + rule + "\n";
}

// The rows SSS, NSS and Mean, each after the leading cells `leading[i]` (an empty cell stays blank).
std::string sweep_rows(const std::array<std::vector<std::string>, 3>& leading, const SweepResult& sss,
                       const SweepResult& nss, std::array<double, 5> SweepResult::*accuracies) {
  const SweepResult mean = mean_of_subsets({sss, nss});
  const SweepResult* results[] = {&sss, &nss, &mean};
  std::string rows;
  for (int i = 0; i < 3; ++i) {
    rows += "|";
    for (const std::string& cell : leading[i]) rows += cell.empty() ? " |" : " " + cell + " |";
    for (double a : results[i]->*accuracies) rows += " " + percent(a) + " |";
    rows += "\n";
  }
  return rows;
}

std::string sweep_table(const std::vector<std::string>& headers, const SweepResult& sss, const SweepResult& nss,
                        std::array<double, 5> SweepResult::*accuracies) {
  return sweep_table_head({"Subset"}, headers) + sweep_rows({{{"SSS"}, {"NSS"}, {"Mean"}}}, sss, nss, accuracies);
}

std::string models_sweep_table(const std::vector<std::string>& headers, const std::vector<ModelResults>& models,
                               std::array<double, 5> SweepResult::*accuracies) {
  std::string table = sweep_table_head({"Model", "Subset"}, headers);
  for (const ModelResults& m : models)
    table += sweep_rows({{{m.model, "SSS"}, {"", "NSS"}, {"", "Mean"}}}, m.sss, m.nss, accuracies);
  return table;
}

std::array<double, 5> accuracies_of(const nlohmann::json& sweep, const std::string& name,
                                    const std::vector<std::string>& keys) {
  const auto& values = sweep.at(name);
  std::array<double, 5> out{};
  for (size_t i = 0; i < keys.size(); ++i) out[i] = values.at(keys[i]).get<double>();
  return out;
}

}  // namespace

std::string percent(double fraction) { return fmt::format("{:.1f}", 100.0 * fraction); }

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

SweepResult sweep_from_json(const nlohmann::json& json) {
  std::vector<std::string> angle_keys, iou_keys;
  for (double a : kAngleSweepDeg) angle_keys.push_back(angle_key(a));
  for (double t : kIouSweep) iou_keys.push_back(iou_key(t));
  SweepResult r;
  try {
    r.images = json.at("images").get<int>();
    r.angle_accuracy = accuracies_of(json, "angle_sweep", angle_keys);
    r.iou_accuracy = accuracies_of(json, "iou_sweep", iou_keys);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("not a sweep result ({})", e.what()));
  }
  if (r.images < 0) throw std::runtime_error(fmt::format("not a sweep result ('images' is {})", r.images));
  for (const auto& [sweep, accuracies] :
       {std::pair{"angle_sweep", &r.angle_accuracy}, std::pair{"iou_sweep", &r.iou_accuracy}})
    for (double a : *accuracies)
      if (!(a >= 0 && a <= 1))
        throw std::runtime_error(
            fmt::format("not a sweep result ('{}' holds {}, not a fraction from 0 to 1)", sweep, a));
  for (size_t i = 0; i < r.angle_accuracy.size(); ++i) {
    r.angle_correct[i] = static_cast<int>(std::lround(r.angle_accuracy[i] * r.images));
    r.iou_correct[i] = static_cast<int>(std::lround(r.iou_accuracy[i] * r.images));
  }
  return r;
}

std::string accuracy_table_markdown(const std::vector<ModelResults>& models) {
  std::string table = kAccuracyTableHead;
  for (const ModelResults& m : models)
    table += fmt::format("| {} | {} | {} | {} |\n", m.model, percent(m.sss.accuracy()), percent(m.nss.accuracy()),
                         percent(mean_of_subsets({m.sss, m.nss}).accuracy()));
  return table;
}

std::string angle_sweep_markdown(const SweepResult& sss, const SweepResult& nss) {
  return sweep_table(angle_headers(), sss, nss, &SweepResult::angle_accuracy);
}

std::string iou_sweep_markdown(const SweepResult& sss, const SweepResult& nss) {
  return sweep_table(iou_headers(), sss, nss, &SweepResult::iou_accuracy);
}

std::string angle_sweep_markdown(const std::vector<ModelResults>& models) {
  return models_sweep_table(angle_headers(), models, &SweepResult::angle_accuracy);
}

std::string iou_sweep_markdown(const std::vector<ModelResults>& models) {
  return models_sweep_table(iou_headers(), models, &SweepResult::iou_accuracy);
}

}  // namespace ragrasp
