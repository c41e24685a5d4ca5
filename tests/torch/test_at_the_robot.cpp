// At the robot: rotated NMS in TorchScript equal to the library's, an archive that returns grasps, detect's
// grasps in the image's pixels with metric poses, the multi-object evaluation, and the grasp service through
// real HTTP requests on loopback. Random weights at 160 px keep it quick; what is checked holds for any weights.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_runner.h"
#include "datasets/letterbox.h"
#include "datasets/synth_scenes.h"
#include "error_message.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/rotated_iou.h"
#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/grasp_json.h"
#include "ragrasp/deploy/grasp_server.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/deploy/torchscript_nms.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/ram/registry.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::kConfigs;
using test::read_json_file;
using test::run_ragrasp;

const std::string kData = test::kTestData;
constexpr int kSize = 160;

std::string temp(const std::string& name) { return test::temp_path("robot", name); }

// Untrained nets in eval mode: LibTorch's initialisation keeps their outputs at a trained net's scale, where
// the paper configs' (kaiming-normal, gain sqrt 2) lets them grow through BatchNorms that do not normalise yet.
Config small_config() {
  Config c = load_config(kConfigs + "/ragt-3-3.yaml");
  c.model.input_size = square_input(kSize);
  c.model.init = Initialisation::kPytorch;
  return c;
}

std::string small_config_file() {
  const std::string path = temp("ragt-3-3_160.yaml");
  std::ofstream(path) << "base: " << fs::absolute(kConfigs + "/ragt-3-3.yaml").string()
                      << "\nmodel:\n  input_size: " << kSize << "\n  init: pytorch\n";
  return path;
}

// Random weights (and BatchNorm statistics) saved as a ragrasp checkpoint, once per process.
const std::string& random_checkpoint() {
  static const std::string path = [] {
    const Config config = small_config();
    torch::manual_seed(3);
    models::GraspNet net = build_model(config.model);
    randomize_batchnorms(*net, 103);
    const std::string p = temp("random.ckpt");
    save_checkpoint(p, net, nullptr, checkpoint_meta_of(config));
    return p;
  }();
  return path;
}

// One synthetic NBMOD tree (two single-object and three multi-object scenes, with depth and camera.yaml).
const std::string& synthetic_root() {
  static const std::string root = [] {
    const std::string r = test::fresh_temp_dir("robot", "synth");
    SynthOptions o;
    o.seed = 11;
    o.sss = 2;
    o.mos = 3;
    generate_synthetic_nbmod(r, o);
    return r;
  }();
  return root;
}

std::string read_bytes(const std::string& path) { return read_text_file(path); }

// A module whose forward returns its input: the selection alone, on boxes made by hand.
torch::jit::Module selection_only(const NmsOptions& options) {
  torch::jit::Module identity("__torch__.ragrasp.Identity");
  identity.register_attribute("training", c10::BoolType::get(), false);
  identity.define("def forward(self, x: Tensor) -> Tensor:\n    return x\n");
  return with_grasp_selection(identity, options);
}

torch::Tensor boxes_of(const std::vector<std::array<float, 6>>& rows) {
  torch::Tensor t = torch::zeros({1, static_cast<int64_t>(rows.size()), 6});
  for (size_t i = 0; i < rows.size(); ++i)
    for (int f = 0; f < 6; ++f) t[0][static_cast<int64_t>(i)][f] = rows[i][f];
  return t;
}

