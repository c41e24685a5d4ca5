// ragrasp detect: the grasps of an image after rotated NMS, in its own pixels, drawn onto a PNG and written as
// JSON; with a depth image and a camera, each grasp's pose in metres.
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
#include "ragrasp/core/grasp_pose.h"
#include "ragrasp/deploy/grasp_json.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/io/image_folder.h"

namespace ragrasp::cli {

namespace {

struct DetectArgs {
  std::string config, weights, image, depth, camera, out, json;
  GraspFlags grasps;
  InferenceFlags flags;
};

void print_grasps(const nlohmann::ordered_json& detections) {
  for (size_t i = 0; i < detections.size() && i < 10; ++i) {
    const auto& d = detections[i];
    std::string line = fmt::format("  {:.3f}  cx {:7.2f}  cy {:7.2f}  w {:6.2f}  h {:6.2f}  theta {:6.2f} deg",
                                   d["confidence"].get<double>(), d["cx"].get<double>(), d["cy"].get<double>(),
                                   d["w"].get<double>(), d["h"].get<double>(), d["theta"].get<double>());
    if (d.contains("pose")) {
      const auto& p = d["pose"];
      if (!p["depth_valid"].get<bool>()) {
        line += "  | no valid depth";
      } else {
        const auto& c = p.contains("centre_robot_m") ? p["centre_robot_m"] : p["centre_camera_m"];
        line += fmt::format("  | {} ({:.3f}, {:.3f}, {:.3f}) m, opening {:.1f} mm{}",
                            p.contains("centre_robot_m") ? "robot" : "camera", c[0].get<double>(), c[1].get<double>(),
                            c[2].get<double>(), 1000 * p["opening_m"].get<double>(),
                            p["too_wide"].get<bool>() ? " TOO WIDE for the gripper" : "");
      }
    }
    std::cout << line << "\n";
  }
}

void run(const DetectArgs& args) {
  const std::string png =
      args.out.empty() ? (std::filesystem::path(args.image).stem().string() + "_grasps.png") : args.out;
  check_output_files({{"--out", png}, {"--json", args.json}}, {{"--image", args.image},
                                                               {"--weights", args.weights},
                                                               {"--config", args.config},
                                                               {"--depth", args.depth},
                                                               {"--camera", args.camera}});
  if (!has_image_extension(png))
    throw std::invalid_argument(fmt::format("--out {}: not an image file name (.png, .jpg, .jpeg or .bmp)", png));
  if (args.depth.empty() != args.camera.empty())
    throw std::invalid_argument("--depth and --camera go together: a pose needs both");
  const Camera camera = args.camera.empty() ? Camera{} : load_camera(args.camera);
  cv::Mat image = read_image(args.image);
  const cv::Mat depth = args.depth.empty() ? cv::Mat() : read_image(args.depth, cv::IMREAD_UNCHANGED);
  if (!depth.empty()) check_depth_matches(depth, image.size(), args.depth);

  const Config config = load_config(args.config);
  Predictor predictor(config, args.weights, args.flags.options(args.weights, true, config.model));
  std::cout << fmt::format("weights: {} ({} tensors loaded, {} ignored) from {}\n", predictor.weights().kind,
                           predictor.weights().loaded, predictor.weights().ignored.size(), args.weights);
  std::cout << "inference: " << predictor.engine().description() << "\n";
  const DetectOptions options = args.grasps.options();
  const ImageDetections result = predictor.detect(image, options);
  nlohmann::ordered_json json = {{"image", args.image}, {"model", predictor.model_config().name}};
  json.update(grasps_json(result, image.size(), options, depth, depth.empty() ? nullptr : &camera));

  std::cout << fmt::format(
      "{}: {} grasps (at least {} confident, {}){}\n", args.image, result.detections.size(), options.nms.min_confidence,
      options.suppress ? fmt::format("rotated NMS at IoU {} and {} deg", options.nms.iou, options.nms.angle_deg)
                       : std::string("no NMS"),
      result.outside_image > 0 ? fmt::format("; {} candidates centred outside the image left out", result.outside_image)
                               : "");
  print_grasps(json["detections"]);
  if (!args.json.empty()) write_file_atomically(args.json, json.dump(1) + "\n");
  std::vector<Grasp> drawn;
  for (const Detection& d : result.detections) drawn.push_back(d.grasp);
  draw_grasps(image, drawn);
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
  cmd->add_option("--depth", args->depth, "Depth image of the same size (16-bit PNG; units in --camera)");
  cmd->add_option("--camera", args->camera, "camera.yaml: fx, fy, cx, cy, depth_scale[, camera_to_robot, max_opening]");
  cmd->add_option("--out", args->out,
                  "Image with the grasps drawn (default: <image's name>_grasps.png in the current folder)");
  cmd->add_option("--json", args->json, "Write the grasps (and poses) as JSON, in the image's pixels");
  args->grasps.add_to(cmd);
  args->flags.add_to(cmd);
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
