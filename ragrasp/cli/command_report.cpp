// ragrasp report sweep | models: a sweep of trained models in the layout of the paper's Tables 3 to 7, and
// the model zoo's sizes and speeds in the layout of its Table 2.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>

#include "ragrasp/analysis/model_info.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/text.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/report/model_table.h"
#include "ragrasp/report/paper_results.h"
#include "ragrasp/report/sweep_report.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct ReportArgs {
  std::string sweep_dir;
  std::vector<std::string> sensitivity;
  std::string bench, out, config_dir = "configs";
};

void run_sweep(const ReportArgs& args) {
  const auto models = write_sweep_report(args.sweep_dir, args.sensitivity);
  for (const SweepModel& m : models) {
    if (m.results)
      std::cout << fmt::format("  {:<12} done     {:.1f} % mean\n", m.line.model,
                               100 * mean_of_subsets({m.results->sss, m.results->nss}).accuracy());
    else if (m.status == SweepStatus::kFailed)
      std::cout << fmt::format("  {:<12} failed   {}\n", m.line.model, m.failure);
    else
      std::cout << fmt::format("  {:<12} pending\n", m.line.model);
  }
  const fs::path dir(args.sweep_dir);
  std::cout << "written: " << (dir / "report.md").string() << ", " << (dir / "accuracy_vs_anchors.png").string()
            << "\n";
}

void run_models(const ReportArgs& args) {
  if (!fs::is_directory(args.config_dir))
    throw std::runtime_error(fmt::format("{}: no such config folder (use --config-dir)", args.config_dir));
  if (!args.bench.empty() && !fs::is_directory(args.bench))
    throw std::runtime_error(fmt::format("{}: no such bench folder", args.bench));
  // Every file the table reads: --out may not be one of them.
  std::vector<NamedPath> inputs{{"--bench", args.bench}, {"--config-dir", args.config_dir}};
  for (const std::string& dir : {args.config_dir, args.bench})
    if (!dir.empty())
      for (const auto& entry : fs::directory_iterator(dir))
        if (entry.is_regular_file())
          inputs.push_back(
              {fmt::format("in {} {}", dir == args.bench ? "--bench" : "--config-dir", dir), entry.path().string()});
  check_output_files({{"--out", args.out}}, inputs);
  std::vector<Config> configs;
  for (const auto& entry : fs::directory_iterator(args.config_dir))
    if (entry.path().extension() == ".yaml") configs.push_back(load_config(entry.path().string()));
  std::sort(configs.begin(), configs.end(), [](const Config& a, const Config& b) {
    return std::pair(paper_order(a.model.architecture), a.model.anchors) <
           std::pair(paper_order(b.model.architecture), b.model.anchors);
  });
  std::vector<ModelTableRow> rows;
  for (const Config& config : configs) {
    auto net = build_model(config.model);
    const ModelInfo info = describe_model(config.model, net);
    ModelTableRow row{info.model, info.parameters, info.macs.counted(), info.input_size, std::nullopt};
    const fs::path bench = fs::path(args.bench) / (sanitise_model_name(config.model.name) + ".json");
    if (!args.bench.empty() && fs::exists(bench)) row.bench = read_bench_best(bench.string(), config.model.name);
    rows.push_back(row);
  }
  const std::string md = "# Model sizes and speed (the paper's Table 2)\n\n" + model_table_markdown(rows);
  std::cout << md;
  if (!args.out.empty()) {
    write_file_atomically(args.out, md);
    std::cout << "written: " << args.out << "\n";
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "Reports in the paper's layout: a sweep's accuracies, the zoo's sizes");
  cmd->require_subcommand(1);

  auto* sweep = cmd->add_subcommand(
      "sweep", "SWEEP_DIR/models.tsv -> report.md (Table 3, Tables 4-7) and accuracy_vs_anchors.png");
  sweep->add_option("sweep_dir", args->sweep_dir, "Folder holding models.tsv")->required();
  // One name per --sensitivity, so that a name never swallows SWEEP_DIR.
  sweep->add_option("--sensitivity", args->sensitivity, "A model to give the threshold sweeps of (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sweep->callback([args] { run_sweep(*args); });

  auto* models = cmd->add_subcommand("models", "Table 2: parameters, GMACs and measured speed of every config");
  models->add_option("--bench", args->bench, "Folder of `ragrasp bench --json` files, <sanitised model name>.json");
  models->add_option("--out", args->out, "Write the Markdown to this file too");
  models->add_option("--config-dir", args->config_dir, "Folder of model configs")->capture_default_str();
  models->callback([args] { run_models(*args); });
}

}  // namespace ragrasp::cli
