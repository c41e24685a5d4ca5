#pragma once
// `--nproc-per-node N`: this machine's share of a data-parallel job, started as torchrun starts it. The program
// runs itself N times with torchrun's environment (RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, GROUP_RANK,
// MASTER_ADDR, MASTER_PORT) and waits. When a rank fails, the launcher says which and how, gives the others the
// distributed timeout to stop by themselves (they report the lost peer), then terminates what is left.
// SIGINT and SIGTERM are passed on to the ranks.
#include <chrono>
#include <string>

#include "ragrasp/runtime/distributed.h"

namespace ragrasp {

struct LaunchPlan {
  int nproc_per_node = 1;
  int nnodes = 1;
  int node_rank = 0;
  std::string master_addr = kDefaultMasterAddr;
  int master_port = 0;  // 0: a free port of this machine (one node only)
  std::chrono::seconds timeout{kDefaultDistributedTimeoutS};
};

// Set in the environment of the ranks this launcher starts (so that they do not launch again).
inline constexpr const char* kLaunchedRankVariable = "RAGRASP_LAUNCHED_RANK";

// A TCP port of this machine that nobody listens on now (the kernel's choice).
int free_local_port();

// Runs this program's own command line (as /proc/self/cmdline holds it) once per local rank and returns the exit code
// of the job: 0 when every rank succeeded, else the first failure's code (128 + the signal for a rank that was killed).
// Throws std::runtime_error when a rank cannot be started (the ones already started are terminated first) or no
// free port is found.
int launch_local_ranks(const LaunchPlan& plan);

}  // namespace ragrasp
