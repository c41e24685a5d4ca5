// ragrasp export CONFIG --weights W --out FILE.pt [--decode | --nms] [--precision int8]: a TorchScript archive of
// the model in eval mode, frozen (BatchNorm folded), loadable by torch::jit::load and torch.jit.load without
// ragrasp, checked against the eager model (and with --nms against the library's NMS) before it is reported
// done. An int8 archive (ragrasp/deploy/int8_quantization.h) is calibrated first; its difference from the
// eager model is reported, not held to fp32's tolerance.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/deploy/torchscript_nms.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/flip_average.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/device.h"

namespace ragrasp::cli {

namespace {

constexpr double kTolerance = 1e-4;

struct ExportArgs {
  std::string config, weights, out;
  bool decode = false;
  bool nms = false;
  GraspFlags grasps;
  bool no_freeze = false;
  bool no_check = false;
  std::string precision = "fp32";
  std::string calibrate;
  std::optional<bool> flip_average;
};

// The archive, loaded back as a user would, against the eager model on two random images. An archive with NMS
// is checked in two steps: its network against the eager decoded boxes, then its selection against the
// library's on the archive's own boxes (on the eager boxes, confidences a rounding apart could swap ranks).
double check_against_eager(const Config& config, const ArchiveInfo& info, const std::string& weights,
                           const std::string& archive) {
  models::GraspNet net = build_model(config.model);
  load_weights(net, weights, config.model.name);
  net->eval();
  const AnchorConfig anchors = anchors_of_weights(config.model, weights);
  torch::manual_seed(7);
  const auto images = torch::rand({2, 3, info.input_size.height, info.input_size.width});
  torch::jit::Module loaded = load_archive(archive);
  loaded.eval();
  torch::InferenceMode guard;
  torch::Tensor want = info.flip_average ? flip_averaged_raw([&](const torch::Tensor& x) { return net->forward(x); },
                                                             images, anchors.anchors)
                                         : net->forward(images);
  if (info.decoded) want = decode(want, anchors);
  const torch::Tensor got = (info.selection ? loaded.attr("net").toModule() : loaded).forward({images}).toTensor();
  if (!got.sizes().equals(want.sizes()))
    throw std::runtime_error(fmt::format("{}: the archive returns {}, the eager model {}", archive,
                                         c10::str(got.sizes()), c10::str(want.sizes())));
  if (!info.decoded) return (got - want).abs().max().item<double>();
  const double boxes = max_relative_difference(got, want);
  if (!info.selection) return boxes;
  const torch::Tensor selected = loaded.run_method("select", got).toTensor();
  return std::max(boxes, max_relative_difference(selected, select_grasps(got, *info.selection)));
}

void run(const ExportArgs& args) {
  check_output_files({{"--out", args.out}}, {{"--weights", args.weights}, {"config", args.config}});
  const Config config = load_config(args.config);
  configure_torch_threads();
  ExportOptions options;
  options.decode = args.decode;
  options.freeze = !args.no_freeze;
  options.flip_average = args.flip_average.value_or(config.model.flip_average);
  if (args.nms) options.selection = args.grasps.options().nms;
  options.precision = parse_choice<Precision>(args.precision, "--precision");
  const bool int8 = options.precision == Precision::kInt8;
  if (int8 && args.no_freeze) throw std::invalid_argument("--no-freeze: an int8 archive is always frozen");
  if (int8) options.calibration = calibration_for(args.weights, args.calibrate);
  bool calibration_kept = false;
  const ArchiveInfo info = export_archive(config, args.weights, args.out, options, &calibration_kept);
  if (int8)
    std::cout << fmt::format("int8: calibrated on {} ({})\n", options.calibration.source,
                             calibration_kept ? "kept in " + options.calibration.cache : "calibrated now");
  std::cout << fmt::format("export: {} ({}{}{}) -> {} ({:.1f} MB): forward(images [N, 3, {}, {}]) returns {}\n",
                           info.model, info.frozen ? "frozen, BatchNorm folded" : "weights as attributes",
                           int8 ? ", int8" : "", info.flip_average ? ", each image averaged with its three flips" : "",
                           args.out, static_cast<double>(std::filesystem::file_size(args.out)) / 1e6,
                           info.input_size.height, info.input_size.width,
                           info.selection ? fmt::format("[N, {}, 6] grasps after NMS (confidence, cx, cy, w, h, "
                                                        "theta_deg), rows of zeros after the last",
                                                        info.selection->max_grasps)
                           : info.decoded ? "[N, Hg*Wg*k, 6] boxes (confidence, cx, cy, w, h, theta_deg)"
                                          : "the raw head output [N, 6k, Hg, Wg]");
  if (args.no_check) return;
  const double diff = check_against_eager(config, info, args.weights, args.out);
  if (int8) {
    std::cout << fmt::format(
        "check: the loaded int8 archive against the eager fp32 model on 2 random images: max {} difference {:.3f} "
        "(`ragrasp evaluate --precision int8` measures what it costs in accuracy)\n",
        info.decoded ? "relative" : "absolute", diff);
    return;
  }
  std::cout << fmt::format(
      "check: the loaded archive against the eager model on 2 random images: max {} difference {:.2e}\n",
      info.decoded ? "relative" : "absolute", diff);
  if (!(diff <= kTolerance))
    throw std::runtime_error(
        fmt::format("{}: differs from the eager model by {:.2e} (more than {:.0e})", args.out, diff, kTolerance));
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd =
      app.add_subcommand("export", "Write a TorchScript archive of a model (torch::jit::load / torch.jit.load)");
  cmd->add_option("config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "ragrasp checkpoint or the authors' .pth")->required();
  cmd->add_option("--out", args->out, "The archive to write (.pt)")->required();
  cmd->add_flag("--decode", args->decode,
                "forward returns decoded boxes [N, Hg*Wg*k, 6] (confidence, cx, cy, w, h, theta_deg)");
  cmd->add_flag("--nms", args->nms,
                "forward returns each image's grasps after --min-confidence and rotated NMS, [N, --max-grasps, 6] "
                "(decodes, with or without --decode)");
  args->grasps.add_to(cmd, /*with_no_nms=*/false);
  cmd->add_flag("--no-freeze", args->no_freeze,
                "Keep the weights as attributes under the eager names (BatchNorm unfolded)");
  cmd->add_option("--precision", args->precision, "fp32, or int8 (quantised after calibration)")
      ->check(CLI::IsMember({"fp32", "int8"}))
      ->capture_default_str();
  cmd->add_option("--calibrate", args->calibrate, kCalibrateHelp);
  add_flip_average_flags(cmd, args->flip_average);
  cmd->add_flag("--no-check", args->no_check, "Skip loading the archive back and comparing it with the eager model");
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
