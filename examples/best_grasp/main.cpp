// best_grasp ARCHIVE IMAGE [OUT.png]: the most confident grasp of an image, from a TorchScript archive written
// by `ragrasp export CONFIG --weights W --out ARCHIVE --decode`. Needs LibTorch and OpenCV, nothing of ragrasp:
// the archive's forward decodes the boxes itself, and its extra file ragrasp.json gives the input size.
//
// The image goes in as the model was trained (docs/method.md §2): padded with black at the bottom (or right) to the
// input's shape, resized to the input size W x H with area interpolation, RGB, float in [0, 1], NCHW. The box
// comes back in model-input pixels and is scaled back to the image's own by 1 / s, s = min(W / width, H / height).
#include <torch/cuda.h>
#include <torch/script.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

// The value after "key": in the archive's small JSON file (written by ragrasp, so always present).
std::string json_value(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\"");
  if (at == std::string::npos) return "";
  std::size_t begin = json.find(':', at);
  if (begin == std::string::npos) return "";
  begin = json.find_first_not_of(" \t\n", begin + 1);
  if (begin == std::string::npos) return "";
  if (json[begin] == '"') {  // a string: without its quotes
    const std::size_t close = json.find('"', begin + 1);
    return json.substr(begin + 1, close - begin - 1);
  }
  if (json[begin] == '[') {  // a list: with its brackets
    const std::size_t close = json.find(']', begin);
    return close == std::string::npos ? "" : json.substr(begin, close - begin + 1);
  }
  const std::size_t end = json.find_first_of(",}\n", begin);
  return json.substr(begin, end - begin);
}

// The model's input size, as ragrasp.json writes it: one number for a square, else [width, height]. False when
// it is neither.
bool parse_input_size(const std::string& value, int& width, int& height) {
  if (value.empty()) return false;
  if (value.front() != '[') {
    width = height = std::atoi(value.c_str());
    return width > 0;
  }
  return std::sscanf(value.c_str(), "[ %d , %d ]", &width, &height) == 2 && width > 0 && height > 0;
}

void draw_grasp(cv::Mat& image, float cx, float cy, float w, float h, float theta_deg) {
  const double t = theta_deg * CV_PI / 180.0;
  const cv::Point2d c(cx, cy), along(std::cos(t) * w / 2, std::sin(t) * w / 2),
      across(-std::sin(t) * h / 2, std::cos(t) * h / 2);
  const cv::Point2d p1 = c + along + across, p2 = c + along - across, p3 = c - along - across, p4 = c - along + across;
  const cv::Scalar jaw(0, 0, 255), opening(255, 128, 0);  // BGR: red fingers, blue opening
  cv::line(image, p1, p2, jaw, 2, cv::LINE_AA);
  cv::line(image, p3, p4, jaw, 2, cv::LINE_AA);
  cv::line(image, p2, p3, opening, 2, cv::LINE_AA);
  cv::line(image, p4, p1, opening, 2, cv::LINE_AA);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::fprintf(stderr,
                 "usage: %s ARCHIVE.pt IMAGE [OUT.png]\n  ARCHIVE: ragrasp export CONFIG --weights W --out ARCHIVE.pt "
                 "--decode\n",
                 argv[0]);
    return 2;
  }
  const std::string archive = argv[1], image_path = argv[2];
  const std::string out_path = argc == 4 ? argv[3] : "best_grasp.png";
  const torch::Device device = torch::cuda::is_available() ? torch::kCUDA : torch::kCPU;

  torch::jit::ExtraFilesMap extra{{"ragrasp.json", ""}};
  torch::jit::Module model;
  try {
    model = torch::jit::load(archive, device, extra);
  } catch (const c10::Error& e) {
    std::fprintf(stderr, "%s: cannot load the archive: %s\n", archive.c_str(), e.what_without_backtrace());
    return 1;
  }
  const std::string& meta = extra["ragrasp.json"];
  int input_w = 0, input_h = 0;
  if (!parse_input_size(json_value(meta, "input_size"), input_w, input_h) || json_value(meta, "decoded") != "true") {
    std::fprintf(stderr, "%s: not an archive of decoded boxes (write it with ragrasp export ... --decode)\n",
                 archive.c_str());
    return 1;
  }
  model.eval();
  // oneDNN layouts and prepacked weights on the CPU; done after loading, since that form does not serialise.
  model = torch::jit::optimize_for_inference(model);

  const cv::Mat image = cv::imread(image_path, cv::IMREAD_COLOR);
  if (image.empty()) {
    std::fprintf(stderr, "%s: not a readable image\n", image_path.c_str());
    return 1;
  }
  // The axis whose ratio to the input's is the larger fills the input; the other is padded at its end to the
  // input's shape (rounded up to whole pixels where that shape is not a whole number of them).
  const bool wide = static_cast<long long>(image.cols) * input_h >= static_cast<long long>(image.rows) * input_w;
  const float scale = wide ? static_cast<float>(input_w) / image.cols : static_cast<float>(input_h) / image.rows;
  const int canvas_w =
      wide ? image.cols : static_cast<int>((static_cast<long long>(image.rows) * input_w + input_h - 1) / input_h);
  const int canvas_h =
      wide ? static_cast<int>((static_cast<long long>(image.cols) * input_h + input_w - 1) / input_w) : image.rows;
  cv::Mat canvas, input, rgb;
  cv::copyMakeBorder(image, canvas, 0, canvas_h - image.rows, 0, canvas_w - image.cols, cv::BORDER_CONSTANT,
                     cv::Scalar::all(0));
  if (canvas.cols != input_w || canvas.rows != input_h) {
    cv::resize(canvas, input, cv::Size(input_w, input_h), 0, 0, cv::INTER_AREA);
  } else {
    input = canvas;
  }
  cv::cvtColor(input, rgb, cv::COLOR_BGR2RGB);
  const torch::Tensor x = torch::from_blob(rgb.data, {1, input_h, input_w, 3}, torch::kUInt8)
                              .permute({0, 3, 1, 2})
                              .to(torch::kFloat)
                              .div(255.0)
                              .contiguous()
                              .to(device);

  torch::Tensor boxes;
  {
    torch::InferenceMode guard;
    boxes = model.forward({x}).toTensor().to(torch::kCPU);  // [1, Hg*Wg*k, 6]
  }
  // A grasp centred in the padding of the letterbox lies outside the image: it is no grasp of anything there.
  const torch::Tensor inside =
      boxes[0].select(1, 1).le(image.cols * scale).logical_and(boxes[0].select(1, 2).le(image.rows * scale));
  const torch::Tensor best = boxes[0][boxes[0].select(1, 0).masked_fill(inside.logical_not(), -1).argmax()];
  const auto b = best.accessor<float, 1>();
  // Model pixels -> image pixels.
  const float cx = b[1] / scale, cy = b[2] / scale, w = b[3] / scale, h = b[4] / scale, theta = b[5];
  std::printf("%s: %s\n", archive.c_str(), json_value(meta, "model").c_str());
  std::printf("best grasp: confidence %.4f  cx %.2f  cy %.2f  w %.2f  h %.2f  theta %.2f deg (image pixels)\n", b[0],
              cx, cy, w, h, theta);

  cv::Mat drawn = image.clone();
  draw_grasp(drawn, cx, cy, w, h, theta);
  if (!cv::imwrite(out_path, drawn)) {
    std::fprintf(stderr, "%s: cannot write\n", out_path.c_str());
    return 1;
  }
  std::printf("drawn: %s\n", out_path.c_str());
  return 0;
}
