#pragma once
// Each CLI verb lives in its own command_<verb>.cpp and adds itself to the app here.
#include <CLI/CLI.hpp>

namespace ragrasp::cli {

void add_info_command(CLI::App& app);
void add_detect_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_prepare_command(CLI::App& app);
void add_augment_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_report_command(CLI::App& app);
void add_explain_command(CLI::App& app);
void add_similarity_command(CLI::App& app);
void add_serve_command(CLI::App& app);

}  // namespace ragrasp::cli
