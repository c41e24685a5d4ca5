#pragma once
// One rank of a data-parallel job on torch's c10d: where the rank is (torchrun's or SLURM's environment), the
// rendezvous (c10d's TCPStore, served by rank 0) and the process group (shared memory when every rank is on
// this machine's CPU (ragrasp/runtime/shared_memory_group.h), else ProcessGroupGloo; ProcessGroupNCCL for CUDA
// tensors where LibTorch has it). Every collective that fails, or finds no peer within the timeout, is
// turned into a DistributedError that names the rank(s) that stopped answering and their last completed step:
// each rank records its progress in the store, and a rank whose collective failed asks the store which of its
// peers are still there.
#include <torch/types.h>
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"

namespace ragrasp {

inline constexpr const char* kDefaultMasterAddr = "127.0.0.1";
inline constexpr int kDefaultMasterPort = 29500;
inline constexpr int kDefaultDistributedTimeoutS = 60;

// Where one rank stands in the job, as torchrun (RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR,
// MASTER_PORT) or SLURM's srun (SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID, SLURM_NTASKS_PER_NODE) sets it.
struct RankPlace {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  int local_world_size = 1;
  std::string master_addr = kDefaultMasterAddr;
  int master_port = kDefaultMasterPort;
};

// What carries the collectives. kAuto: shared memory when every rank of the job is on this machine and on
// the CPU, else Gloo (NCCL for CUDA ranks where LibTorch has it).
enum class CollectiveBackend { kAuto, kGloo, kSharedMemory };
constexpr std::array<Choice<CollectiveBackend>, 3> choice_names(CollectiveBackend) {
  return {{{CollectiveBackend::kAuto, "auto"},
           {CollectiveBackend::kGloo, "gloo"},
           {CollectiveBackend::kSharedMemory, "shared-memory"}}};
}

// The place the environment gives, or nothing when it names no job (no WORLD_SIZE, no SLURM_NTASKS, or a world
// of one). Throws std::invalid_argument naming the variable when one is malformed or out of range.
std::optional<RankPlace> rank_place_from_environment();

// Whether this build has a c10d backend for CPU tensors (Gloo); without it, joining a job throws this.
bool distributed_available();
inline constexpr const char* kNoDistributedBackend =
    "this ragrasp was built without c10d's Gloo backend: install libgloo-dev (scripts/setup.sh does) and rebuild";

// A rank's failure to reach its peers, with what it knows: the ranks that stopped answering and how many steps
// each of them had completed.
class DistributedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ProcessGroup {
 public:
  // Joins the job: rank 0 serves the store on MASTER_ADDR:MASTER_PORT, the others connect to it; all wait for
  // the whole world within `timeout`, which also bounds every later collective. Throws DistributedError for a
  // port in use, an unreachable master, peers that do not arrive in time, or shared memory asked for a job
  // that spans machines or GPUs.
  static std::shared_ptr<ProcessGroup> join(const RankPlace& place, std::chrono::seconds timeout,
                                            const torch::Device& device = torch::kCPU,
                                            CollectiveBackend backend = CollectiveBackend::kAuto);
  ~ProcessGroup();

  int rank() const { return place_.rank; }
  int size() const { return place_.world_size; }

  // The c10d group, for torch's Reducer.
  const c10::intrusive_ptr<c10d::ProcessGroup>& c10d_group() const { return group_; }

  // Collectives; `what` names the operation in an error. Tensors are reduced or sent in place. Several tensors
  // of one dtype travel as one buffer.
  void all_reduce_sum(std::vector<torch::Tensor> tensors, const std::string& what);
  void broadcast_from_rank0(std::vector<torch::Tensor> tensors, const std::string& what);
  void barrier(const std::string& what);
  // Rank 0's text on every rank (a run folder's path, say).
  std::string share_from_rank0(const std::string& key, const std::string& text);

  // Records that this rank has completed `steps` global steps (the failure messages of its peers say so).
  void completed_step(std::int64_t steps);

  // Throws the DistributedError for a collective that failed with `cause`: asks the store which peers are still
  // there (each rank whose collective failed says so) and names the others.
  [[noreturn]] void fail(const std::string& what, const std::string& cause);

 private:
  explicit ProcessGroup(RankPlace place);
  struct Impl;
  RankPlace place_;
  c10::intrusive_ptr<c10d::ProcessGroup> group_;
  std::unique_ptr<Impl> impl_;
  std::int64_t last_step_ = 0;
};

}  // namespace ragrasp