TEST(GraspSelection, TorchScriptKeepsWhatTheLibraryKeepsOnKnownCases) {
  NmsOptions o;
  o.iou = 0.3;
  o.angle_deg = 30;
  o.min_confidence = 0.3;
  o.max_grasps = 6;
  // confidence, cx, cy, w, h, theta_deg
  const torch::Tensor boxes = boxes_of({{0.9f, 100, 100, 60, 20, 10},   // kept
                                        {0.8f, 104, 101, 60, 20, 12},   // a near copy: suppressed
                                        {0.7f, 100, 100, 60, 20, 100},  // the same spot at 90 degrees: kept
                                        {0.6f, 100, 100, 60, 20, 190},  // turned by 180: the same grasp, suppressed
                                        {0.9f, 100, 100, 60, 20, 10},   // identical to the first, later: suppressed
                                        {0.5f, 300, 80, 40, 15, 45},    // elsewhere: kept
                                        {0.2f, 500, 300, 40, 15, 0}});  // below min_confidence
  const torch::Tensor want = select_grasps(boxes, o);
  torch::jit::Module m = selection_only(o);
  const torch::Tensor got = m.run_method("select", boxes).toTensor();
  ASSERT_EQ(got.sizes(), (std::vector<int64_t>{1, 6, 6}));
  EXPECT_LT(max_relative_difference(got, want), 1e-6);
  // Rows: the first box, the 90-degree one, the one elsewhere, then zeros.
  const std::vector<std::array<float, 2>> kept = {{0.9f, 10}, {0.7f, 100}, {0.5f, 45}};
  for (int r = 0; r < 3; ++r) {
    EXPECT_FLOAT_EQ(got[0][r][0].item<float>(), kept[r][0]) << "row " << r;
    EXPECT_NEAR(got[0][r][5].item<float>(), kept[r][1], 1e-4) << "row " << r;
  }
  EXPECT_EQ(got.narrow(1, 3, 3).abs().sum().item<float>(), 0.0f);
}

TEST(GraspSelection, TorchScriptEqualsTheLibraryOnCrowdedRandomBoxes) {
  torch::manual_seed(5);
  const int64_t n = 3, m = 400;
  torch::Tensor boxes = torch::empty({n, m, 6});
  boxes.select(2, 0).uniform_(0, 1);
  boxes.select(2, 1).uniform_(40, 140);
  boxes.select(2, 2).uniform_(40, 140);
  boxes.select(2, 3).uniform_(20, 90);
  boxes.select(2, 4).uniform_(8, 30);
  boxes.select(2, 5).uniform_(-20, 200);
  for (const double iou : {0.1, 0.3, 0.6}) {
    NmsOptions o;
    o.iou = iou;
    o.min_confidence = 0.2;
    o.max_grasps = 40;
    torch::jit::Module s = selection_only(o);
    const torch::Tensor got = s.run_method("select", boxes).toTensor(), want = select_grasps(boxes, o);
    EXPECT_LT(max_relative_difference(got, want), 1e-5) << "iou " << iou;
    EXPECT_GT((want.select(2, 0) > 0).sum().item<int64_t>(), n) << "more than one grasp an image survives";
  }
}

TEST(GraspSelection, ExportedArchiveReturnsTheLibrarysGraspsOnTestImages) {
  const std::string out = temp("nms.pt");
  const auto run = run_ragrasp("export " + small_config_file() + " --weights " + random_checkpoint() + " --out " + out +
                               " --decode --nms --max-grasps 8 --min-confidence 0.2 --nms-iou 0.25");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("[N, 8, 6] grasps after NMS"), std::string::npos) << run.output;
  ArchiveInfo info;
  torch::jit::Module loaded = load_archive(out, &info);
  ASSERT_TRUE(info.selection.has_value());
  EXPECT_EQ(info.selection->max_grasps, 8);
  EXPECT_DOUBLE_EQ(info.selection->iou, 0.25);
  // Two test images as the predictor feeds them: the example and a synthetic scene, letterboxed.
  std::vector<torch::Tensor> images;
  for (const std::string& path :
       {kData + "/example_sss_000009r_416.png", synthetic_root() + "/img/multi-object/000002r.png"})
    images.push_back(image_to_tensor(letterbox_image(read_image(path), square_input(kSize))));
  const torch::Tensor batch = torch::stack(images);
  torch::InferenceMode guard;
  const torch::Tensor got = loaded.forward({batch}).toTensor();
  const torch::Tensor boxes = loaded.attr("net").toModule().forward({batch}).toTensor();
  EXPECT_LT(max_relative_difference(got, select_grasps(boxes, *info.selection)), 1e-5);
  EXPECT_GT((got.select(2, 0) > 0).sum().item<int64_t>(), 2);
  fs::remove(out);
}

