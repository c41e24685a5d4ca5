#include "ragrasp/deploy/grasp_server.h"

#include <fmt/format.h>
#include <httplib.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <vector>

#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/deploy/grasp_json.h"

namespace ragrasp {

namespace {

// A 4xx/5xx with a JSON body that says what was wrong.
void send_error(httplib::Response& response, int status, const std::string& message) {
  response.status = status;
  response.set_content(nlohmann::json{{"error", message}}.dump() + "\n", "application/json");
}

// The type without parameters ("multipart/form-data; boundary=..." -> "multipart/form-data"), lower case.
std::string media_type(const httplib::Request& request) {
  std::string type = request.get_header_value("Content-Type");
  type = type.substr(0, type.find(';'));
  for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!type.empty() && type.back() == ' ') type.pop_back();
  return type;
}

// The uploaded parts of a request: the image, and depth and camera where sent.
struct Upload {
  std::string image, depth, camera;
  bool has_depth = false, has_camera = false;
};

}  // namespace

GraspServer::GraspServer(Predictor& predictor, ServerOptions options)
    : predictor_(predictor), options_(std::move(options)), http_(std::make_unique<httplib::Server>()) {
  if (options_.batch_size < 1) throw std::invalid_argument("serve: the batch size must be at least 1");
  const int threads = std::max(1, options_.http_threads);
  http_->new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  http_->set_payload_max_length(options_.max_body_bytes);
  http_->set_pre_routing_handler([this](const httplib::Request& request, httplib::Response& response) {
    if (options_.token.empty() || request.path == "/healthz") return httplib::Server::HandlerResponse::Unhandled;
    if (request.get_header_value("Authorization") == "Bearer " + options_.token)
      return httplib::Server::HandlerResponse::Unhandled;
    response.set_header("WWW-Authenticate", "Bearer");
    send_error(response, 401, "this service needs \"Authorization: Bearer <token>\" (the token given to serve)");
    return httplib::Server::HandlerResponse::Handled;
  });
  // Errors httplib answers itself (no route, a body over the limit) get a JSON body like ours.
  http_->set_error_handler(httplib::Server::HandlerWithResponse([this](const httplib::Request& request,
                                                                       httplib::Response& response) {
    if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    if (response.status == 413)
      send_error(
          response, 413,
          fmt::format("the request body is over the limit of {} bytes (serve --max-body-mb)", options_.max_body_bytes));
    else if (response.status == 404)
      send_error(response, 404,
                 fmt::format("no {} {}: POST /v1/grasps, GET /v1/model, GET /healthz", request.method, request.path));
    else
      send_error(response, response.status, fmt::format("HTTP {}", response.status));
    return httplib::Server::HandlerResponse::Handled;
  }));
  http_->set_exception_handler([](const httplib::Request&, httplib::Response& response, std::exception_ptr error) {
    try {
      std::rethrow_exception(error);
    } catch (const std::exception& e) {
      send_error(response, 500, e.what());
    } catch (...) {
      send_error(response, 500, "unknown error");
    }
  });
  http_->set_logger([this](const httplib::Request&, const httplib::Response& response) {
    const std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.requests;
    if (response.status >= 400) ++stats_.errors;
  });
  http_->Get("/healthz", [](const httplib::Request&, httplib::Response& response) {
    response.set_content("{\"status\": \"ok\"}\n", "application/json");
  });
  http_->Get("/v1/model", [this](const httplib::Request&, httplib::Response& response) {
    response.set_content(model_json(), "application/json");
  });
  http_->Post("/v1/grasps", [this](const httplib::Request& request, httplib::Response& response) {
    handle_grasps(request, response);
  });
  batcher_ = std::thread([this] { run_batches(); });
}

GraspServer::~GraspServer() {
  stop();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    batcher_done_ = true;
  }
  wake_.notify_all();
  if (batcher_.joinable()) batcher_.join();
}

int GraspServer::bind() {
  const int port = options_.port == 0 ? http_->bind_to_any_port(options_.host)
                                      : (http_->bind_to_port(options_.host, options_.port) ? options_.port : -1);
  if (port < 0)
    throw std::runtime_error(fmt::format("serve: cannot listen on {}:{} (in use, or not an address of this machine)",
                                         options_.host, options_.port));
  return port;
}

void GraspServer::serve() {
  serving_ = true;
  if (!stopping_) http_->listen_after_bind();  // returns after stop(), once its workers have answered
  serving_ = false;
}

