// ragrasp serve: the grasp service of ragrasp/deploy/grasp_server.h on 127.0.0.1 until SIGTERM or Ctrl-C,
// which drain it: what was received is answered, then it exits 0.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/grasp_pose.h"
#include "ragrasp/deploy/grasp_server.h"

namespace ragrasp::cli {

namespace {

constexpr double kBytesPerMb = 1 << 20, kPixelsPerMpx = 1 << 20;

struct ServeArgs {
  std::string config, weights, camera;
  ServerOptions server;
  double max_body_mb = static_cast<double>(server.max_body_bytes) / kBytesPerMb;
  double max_image_mpx = static_cast<double>(server.max_image_pixels) / kPixelsPerMpx;
  GraspFlags grasps;
  InferenceFlags flags;
};

void run(ServeArgs args) {
  check_output_files({}, {{"--weights", args.weights}, {"--config", args.config}, {"--camera", args.camera}});
  if (args.server.token.empty())
    if (const char* token = std::getenv("RAGRASP_SERVE_TOKEN")) args.server.token = token;
  if (!args.camera.empty()) args.server.camera = load_camera(args.camera);
  args.server.max_body_bytes = static_cast<std::size_t>(args.max_body_mb * kBytesPerMb);
  args.server.max_image_pixels = static_cast<std::uint64_t>(args.max_image_mpx * kPixelsPerMpx);
  args.server.detect = args.grasps.options();
  // SIGTERM and SIGINT go to one thread that asks the server to drain. They are blocked before any thread
  // starts (torch's and OpenMP's pools start with the predictor), so that none of those takes the signal and
  // dies of it instead.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  const Config config = load_config(args.config);
  Predictor predictor(config, args.weights, args.flags.options(args.weights, true, config.model));
  GraspServer server(predictor, args.server);
  const int port = server.bind();
  std::cout << fmt::format(
                   "serve: {} on http://{}:{} (POST /v1/grasps, GET /v1/model, GET /healthz)\n"
                   "  inference: {}\n  batches of up to {} within {} ms; bodies up to {:g} MB; {}\n"
                   "  SIGTERM or Ctrl-C drains and stops\n",
                   predictor.model_config().name, args.server.host, port, predictor.engine().description(),
                   args.server.batch_size, args.server.batch_wait_ms, args.max_body_mb,
                   args.server.token.empty() ? "no token" : "a bearer token required")
            << std::flush;
  std::atomic<int> received{0};
  std::thread watcher([&] {
    int signal = 0;
    sigwait(&signals, &signal);
    received = signal;
    server.stop();
  });
  server.serve();
  if (received == 0) pthread_kill(watcher.native_handle(), SIGTERM);  // serve ended on its own: free the watcher
  watcher.join();
  const ServerStats s = server.stats();
  std::cout << fmt::format(
      "serve: drained after {}: {} requests answered ({} errors), {} images in {} batches "
      "(largest {})\n",
      received == SIGINT ? "SIGINT" : "SIGTERM", s.requests, s.errors, s.images, s.batches, s.largest_batch);
}

}  // namespace

void add_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  auto* cmd = app.add_subcommand("serve", "Serve grasps over HTTP: POST /v1/grasps, GET /v1/model, GET /healthz");
  cmd->add_option("--config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "ragrasp checkpoint or the authors' .pth")->required();
  cmd->add_option("--host", args->server.host, "Address to listen on (0.0.0.0: every interface)")
      ->capture_default_str();
  cmd->add_option("--port", args->server.port, "Port (0: any free one, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  cmd->add_option("--batch-size", args->server.batch_size, "Requests run together, at most")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--batch-wait-ms", args->server.batch_wait_ms, "How long a batch gathers after its first request")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--max-body-mb", args->max_body_mb, "Largest request body, MB (413 above)")
      ->check(in_range(0.01, 4096))
      ->capture_default_str();
  cmd->add_option("--max-image-mpx", args->max_image_mpx,
                  "Largest PNG or JPEG image or depth part, megapixels of 2^20 (413 above, read from its header)")
      ->check(in_range(0.01, 1024))
      ->capture_default_str();
  cmd->add_option("--http-threads", args->server.http_threads, "Connections handled at once")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--token", args->server.token,
                  "Require \"Authorization: Bearer TOKEN\" (default: $RAGRASP_SERVE_TOKEN; none when unset)");
  cmd->add_option("--camera", args->camera, "camera.yaml for requests that send depth but no camera");
  args->grasps.add_to(cmd);
  args->flags.add_to(cmd);
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
