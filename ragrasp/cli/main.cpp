// ragrasp: one verb per job (info, detect, train, evaluate, ...).
#include <iostream>

#include "ragrasp/cli/commands.h"
#include "ragrasp/runtime/process.h"

int main(int argc, char** argv) {
  ragrasp::ensure_openmp_policy(argc, argv);
  ragrasp::keep_freed_memory();
  CLI::App app{"ragrasp: rotation-anchor grasp detection (RA-GraspNet) on LibTorch"};
  app.require_subcommand(1);
  ragrasp::cli::add_info_command(app);
  ragrasp::cli::add_detect_command(app);
  ragrasp::cli::add_synth_command(app);
  ragrasp::cli::add_prepare_command(app);
  ragrasp::cli::add_augment_command(app);
  ragrasp::cli::add_evaluate_command(app);
  ragrasp::cli::add_train_command(app);
  ragrasp::cli::add_export_command(app);
  ragrasp::cli::add_bench_command(app);
  ragrasp::cli::add_report_command(app);
  ragrasp::cli::add_explain_command(app);
  ragrasp::cli::add_similarity_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "ragrasp: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
