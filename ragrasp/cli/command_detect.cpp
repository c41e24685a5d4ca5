// ragrasp detect: the most confident grasps of an image, drawn onto a PNG and written as JSON.
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "datasets/grasp_drawing.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/predictor.h"

namespace ragrasp::cli {

namespace {

struct DetectArgs {
  std::string config, weights, image, out, json;
  int top_k = 0;
  double threshold = 0.5;
  bool original_coords = false;
  InferenceFlags flags;
};

void run(const DetectArgs& args) {
  const std::string png =
      args.out.empty() ? (std::filesystem::path(args.image).stem().string() + "_grasps.png") : args.out;
  check_output_files({{"--out", png}, {"--json", args.json}},
                     {{"--image", args.image}, {"--weights", args.weights}, {"--config", args.config}});
  Predictor predictor(load_config(args.config), args.weights, args.flags.options());
  std::cout << fmt::format("weights: {} ({} tensors loaded, {} ignored) from {}\n", predictor.weights().kind,
                           predictor.weights().loaded, predictor.weights().ignored.size(), args.weights);
  std::cout << "inference: " << predictor.engine().description() << "\n";
  cv::Mat image = read_image(args.image);
  const auto result = predictor.detect(image, args.top_k, args.threshold);

  nlohmann::ordered_json detections = nlohmann::ordered_json::array();
  std::vector<Grasp> on_image;
  for (const auto& d : result.detections) {
    const Grasp in_image = to_image_space(d.grasp, result.letterbox);
    on_image.push_back(in_image);
    const Grasp& g = args.original_coords ? in_image : d.grasp;
    detections.push_back({{"confidence", d.confidence},
                          {"cx", g.cx},
                          {"cy", g.cy},
                          {"w", g.w},
                          {"h", g.h},
                          {"theta", g.theta * 180.0 / kPi}});
  }
  std::cout << fmt::format(
      "{}: {} grasps ({}){}\n", args.image, result.detections.size(),
      args.top_k > 0 ? fmt::format("top {}", args.top_k) : fmt::format("confidence >= {}", args.threshold),
      result.outside_image > 0 ? fmt::format("; {} more left out, centred outside the image", result.outside_image)
                               : "");
  for (size_t i = 0; i < result.detections.size() && i < 5; ++i) {
    const auto& d = result.detections[i];
    std::cout << fmt::format("  {:.3f}  cx {:7.2f}  cy {:7.2f}  w {:6.2f}  h {:6.2f}  theta {:6.2f} deg\n",
                             d.confidence, d.grasp.cx, d.grasp.cy, d.grasp.w, d.grasp.h, d.grasp.theta * 180.0 / kPi);
  }
  if (!args.json.empty()) {
    const nlohmann::ordered_json out = {
        {"image", args.image}, {"detections", detections}, {"outside_image", result.outside_image}};
    write_file_atomically(args.json, out.dump(1) + "\n");
  }
  draw_grasps(image, on_image);
  write_image(png, image);
  std::cout << "drawn: " << png << "\n";
}

}  // namespace

void add_detect_command(CLI::App& app) {
  auto args = std::make_shared<DetectArgs>();
  auto* cmd = app.add_subcommand("detect", "Detect grasps in an image with a trained model");
  cmd->add_option("--config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "ragrasp checkpoint or the authors' .pth")->required();
  cmd->add_option("--image", args->image, "Image of any size")->required();
  cmd->add_option("--top-k", args->top_k, "The N most confident grasps, N >= 1 (overrides --threshold)")
      ->check(at_least(1));
  cmd->add_option("--threshold", args->threshold, "Every grasp at least this confident, from 0 to 1")
      ->check(in_range(0, 1))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "PNG with the grasps drawn (default: <image>_grasps.png)");
  cmd->add_option("--json", args->json, "Write the detections as JSON");
  cmd->add_flag("--original-coords", args->original_coords,
                "JSON coordinates in the image's own pixels instead of model-input pixels");
  args->flags.add_to(cmd);
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