TEST(Detect, GraspsAreDistinctInsideTheImageAndInItsPixels) {
  InferenceOptions eager;
  eager.path = InferencePath::kEager;
  Predictor predictor(small_config(), random_checkpoint(), eager);
  const cv::Mat image = read_image(synthetic_root() + "/img/single-simple/000000r.png");
  DetectOptions o;
  o.nms.max_grasps = 10;
  o.nms.min_confidence = 0.0;
  o.nms.iou = 0.1;  // loose, so that random weights surely produce copies to suppress
  o.nms.angle_deg = 90;
  const ImageDetections with = predictor.detect(image, o);
  o.suppress = false;
  const ImageDetections without = predictor.detect(image, o);
  ASSERT_EQ(with.detections.size(), 10u);
  ASSERT_EQ(without.detections.size(), 10u);
  int copies = 0;
  for (const auto* set : {&with, &without})
    for (size_t i = 0; i < set->detections.size(); ++i) {
      const Grasp& a = set->detections[i].grasp;
      EXPECT_TRUE(a.cx >= 0 && a.cx <= image.cols && a.cy >= 0 && a.cy <= image.rows);
      if (i > 0) EXPECT_LE(set->detections[i].confidence, set->detections[i - 1].confidence);
      for (size_t j = i + 1; j < set->detections.size(); ++j) {
        const Grasp& b = set->detections[j].grasp;
        const bool copy = rotated_iou(a, b) >= o.nms.iou &&
                          angle_distance_deg(a.theta * 180 / kPi, b.theta * 180 / kPi) <= o.nms.angle_deg;
        if (set == &with)
          EXPECT_FALSE(copy) << "grasps " << i << " and " << j << " survived NMS together";
        else
          copies += copy;
      }
    }
  EXPECT_GT(copies, 0) << "without NMS the top 10 of neighbouring anchors overlap";
  // The best grasp is the same with and without NMS, and in image pixels: 640 / 160 = 4x the model's box of its
  // row, decoded here from the eager model on the letterboxed image.
  EXPECT_DOUBLE_EQ(with.detections[0].confidence, without.detections[0].confidence);
  EXPECT_DOUBLE_EQ(with.letterbox.scale, 0.25);
  const Config config = small_config();
  models::GraspNet net = build_model(config.model);
  load_checkpoint(random_checkpoint(), net, nullptr, config.model.name);
  net->eval();
  torch::Tensor boxes;
  {
    torch::NoGradGuard no_grad;
    const auto x = image_to_tensor(letterbox_image(image, config.model.input_size)).unsqueeze(0);
    boxes = decode(net->forward(x), anchor_config_of(config.model))[0];
  }
  // The most confident box centred inside the image's 160 x 120 of the letterboxed input.
  const auto inside = boxes.select(1, 1).le(image.cols * 0.25).logical_and(boxes.select(1, 2).le(image.rows * 0.25));
  const auto box = boxes[boxes.select(1, 0).masked_fill(inside.logical_not(), -1).argmax()];
  const Detection& best = with.detections[0];
  EXPECT_NEAR(best.confidence, box[0].item<double>(), 1e-4);
  EXPECT_NEAR(best.grasp.cx, 4 * box[1].item<double>(), 4e-3);
  EXPECT_NEAR(best.grasp.cy, 4 * box[2].item<double>(), 4e-3);
  EXPECT_NEAR(best.grasp.w, 4 * box[3].item<double>(), 4e-3);
  EXPECT_NEAR(best.grasp.h, 4 * box[4].item<double>(), 4e-3);
}

TEST(Detect, PosesFromDepthAndCameraThroughTheCli) {
  const std::string root = synthetic_root(), json = temp("pose.json");
  const std::string base = "detect --config " + small_config_file() + " --weights " + random_checkpoint() +
                           " --image " + root + "/img/single-simple/000000r.png --out " + temp("pose.png") +
                           " --min-confidence 0 --max-grasps 5";
  const auto run = run_ragrasp(base + " --depth " + root + "/depth/single-simple/000000d.png --camera " + root +
                               "/camera.yaml" + " --json " + json);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto got = read_json_file(json);
  EXPECT_EQ(got["image_size"], nlohmann::json::array({640, 480}));
  ASSERT_EQ(got["detections"].size(), 5u);
  const Camera camera = load_camera(root + "/camera.yaml");
  int with_depth = 0;
  for (const auto& d : got["detections"]) {
    const auto& pose = d["pose"];
    if (!pose["depth_valid"].get<bool>()) {
      EXPECT_FALSE(pose.contains("centre_camera_m"));
      continue;
    }
    ++with_depth;
    const double z = pose["centre_camera_m"][2].get<double>();
    EXPECT_GT(z, 0.5);  // the synthetic table is 680-820 mm away, the fruit on it nearer
    EXPECT_LT(z, 0.85);
    EXPECT_NEAR(pose["centre_camera_m"][0].get<double>(), (d["cx"].get<double>() - camera.cx) * z / camera.fx, 1e-9);
    EXPECT_NEAR(pose["opening_m"].get<double>(), d["w"].get<double>() * z / camera.fx, 1e-6);  // fx == fy here
  }
  EXPECT_GT(with_depth, 0);
  // A depth image of another size is refused by name.
  const std::string small_depth = temp("small_depth.png");
  write_image(small_depth, cv::Mat(100, 100, CV_16U, cv::Scalar(700)));
  const auto bad = run_ragrasp(base + " --depth " + small_depth + " --camera " + root + "/camera.yaml");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.output.find("small_depth.png: depth is 100 x 100, the image 640 x 480"), std::string::npos)
      << bad.output;
}

