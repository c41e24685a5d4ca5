// ragrasp explain: where a layer of a trained model looks. Eigen-CAM heatmaps of the layer, overlaid on each
// image with the model's most confident grasp.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "datasets/grasp_drawing.h"
#include "ragrasp/analysis/eigen_cam.h"
#include "ragrasp/analysis/layer_probe.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/files.h"
#include "ragrasp/io/image_folder.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct ExplainArgs {
  std::string config, weights, image, folder, out;
  std::string layer = "head.detector.conv_input";
  bool list_layers = false;
  DeviceFlags runtime;
};

std::string shape_text(const std::vector<int64_t>& shape) {
  std::string text;
  for (int64_t d : shape) text += (text.empty() ? "" : " x ") + std::to_string(d);
  return text;
}

void run(const ExplainArgs& args) {
  const Config config = load_config(args.config);
  const torch::Device device = args.runtime.apply();
  if (args.list_layers) {
    LayerProbe probe(config, "", device);  // the layers do not depend on the weights
    std::cout << fmt::format("{} at {} px: the layers (C x H x W) that --layer takes\n", config.model.name,
                             input_size_name(config.model.input_size));
    for (const auto& [name, shape] : probe.layers()) std::cout << fmt::format("  {:<28} {}\n", name, shape_text(shape));
    return;
  }
  check_output_folder({"--out", args.out},
                      {{"config", args.config}, {"--weights", args.weights}, {"--folder", args.folder}});
  LayerProbe probe(config, args.weights, device);
  std::cout << fmt::format("weights: {} ({} tensors loaded) from {}\n", probe.weights().kind, probe.weights().loaded,
                           args.weights);
  const std::vector<std::string> images = args.image.empty() ? image_files(args.folder) : std::vector{args.image};
  fs::create_directories(args.out);
  // <stem>_eigencam.png, or <stem>_<extension>_eigencam.png where two images of the folder share a stem
  // (a.png and a.jpg), so that neither picture replaces the other.
  std::map<std::string, int> stems;
  for (const std::string& path : images) ++stems[fs::path(path).stem().string()];
  for (const std::string& path : images) {
    const cv::Mat image = read_image(path);
    const LayerActivation probed = probe.run(image, args.layer);
    cv::Mat picture = overlay_heatmap(image, eigen_cam(probed.activation));
    std::string grasp = "no grasp";
    if (!probed.detections.detections.empty()) {
      const Detection& best = probed.detections.detections.front();
      const Grasp g = to_image_space(best.grasp, probed.detections.letterbox);
      draw_grasp(picture, g);
      grasp =
          fmt::format("grasp {:.3f} at ({:.1f}, {:.1f}), {:.1f} deg", best.confidence, g.cx, g.cy, g.theta * 180 / kPi);
    }
    const std::string stem = fs::path(path).stem().string();
    const std::string name = stems[stem] > 1 ? stem + "_" + fs::path(path).extension().string().substr(1) : stem;
    const std::string png = (fs::path(args.out) / (name + "_eigencam.png")).string();
    write_image(png, picture);
    std::cout << fmt::format(
        "{}: {} [{}], {} -> {}\n", path, args.layer,
        shape_text(std::vector<int64_t>(probed.activation.sizes().begin(), probed.activation.sizes().end())), grasp,
        png);
  }
}

}  // namespace

void add_explain_command(CLI::App& app) {
  auto args = std::make_shared<ExplainArgs>();
  auto* cmd = app.add_subcommand("explain", "Eigen-CAM heatmaps of a layer with the most confident grasp, as PNG");
  cmd->add_option("config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "ragrasp checkpoint or the authors' .pth");
  auto* image = cmd->add_option("--image", args->image, "One image");
  auto* folder = cmd->add_option("--folder", args->folder, "Every image of a folder");
  image->excludes(folder);
  cmd->add_option("--out", args->out,
                  "Folder for the <image>_eigencam.png files (<image>_<extension>_eigencam.png where two share a "
                  "name)");
  cmd->add_option("--layer", args->layer, "The layer (see --list-layers)")->capture_default_str();
  cmd->add_flag("--list-layers", args->list_layers, "Print the layers and their shapes, then stop");
  args->runtime.add_to(cmd);
  cmd->callback([args] {
    if (!args->list_layers) {
      if (args->weights.empty()) throw CLI::ValidationError("--weights", "required (except with --list-layers)");
      if (args->image.empty() && args->folder.empty()) throw CLI::ValidationError("give --image or --folder");
      if (args->out.empty()) throw CLI::ValidationError("--out", "required (except with --list-layers)");
    }
    run(*args);
  });
}

}  // namespace ragrasp::cli
