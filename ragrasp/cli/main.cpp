// ragrasp: one verb per job (info, detect, train, evaluate, ...). Every error ends here: it is printed in one
// line that names the file and the problem, and the exit code is 1 (2 for a command line CLI11 refuses).
#include <c10/util/Exception.h>

#include <iostream>
#include <opencv2/core.hpp>
#include <string>

#include "ragrasp/cli/commands.h"
#include "ragrasp/runtime/process.h"

int main(int argc, char** argv) {
  // Every verb spins its torch threads between operators but serve, which waits for requests.
  const bool service = argc > 1 && std::string(argv[1]) == "serve";
  ragrasp::ensure_openmp_policy(argv, service ? "PASSIVE" : "ACTIVE");
  ragrasp::keep_freed_memory();
  ragrasp::report_write_limits();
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
  ragrasp::cli::add_serve_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const c10::Error& e) {  // a check inside LibTorch: its message without the C++ stack
    std::cerr << "ragrasp: LibTorch: " << e.what_without_backtrace() << "\n";
    return 1;
  } catch (const cv::Exception& e) {
    std::cerr << "ragrasp: OpenCV: " << e.err << " (" << e.func << ")\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "ragrasp: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "ragrasp: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