TEST(EvaluateMultiObject, ReportsEveryObjectOfTheScenesForTopOneToFive) {
  const std::string json = temp("mos.json"), md = temp("mos.md");
  const auto run = run_ragrasp("evaluate --checkpoint " + random_checkpoint() + " --multi-object " + synthetic_root() +
                               " --json " + json + " --markdown " + md);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto got = read_json_file(json);
  int fruits = 0;
  for (int i = 2; i < 5; ++i)
    fruits += static_cast<int>(render_scene(SynthSubset::MultiObject, i - 2, 11).fruits.size());
  EXPECT_EQ(got["scenes"], 3);
  EXPECT_EQ(got["scenes_with_object_ids"], 3);
  EXPECT_EQ(got["objects"], fruits);
  ASSERT_EQ(got["top_n"].size(), 5u);
  for (int n = 1; n <= 5; ++n) {
    const auto& row = got["top_n"][n - 1];
    EXPECT_EQ(row["top_n"], n);
    EXPECT_EQ(row["grasps_returned"], 3 * n);  // min-confidence 0: every scene yields n grasps
    if (n > 1) EXPECT_GE(row["objects_found"], got["top_n"][n - 2]["objects_found"]);
  }
  EXPECT_NE(read_text_file(md).find("| Top N | Objects found |"), std::string::npos);
}

// The service in this process, on a free loopback port, served from a thread.
struct RunningServer {
  Predictor predictor;
  GraspServer server;
  int port;
  std::thread thread;

  explicit RunningServer(ServerOptions o)
      : predictor(small_config(), random_checkpoint()),
        server(predictor, std::move(o)),
        port(server.bind()),
        thread([this] { server.serve(); }) {}
  ~RunningServer() {
    server.stop();
    thread.join();
  }
};

ServerOptions test_server_options() {
  ServerOptions o;
  o.port = 0;
  o.batch_size = 4;
  o.batch_wait_ms = 200;  // generous, so that concurrent requests surely meet in a batch
  o.max_body_bytes = 2 << 20;
  o.detect.nms.max_grasps = 5;
  o.detect.nms.min_confidence = 0;
  return o;
}

