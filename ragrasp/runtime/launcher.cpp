#include "ragrasp/runtime/launcher.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <thread>
#include <vector>

namespace ragrasp {

namespace {

std::vector<pid_t> running_ranks;  // read by the signal handler

void pass_on(int signal) {
  for (pid_t pid : running_ranks)
    if (pid > 0) kill(pid, signal);
}

// Without the rank that could not start, the others would wait for it until the rendezvous timeout.
void stop_started_ranks() {
  pass_on(SIGTERM);
  for (pid_t& pid : running_ranks) {
    if (pid <= 0) continue;
    while (waitpid(pid, nullptr, 0) < 0 && errno == EINTR) continue;
    pid = 0;
  }
}

}  // namespace

int free_local_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(fmt::format("launcher: no socket ({})", std::strerror(errno)));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  const bool ok = bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                  getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  close(fd);
  if (!ok) throw std::runtime_error(fmt::format("launcher: no free port ({})", std::strerror(errno)));
  return ntohs(address.sin_port);
}

namespace {

std::string describe(int status) {
  if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    return fmt::format("was killed by signal {} ({})", s, strsignal(s));
  }
  return fmt::format("exited with code {}", WEXITSTATUS(status));
}

// The command line this process was started with.
std::vector<std::string> own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> args;
  for (std::string arg; std::getline(in, arg, '\0');) args.push_back(arg);
  if (args.empty()) throw std::runtime_error("launcher: cannot read /proc/self/cmdline");
  return args;
}

int exit_code(int status) { return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status); }

}  // namespace

int launch_local_ranks(const LaunchPlan& plan) {
  std::vector<std::string> args = own_command_line();
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int world = plan.nproc_per_node * plan.nnodes;
  if (plan.nnodes > 1 && plan.master_port == 0)
    throw std::runtime_error("launcher: a job over several machines needs --master-port (the same on every one)");
  const int port = plan.master_port > 0 ? plan.master_port : free_local_port();
  struct sigaction action {};
  action.sa_handler = pass_on;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  running_ranks.assign(plan.nproc_per_node, 0);
  for (int local = 0; local < plan.nproc_per_node; ++local) {
    const int rank = plan.node_rank * plan.nproc_per_node + local;
    const pid_t pid = fork();
    if (pid < 0) {
      const std::string why = std::strerror(errno);
      stop_started_ranks();
      throw std::runtime_error(fmt::format("launcher: cannot start rank {} ({})", rank, why));
    }
    if (pid == 0) {
      setenv("RANK", std::to_string(rank).c_str(), 1);
      setenv("WORLD_SIZE", std::to_string(world).c_str(), 1);
      setenv("LOCAL_RANK", std::to_string(local).c_str(), 1);
      setenv("LOCAL_WORLD_SIZE", std::to_string(plan.nproc_per_node).c_str(), 1);
      setenv("GROUP_RANK", std::to_string(plan.node_rank).c_str(), 1);
      setenv("MASTER_ADDR", plan.master_addr.c_str(), 1);
      setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      setenv(kLaunchedRankVariable, "1", 1);
      execv("/proc/self/exe", argv.data());
      std::cerr << fmt::format("launcher: cannot run rank {}: {}\n", rank, std::strerror(errno));
      _exit(127);
    }
    running_ranks[local] = pid;
  }
  int result = 0;
  int left = plan.nproc_per_node;
  auto deadline = std::chrono::steady_clock::time_point::max();
  while (left > 0) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid < 0 && errno != EINTR) break;
    if (pid <= 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        std::cerr << "launcher: the other ranks did not stop within the timeout; terminating them\n";
        pass_on(SIGKILL);
        deadline = std::chrono::steady_clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    int local = 0;
    while (local < plan.nproc_per_node && running_ranks[local] != pid) ++local;
    if (local == plan.nproc_per_node) continue;
    running_ranks[local] = 0;
    --left;
    if (exit_code(status) != 0 && result == 0) {
      result = exit_code(status);
      const int rank = plan.node_rank * plan.nproc_per_node + local;
      std::cerr << fmt::format("launcher: rank {} (pid {}) {}\n", rank, pid, describe(status));
      // The others find the lost peer at their next collective, or after the timeout when it hangs.
      deadline = std::chrono::steady_clock::now() + plan.timeout + std::chrono::seconds(10);
    }
  }
  return result;
}

}  // namespace ragrasp
