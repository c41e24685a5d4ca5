#pragma once
// `ragrasp serve` (docs/deployment.md, "At the robot"): grasps over HTTP on cpp-httplib.
//   POST /v1/grasps  a PNG/JPEG body (Content-Type image/png or image/jpeg), or multipart/form-data with the
//                    parts image, and optionally depth (16-bit PNG, the image's size) and camera (camera.yaml
//                    text; else the server's --camera): the `detect --json` document, with poses given depth
//   GET  /v1/model   the model, input size, anchors, precision, how it runs and how requests are batched
//   GET  /healthz    {"status": "ok"}
// Requests that arrive together run as one batch (up to batch_size, gathered for at most batch_wait_ms after
// the first). Bad requests get a 4xx with {"error": "..."} and the service keeps serving: 400 (an image or
// depth that does not decode, a depth of another size, a bad camera), 401 (a missing or wrong bearer token),
// 404, 413 (a body over max_body_bytes, an image or depth over max_image_pixels), 415 (another content type). stop()
// drains: it stops accepting, answers what was received, then serve() returns.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "ragrasp/core/grasp_pose.h"
#include "ragrasp/deploy/predictor.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace ragrasp {

struct ServerOptions {
  std::string host = "127.0.0.1";  // loopback unless told otherwise: a robot cell is not the internet
  int port = 8080;                 // 0: any free port (bind() returns it)
  int batch_size = 8;
  int batch_wait_ms = 5;
  std::size_t max_body_bytes = 32u << 20;
  // A PNG or JPEG part of more pixels is refused from its header (413) before it is decoded: a small compressed
  // file can decode to gigabytes, and every HTTP thread may hold one.
  std::uint64_t max_image_pixels = std::uint64_t{64} << 20;
  int http_threads = 8;
  std::string token;  // non-empty: every request needs "Authorization: Bearer <token>"
  DetectOptions detect;
  std::optional<Camera> camera;  // for requests with depth but no camera part
};

struct ServerStats {
  long requests = 0, errors = 0;  // answered, and of those with a 4xx/5xx
  long batches = 0, images = 0;   // model runs and the images they held
  int largest_batch = 0;
};

class GraspServer {
 public:
  GraspServer(Predictor& predictor, ServerOptions options);
  ~GraspServer();
  GraspServer(const GraspServer&) = delete;
  GraspServer& operator=(const GraspServer&) = delete;

  // Binds the socket; returns the port. Throws std::runtime_error naming host:port when it cannot.
  int bind();
  // Serves until stop(); returns once every received request has been answered.
  void serve();
  // Thread-safe; may be called before serve() has started listening.
  void stop();
  ServerStats stats() const;

 private:
  struct Job {
    cv::Mat image;
    std::promise<ImageDetections> result;
  };
  void handle_grasps(const httplib::Request& request, httplib::Response& response);
  ImageDetections detect(const cv::Mat& image);  // through the batcher
  void run_batches();
  std::string model_json() const;

  Predictor& predictor_;
  ServerOptions options_;
  std::unique_ptr<httplib::Server> http_;
  std::thread batcher_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::shared_ptr<Job>> queue_;
  bool batcher_done_ = false;
  ServerStats stats_;
  std::atomic<bool> stopping_{false}, serving_{false};
};

}  // namespace ragrasp