// httplib counts a request after its answer has gone out: wait (a little) for the last one to be counted.
ServerStats settled_stats(const GraspServer& server, long requests) {
  for (int i = 0; i < 200 && server.stats().requests < requests; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return server.stats();
}

std::string error_of(const httplib::Result& r) { return nlohmann::json::parse(r->body).at("error").get<std::string>(); }

// A depth image of another type is named by what it holds.
TEST(DepthImage, AnotherTypeIsNamedByWhatItHolds) {
  const cv::Size size(4, 3);
  EXPECT_NO_THROW(check_depth_matches(cv::Mat(size, CV_16U), size, "d.png"));
  EXPECT_NO_THROW(check_depth_matches(cv::Mat(size, CV_32F), size, "d.tiff"));
  for (const auto& [type, held] :
       {std::pair{CV_8U, "8-bit unsigned integers"}, std::pair{CV_16S, "16-bit signed integers"},
        std::pair{CV_32S, "32-bit signed integers"}, std::pair{CV_64F, "64-bit floats"}}) {
    const std::string error = test::runtime_error_of([&] { check_depth_matches(cv::Mat(size, type), size, "d"); });
    EXPECT_NE(
        error.find("d: a depth image holds 16-bit unsigned integers or 32-bit floats, this one " + std::string(held)),
        std::string::npos)
        << error;
  }
}

TEST(GraspServer, AnswersGoodRequestsAndRefusesBadOnesWithJsonErrors) {
  RunningServer s(test_server_options());
  httplib::Client client("127.0.0.1", s.port);
  const std::string png = read_bytes(synthetic_root() + "/img/single-simple/000000r.png");

  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  auto model = client.Get("/v1/model");
  ASSERT_TRUE(model);
  ASSERT_EQ(model->status, 200);
  const auto m = nlohmann::json::parse(model->body);
  EXPECT_EQ(m["model"], "RAGT-3/3");
  EXPECT_EQ(m["input_size"], kSize);
  EXPECT_EQ(m["anchors"], 3);
  EXPECT_EQ(m["precision"], "fp32");
  EXPECT_EQ(m["flip_average"], false);  // the paper config's one pass

  auto good = client.Post("/v1/grasps", png, "image/png");
  ASSERT_TRUE(good);
  ASSERT_EQ(good->status, 200) << good->body;
  const auto g = nlohmann::json::parse(good->body);
  EXPECT_EQ(g["image_size"], nlohmann::json::array({640, 480}));
  EXPECT_EQ(g["detections"].size(), 5u);

  auto corrupt = client.Post("/v1/grasps", png.substr(0, 300), "image/png");
  ASSERT_TRUE(corrupt);
  EXPECT_EQ(corrupt->status, 400);
  EXPECT_NE(error_of(corrupt).find("image: not a readable image"), std::string::npos) << corrupt->body;

  auto text = client.Post("/v1/grasps", "hello", "text/plain");
  ASSERT_TRUE(text);
  EXPECT_EQ(text->status, 415);
  EXPECT_NE(error_of(text).find("Content-Type 'text/plain'"), std::string::npos) << text->body;

  auto oversize = client.Post("/v1/grasps", std::string(3 << 20, 'x'), "image/png");
  ASSERT_TRUE(oversize);
  EXPECT_EQ(oversize->status, 413);
  EXPECT_NE(error_of(oversize).find("over the limit of 2097152 bytes"), std::string::npos) << oversize->body;

  // A PNG whose header announces 10000 x 10000 pixels (a compressed file of a few KB could hold them): refused
  // from its header, before it is decoded, under the default limit of 64 x 2^20 pixels.
  std::string huge = png;
  for (int i = 0; i < 4; ++i) huge[16 + i] = huge[20 + i] = static_cast<char>((10000u >> (24 - 8 * i)) & 0xFFu);
  auto too_many = client.Post("/v1/grasps", huge, "image/png");
  ASSERT_TRUE(too_many);
  EXPECT_EQ(too_many->status, 413);
  EXPECT_NE(error_of(too_many).find("image: 10000 x 10000 pixels, over the limit of 67108864"), std::string::npos)
      << too_many->body;

  auto missing = client.Get("/v2/nothing");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);

  // Depth: of another size refused, of the image's size with the scene's camera answered with poses.
  const std::string root = synthetic_root();
  std::vector<uchar> small;
  cv::imencode(".png", cv::Mat(10, 10, CV_16U, cv::Scalar(700)), small);
  httplib::MultipartFormDataItems wrong = {{"image", png, "in.png", "image/png"},
                                           {"depth", std::string(small.begin(), small.end()), "d.png", "image/png"},
                                           {"camera", read_text_file(root + "/camera.yaml"), "camera.yaml", ""}};
  auto wrong_depth = client.Post("/v1/grasps", wrong);
  ASSERT_TRUE(wrong_depth);
  EXPECT_EQ(wrong_depth->status, 400);
  EXPECT_NE(error_of(wrong_depth).find("depth: depth is 10 x 10, the image 640 x 480"), std::string::npos);
  httplib::MultipartFormDataItems right = {
      {"image", png, "in.png", "image/png"},
      {"depth", read_bytes(root + "/depth/single-simple/000000d.png"), "d.png", "image/png"},
      {"camera", read_text_file(root + "/camera.yaml"), "camera.yaml", ""}};
  auto posed = client.Post("/v1/grasps", right);
  ASSERT_TRUE(posed);
  ASSERT_EQ(posed->status, 200) << posed->body;
  const auto p = nlohmann::json::parse(posed->body);
  ASSERT_EQ(p["detections"].size(), 5u);
  EXPECT_TRUE(p["detections"][0].contains("pose"));
  // The same grasps as without depth.
  EXPECT_EQ(p["detections"][0]["cx"], g["detections"][0]["cx"]);

  // Still serving after every refusal.
  auto again = client.Post("/v1/grasps", png, "image/png");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  const ServerStats stats = settled_stats(s.server, 11);
  EXPECT_EQ(stats.requests, 11);
  EXPECT_EQ(stats.errors, 6);  // corrupt, text, oversize, too many pixels, 404 and the wrong depth
}

