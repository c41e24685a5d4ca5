#include "ragrasp/io/run_record.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "ragrasp/core/files.h"

namespace ragrasp {

namespace fs = std::filesystem;

void write_run_record(const std::string& run_dir, const RunRecord& r) {
  nlohmann::ordered_json json = {{"data", fs::absolute(r.data).lexically_normal().string()},
                                 {"train_limit", r.train_limit},
                                 {"test_limit", r.test_limit},
                                 {"augment", r.augment}};
  if (!r.precision_fallback.empty()) json["precision_fallback"] = r.precision_fallback;
  write_file_atomically((fs::path(run_dir) / "run.json").string(), json.dump(1) + "\n");
}

RunRecord read_run_record(const std::string& run_dir) {
  const std::string path = (fs::path(run_dir) / "run.json").string();
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: cannot open (not a run folder?)", path));
  try {
    const auto json = nlohmann::json::parse(read_text_file(path));
    return RunRecord{json.at("data").get<std::string>(), json.at("train_limit").get<std::size_t>(),
                     json.at("test_limit").get<std::size_t>(), json.at("augment").get<bool>(),
                     json.value("precision_fallback", "")};
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a complete run record: {}", path, e.what()));
  }
}

}  // namespace ragrasp
