// ragrasp info CONFIG | --all: parameters, MACs, grid and anchors of a model.
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ragrasp/analysis/model_info.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct InfoArgs {
  std::string config;
  bool all = false;
  std::string config_dir = "configs";
  std::string json;
};

ModelInfo info_for(const std::string& path) {
  const Config config = load_config(path);
  auto net = build_model(config.model);
  return describe_model(config.model, net);
}

nlohmann::json to_json(const ModelInfo& i) {
  return {{"model", i.model},
          {"parameters", i.parameters},
          {"parameters_used", i.parameters_used},
          {"macs", i.macs.counted()},
          {"attention_macs", i.macs.attention},
          {"input", i.input_size},
          {"grid", {i.grid.width, i.grid.height}},
          {"anchors", i.anchors}};
}

void print_table(const std::vector<ModelInfo>& infos) {
  std::cout << fmt::format("| {:<10} | {:>12} | {:>12} | {:>10} | {:>14} | {:>7} | {:>7} |\n", "model", "parameters",
                           "used", "GMACs", "attention GMACs", "grid", "anchors");
  std::cout << "|------------|--------------|--------------|------------|-----------------|---------|---------|\n";
  for (const auto& i : infos)
    std::cout << fmt::format("| {:<10} | {:>12} | {:>12} | {:>10.3f} | {:>15.3f} | {:>7} | {:>7} |\n", i.model,
                             i.parameters, i.parameters_used, i.macs.counted() / 1e9, i.macs.attention / 1e9,
                             to_string(i.grid), i.anchors);
}

void run(const InfoArgs& args) {
  std::vector<std::string> paths;
  if (args.all) {
    if (!fs::is_directory(args.config_dir))
      throw std::runtime_error(fmt::format("{}: no such config folder (use --config-dir)", args.config_dir));
    for (const auto& entry : fs::directory_iterator(args.config_dir))
      if (entry.path().extension() == ".yaml") paths.push_back(entry.path().string());
    std::sort(paths.begin(), paths.end());
  } else {
    paths.push_back(args.config);
  }
  std::vector<NamedPath> inputs;
  for (const std::string& p : paths) inputs.push_back({args.all ? "of --all (" + p + ")" : "config", p});
  check_output_files({{"--json", args.json}}, inputs);
  std::vector<ModelInfo> infos;
  for (const auto& p : paths) infos.push_back(info_for(p));
  // Architecture by architecture, anchor counts in numeric order (RAGT-3/3 before RAGT-3/15).
  std::sort(infos.begin(), infos.end(), [](const ModelInfo& a, const ModelInfo& b) {
    auto family = [](const std::string& n) { return n.substr(0, n.find_last_not_of("0123456789") + 1); };
    return std::make_pair(family(a.model), a.anchors) < std::make_pair(family(b.model), b.anchors);
  });
  print_table(infos);
  if (!args.json.empty()) {
    nlohmann::json out;
    if (args.all) {
      out = nlohmann::json::array();
      for (const auto& i : infos) out.push_back(to_json(i));
    } else {
      out = to_json(infos.front());
    }
    write_file_atomically(args.json, out.dump(1) + "\n");
  }
}

}  // namespace

void add_info_command(CLI::App& app) {
  auto args = std::make_shared<InfoArgs>();
  auto* cmd = app.add_subcommand("info", "Parameters, MACs, output grid and anchors of a model");
  cmd->add_option("config", args->config, "Model config (YAML)");
  cmd->add_flag("--all", args->all, "Every config in --config-dir, as one table");
  cmd->add_option("--config-dir", args->config_dir, "Folder of model configs for --all")->capture_default_str();
  cmd->add_option("--json", args->json, "Write the figures as JSON");
  cmd->callback([cmd, args] {
    if (args->all == !args->config.empty()) throw CLI::ValidationError("give a CONFIG or --all");
    run(*args);
  });
}

}  // namespace ragrasp::cli