void GraspServer::stop() {
  stopping_ = true;
  // listen_after_bind may not have started yet; httplib's stop() only reaches a running server.
  for (int i = 0; i < 2000 && serving_ && !http_->is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  http_->stop();
}

ServerStats GraspServer::stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::string GraspServer::model_json() const {
  const AnchorConfig& a = predictor_.anchors();
  const nlohmann::ordered_json j = {{"model", predictor_.model_config().name},
                                    {"input_size", a.input_size},
                                    {"anchors", a.anchors},
                                    {"stride", a.stride},
                                    {"precision", name_of(predictor_.engine().options().precision)},
                                    {"device", predictor_.engine().device().str()},
                                    {"flip_average", predictor_.engine().options().flip_average},
                                    {"inference", predictor_.engine().description()},
                                    {"weights", predictor_.weights().kind},
                                    {"batch_size", options_.batch_size},
                                    {"batch_wait_ms", options_.batch_wait_ms},
                                    {"max_body_bytes", options_.max_body_bytes},
                                    {"max_image_pixels", options_.max_image_pixels},
                                    {"selection", selection_json(options_.detect)},
                                    {"camera", options_.camera.has_value()}};
  return j.dump(1) + "\n";
}

void GraspServer::handle_grasps(const httplib::Request& request, httplib::Response& response) {
  const std::string type = media_type(request);
  Upload upload;
  if (type == "multipart/form-data") {
    if (!request.has_file("image")) return send_error(response, 400, "multipart request without an 'image' part");
    upload.image = request.get_file_value("image").content;
    if ((upload.has_depth = request.has_file("depth"))) upload.depth = request.get_file_value("depth").content;
    if ((upload.has_camera = request.has_file("camera"))) upload.camera = request.get_file_value("camera").content;
  } else if (type == "image/png" || type == "image/jpeg") {
    upload.image = request.body;
  } else {
    return send_error(response, 415,
                      fmt::format("Content-Type '{}': send image/png, image/jpeg, or multipart/form-data with an "
                                  "'image' part (and optionally 'depth' and 'camera')",
                                  request.get_header_value("Content-Type")));
  }
  cv::Mat image, depth;
  std::optional<Camera> camera = options_.camera;
  try {
    image = decode_image(upload.image, "image", cv::IMREAD_COLOR, options_.max_image_pixels);
    if (upload.has_depth) {
      depth = decode_image(upload.depth, "depth", cv::IMREAD_UNCHANGED, options_.max_image_pixels);
      check_depth_matches(depth, image.size(), "depth");
    }
    if (upload.has_camera) camera = parse_camera(upload.camera, "camera");
  } catch (const ImageTooLarge& e) {
    return send_error(response, 413, fmt::format("{} (serve --max-image-mpx)", e.what()));
  } catch (const std::exception& e) {
    return send_error(response, 400, e.what());
  }
  if (upload.has_depth && !camera)
    return send_error(response, 400, "a depth image needs a camera: send a 'camera' part or start serve with --camera");
  const ImageDetections result = detect(image);
  nlohmann::ordered_json json = {{"model", predictor_.model_config().name}};
  json.update(grasps_json(result, image.size(), options_.detect, depth, upload.has_depth ? &*camera : nullptr));
  response.set_content(json.dump(1) + "\n", "application/json");
}

ImageDetections GraspServer::detect(const cv::Mat& image) {
  auto job = std::make_shared<Job>();
  job->image = image;
  std::future<ImageDetections> result = job->result.get_future();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(job);
  }
  wake_.notify_all();
  return result.get();
}

void GraspServer::run_batches() {
  for (;;) {
    std::vector<std::shared_ptr<Job>> batch;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return batcher_done_ || !queue_.empty(); });
      if (queue_.empty()) return;  // done, and nothing left to answer
      // Gather what arrives within the wait, up to a full batch.
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(options_.batch_wait_ms);
      wake_.wait_until(lock, deadline,
                       [this] { return batcher_done_ || static_cast<int>(queue_.size()) >= options_.batch_size; });
      while (!queue_.empty() && static_cast<int>(batch.size()) < options_.batch_size) {
        batch.push_back(queue_.front());
        queue_.pop_front();
      }
      ++stats_.batches;
      stats_.images += static_cast<long>(batch.size());
      stats_.largest_batch = std::max(stats_.largest_batch, static_cast<int>(batch.size()));
    }
    std::vector<cv::Mat> images;
    for (const auto& job : batch) images.push_back(job->image);
    try {
      std::vector<ImageDetections> results = predictor_.detect(images, options_.detect);
      for (size_t i = 0; i < batch.size(); ++i) batch[i]->result.set_value(std::move(results[i]));
    } catch (...) {
      for (const auto& job : batch) job->result.set_exception(std::current_exception());
    }
  }
}

}  // namespace ragrasp