TEST(GraspServer, ConcurrentRequestsShareBatchesAndAllGetTheirOwnAnswer) {
  RunningServer s(test_server_options());
  const std::vector<std::string> images = {read_bytes(synthetic_root() + "/img/single-simple/000000r.png"),
                                           read_bytes(synthetic_root() + "/img/multi-object/000002r.png")};
  // Each image's answer alone first.
  std::vector<std::string> alone;
  {
    httplib::Client client("127.0.0.1", s.port);
    for (const auto& image : images) alone.push_back(client.Post("/v1/grasps", image, "image/png")->body);
  }
  constexpr int kClients = 8;
  std::vector<std::string> answers(kClients);
  std::vector<int> statuses(kClients, 0);
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c)
    clients.emplace_back([&, c] {
      httplib::Client client("127.0.0.1", s.port);
      if (auto r = client.Post("/v1/grasps", images[c % 2], "image/png")) {
        statuses[c] = r->status;
        answers[c] = r->body;
      }
    });
  for (auto& t : clients) t.join();
  for (int c = 0; c < kClients; ++c) {
    EXPECT_EQ(statuses[c], 200) << "client " << c;
    const auto got = nlohmann::json::parse(answers[c])["detections"],
               want = nlohmann::json::parse(alone[c % 2])["detections"];
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i]["cx"].get<double>(), want[i]["cx"].get<double>(), 1e-3);
  }
  const ServerStats stats = s.server.stats();
  EXPECT_EQ(stats.images, kClients + 2);
  EXPECT_GT(stats.largest_batch, 1);
  EXPECT_LE(stats.largest_batch, 4);
}

TEST(GraspServer, TokenIsRequiredWhenGiven) {
  ServerOptions o = test_server_options();
  o.token = "s3cret";
  RunningServer s(o);
  httplib::Client client("127.0.0.1", s.port);
  auto health = client.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);  // a liveness probe needs no token
  auto refused = client.Get("/v1/model");
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 401);
  EXPECT_NE(error_of(refused).find("Authorization: Bearer"), std::string::npos);
  client.set_bearer_token_auth("wrong");
  EXPECT_EQ(client.Get("/v1/model")->status, 401);
  client.set_bearer_token_auth("s3cret");
  EXPECT_EQ(client.Get("/v1/model")->status, 200);
}

// `ragrasp serve` as a robot cell runs it: started in the background, asked over HTTP, stopped by SIGTERM.
TEST(GraspServer, CliServesUntilSigtermThenDrainsAndExits) {
  const std::string log = temp("serve.log");
  fs::remove(log);
  FILE* shell =
      popen(("OMP_WAIT_POLICY=PASSIVE '" + std::string(RAGRASP_BINARY) + "' serve --config " + small_config_file() +
             " --weights " + random_checkpoint() + " --port 0 --threads 2 > " + log + " 2>&1 & echo $!")
                .c_str(),
            "r");
  ASSERT_NE(shell, nullptr);
  int pid = 0;
  ASSERT_EQ(fscanf(shell, "%d", &pid), 1);
  pclose(shell);
  int port = 0;
  for (int i = 0; i < 600 && port == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::string text = fs::exists(log) ? read_text_file(log) : "";
    if (const auto at = text.find("http://127.0.0.1:"); at != std::string::npos)
      port = std::atoi(text.c_str() + at + 17);
  }
  ASSERT_GT(port, 0) << (fs::exists(log) ? read_text_file(log) : "no log");
  httplib::Client client("127.0.0.1", port);
  auto r = client.Post("/v1/grasps", read_bytes(synthetic_root() + "/img/single-simple/000000r.png"), "image/png");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  bool gone = false;
  for (int i = 0; i < 300 && !gone; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    gone = kill(pid, 0) != 0;
  }
  EXPECT_TRUE(gone) << "serve still running 30 s after SIGTERM";
  const std::string text = read_text_file(log);
  EXPECT_NE(text.find("serve: drained after SIGTERM: 1 requests answered (0 errors)"), std::string::npos) << text;
}

}  // namespace
}  // namespace ragrasp
