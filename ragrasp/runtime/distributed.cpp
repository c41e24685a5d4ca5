#include "ragrasp/runtime/distributed.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <string_view>
#include <thread>

#include "ragrasp/core/text.h"
#include "ragrasp/runtime/shared_memory_group.h"

#ifdef RAGRASP_HAS_GLOO
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif
#ifdef RAGRASP_HAS_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

namespace ragrasp {

namespace {

// A variable's integer value, or nothing when it is unset.
std::optional<int> env_int(const char* name, int low, int high) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return std::nullopt;
  int value = 0;
  if (!parse_integer(text, value) || value < low || value > high)
    throw std::invalid_argument(fmt::format("{}={}: expected an integer from {} to {}", name, text, low, high));
  return value;
}

std::string env_text(const char* name, const std::string& fallback) {
  const char* text = std::getenv(name);
  return text != nullptr && *text != '\0' ? std::string(text) : fallback;
}

// The tasks on node `node` (SLURM_NODEID) of a SLURM count list, as in "2", "2(x3)" or "2(x3),1": counts in the
// order of the nodes, "(xM)" repeating one over M nodes. SLURM sets SLURM_TASKS_PER_NODE in every job step;
// SLURM_NTASKS_PER_NODE only with --ntasks-per-node.
std::optional<int> slurm_tasks_on_node(int node) {
  for (const char* name : {"SLURM_NTASKS_PER_NODE", "SLURM_TASKS_PER_NODE"}) {
    const char* text = std::getenv(name);
    if (text == nullptr || *text == '\0') continue;
    const auto bad = [&] {
      return std::invalid_argument(
          fmt::format("{}={}: expected positive counts of tasks a node, as in 2, 2(x3) or 2(x3),1", name, text));
    };
    int first = 0;  // the node the entry begins at
    for (std::string_view rest(text); !rest.empty();) {
      const std::string_view entry = rest.substr(0, rest.find(','));
      rest.remove_prefix(std::min(rest.size(), entry.size() + 1));
      const std::size_t open = entry.find('(');
      int count = 0, nodes = 1;
      if (!parse_integer(entry.substr(0, open), count) || count < 1) throw bad();
      if (open != std::string_view::npos) {
        const std::string_view repeat = entry.substr(open);
        if (repeat.size() < 4 || repeat.substr(0, 2) != "(x" || repeat.back() != ')' ||
            !parse_integer(repeat.substr(2, repeat.size() - 3), nodes) || nodes < 1)
          throw bad();
      }
      if (node < first + nodes) return count;
      first += nodes;
    }
    throw std::invalid_argument(
        fmt::format("{}={} lists {} nodes, and this is node {} (SLURM_NODEID)", name, text, first, node));
  }
  return std::nullopt;
}

}  // namespace

std::optional<RankPlace> rank_place_from_environment() {
  RankPlace p;
  bool slurm = false;
  constexpr int kMaxWorld = 1 << 16;
  if (const auto world = env_int("WORLD_SIZE", 1, kMaxWorld)) {
    p.world_size = *world;
    const auto rank = env_int("RANK", 0, p.world_size - 1);
    if (!rank) throw std::invalid_argument("WORLD_SIZE is set but RANK is not (a launcher sets both)");
    p.rank = *rank;
    // Without them the rank is the only one on its machine, as launchers that start one process a machine (or
    // a pod) leave them unset; torchrun and ragrasp's own launcher set both.
    p.local_rank = env_int("LOCAL_RANK", 0, p.world_size - 1).value_or(0);
    p.local_world_size = env_int("LOCAL_WORLD_SIZE", 1, p.world_size).value_or(1);
  } else if (const auto tasks = env_int("SLURM_NTASKS", 1, kMaxWorld)) {
    p.world_size = *tasks;
    const auto rank = env_int("SLURM_PROCID", 0, p.world_size - 1);
    if (!rank) throw std::invalid_argument("SLURM_NTASKS is set but SLURM_PROCID is not (run under srun)");
    p.rank = *rank;
    p.local_rank = env_int("SLURM_LOCALID", 0, p.world_size - 1).value_or(0);
    p.local_world_size = slurm_tasks_on_node(env_int("SLURM_NODEID", 0, kMaxWorld - 1).value_or(0)).value_or(1);
    slurm = true;
  } else {
    return std::nullopt;
  }
  if (p.world_size == 1) return std::nullopt;
  if (p.local_rank >= p.local_world_size)
    throw std::invalid_argument(
        fmt::format("{} {} is not below {} {}", slurm ? "SLURM_LOCALID" : "LOCAL_RANK", p.local_rank,
                    slurm ? "this node's tasks in SLURM_(N)TASKS_PER_NODE" : "LOCAL_WORLD_SIZE", p.local_world_size));
  p.master_addr = env_text("MASTER_ADDR", p.master_addr);
  p.master_port = env_int("MASTER_PORT", 1, 65535).value_or(kDefaultMasterPort);
  return p;
}

#ifdef RAGRASP_HAS_GLOO

bool distributed_available() { return true; }

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;  // this job's keys, under the prefix "ragrasp/"
};

ProcessGroup::ProcessGroup(RankPlace place) : place_(std::move(place)), impl_(std::make_unique<Impl>()) {}

ProcessGroup::~ProcessGroup() = default;

namespace {

std::shared_ptr<gloo::transport::Device> gloo_device(const std::string& master_addr) {
  const std::string interface = env_text("GLOO_SOCKET_IFNAME", "");
  if (!interface.empty()) return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  // On one machine the loopback address always works; across machines the host name must resolve to an
  // address the peers reach (GLOO_SOCKET_IFNAME names the interface where it does not).
  if (master_addr == "127.0.0.1" || master_addr == "localhost")
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

}  // namespace

std::shared_ptr<ProcessGroup> ProcessGroup::join(const RankPlace& place, std::chrono::seconds timeout,
                                                 const torch::Device& device, CollectiveBackend backend) {
  std::shared_ptr<ProcessGroup> group(new ProcessGroup(place));
  const std::string where = fmt::format("{}:{}", place.master_addr, place.master_port);
  const std::string me = fmt::format("rank {} of {}", place.rank, place.world_size);
  const bool one_machine = place.local_world_size == place.world_size;
  if (backend == CollectiveBackend::kAuto)
    backend = one_machine && !device.is_cuda() ? CollectiveBackend::kSharedMemory : CollectiveBackend::kGloo;
  if (backend == CollectiveBackend::kSharedMemory && (!one_machine || device.is_cuda()))
    throw DistributedError(fmt::format(
        "{}: shared memory carries the collectives of CPU ranks on one machine, and this job {}", me,
        device.is_cuda() ? "trains on GPUs"
                         : fmt::format("has {} of its {} ranks here", place.local_world_size, place.world_size)));
  c10d::TCPStoreOptions options;
  options.port = static_cast<std::uint16_t>(place.master_port);
  options.isServer = place.rank == 0;
  options.numWorkers = place.world_size;
  options.waitWorkers = true;
  options.timeout = timeout;
  c10::intrusive_ptr<c10d::Store> store;
  try {
    store = c10::make_intrusive<c10d::TCPStore>(place.master_addr, options);
  } catch (const std::exception& e) {
    const std::string full = e.what();
    const std::string cause = full.substr(0, full.find('\n'));
    if (place.rank == 0 && cause.find("ddress already in use") != std::string::npos)
      throw DistributedError(
          fmt::format("{}: cannot serve the rendezvous on {}: the port is in use (another job? "
                      "give another --master-port)",
                      me, where));
    if (place.rank == 0)
      throw DistributedError(fmt::format("{}: the rendezvous on {}: not every rank arrived within {} s: {}", me, where,
                                         timeout.count(), cause));
    throw DistributedError(
        fmt::format("{}: cannot reach the master at {} within {} s (is rank 0 running, and the "
                    "address and port right?): {}",
                    me, where, timeout.count(), cause));
  }
  group->impl_->store = c10::make_intrusive<c10d::PrefixStore>("ragrasp/", store);
  try {
    if (backend == CollectiveBackend::kSharedMemory)
      group->group_ = c10::make_intrusive<SharedMemoryProcessGroup>(
          c10::make_intrusive<c10d::PrefixStore>("shared-memory/", store), place.rank, place.world_size, timeout);
#ifdef RAGRASP_HAS_NCCL
    if (!group->group_ && device.is_cuda()) {
      auto nccl = c10d::ProcessGroupNCCL::Options::create();
      nccl->timeout = timeout;
      group->group_ = c10::make_intrusive<c10d::ProcessGroupNCCL>(
          c10::make_intrusive<c10d::PrefixStore>("nccl/", store), place.rank, place.world_size, nccl);
    }
#endif
    if (!group->group_) {
      auto gloo = c10d::ProcessGroupGloo::Options::create(timeout);
      gloo->devices.push_back(gloo_device(place.master_addr));
      group->group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(
          c10::make_intrusive<c10d::PrefixStore>("gloo/", store), place.rank, place.world_size, gloo);
    }
  } catch (const std::exception& e) {
    const std::string cause = e.what();
    throw DistributedError(
        fmt::format("{}: cannot connect to the other ranks: {}", me, cause.substr(0, cause.find('\n'))));
  }
  return group;
}

namespace {

// Same-dtype tensors as one contiguous buffer (one collective instead of many), and back.
template <class Collective>
void coalesced(std::vector<torch::Tensor>& tensors, Collective&& run) {
  std::map<torch::ScalarType, std::vector<torch::Tensor>> by_type;
  for (const torch::Tensor& t : tensors) by_type[t.scalar_type()].push_back(t);
  for (auto& [type, group] : by_type) {
    std::vector<torch::Tensor> flat;
    for (const torch::Tensor& t : group) flat.push_back(t.detach().reshape(-1));
    torch::Tensor buffer = torch::cat(flat);
    run(buffer);
    std::int64_t offset = 0;
    for (torch::Tensor& t : group) {
      const std::int64_t n = t.numel();
      torch::NoGradGuard no_grad;
      t.copy_(buffer.narrow(0, offset, n).view_as(t));
      offset += n;
    }
  }
}

}  // namespace

void ProcessGroup::all_reduce_sum(std::vector<torch::Tensor> tensors, const std::string& what) {
  try {
    coalesced(tensors, [&](torch::Tensor& buffer) {
      std::vector<torch::Tensor> one{buffer};
      group_->allreduce(one)->wait();
    });
  } catch (const DistributedError&) {
    throw;
  } catch (const std::exception& e) {
    fail(what, e.what());
  }
}

void ProcessGroup::broadcast_from_rank0(std::vector<torch::Tensor> tensors, const std::string& what) {
  try {
    coalesced(tensors, [&](torch::Tensor& buffer) {
      std::vector<torch::Tensor> one{buffer};
      c10d::BroadcastOptions options;
      options.rootRank = 0;
      group_->broadcast(one, options)->wait();
    });
  } catch (const DistributedError&) {
    throw;
  } catch (const std::exception& e) {
    fail(what, e.what());
  }
}

void ProcessGroup::barrier(const std::string& what) {
  try {
    group_->barrier()->wait();
  } catch (const std::exception& e) {
    fail(what, e.what());
  }
}

std::string ProcessGroup::share_from_rank0(const std::string& key, const std::string& text) {
  try {
    if (rank() == 0) {
      impl_->store->set("share/" + key, std::vector<std::uint8_t>(text.begin(), text.end()));
      return text;
    }
    const std::vector<std::uint8_t> value = impl_->store->get("share/" + key);
    return std::string(value.begin(), value.end());
  } catch (const std::exception& e) {
    fail("reading " + key + " from rank 0", e.what());
  }
}

void ProcessGroup::completed_step(std::int64_t step) {
  last_step_ = step;
  const std::string text = std::to_string(step);
  try {
    impl_->store->set(fmt::format("step/{}", rank()), std::vector<std::uint8_t>(text.begin(), text.end()));
  } catch (const std::exception& e) {
    fail(fmt::format("recording step {}", step), e.what());
  }
}

void ProcessGroup::fail(const std::string& what, const std::string& cause) {
  const std::string first_line = cause.substr(0, cause.find('\n'));
  const std::string head =
      fmt::format("rank {} of {}: {} failed (this rank had completed {} steps)", rank(), size(), what, last_step_);
  std::vector<std::string> missing;
  try {
    // Short waits from here on: the store may be gone with rank 0.
    impl_->store->setTimeout(std::chrono::seconds(5));
    const std::string mine = std::to_string(last_step_);
    impl_->store->set(fmt::format("failed/{}", rank()), std::vector<std::uint8_t>(mine.begin(), mine.end()));
    // The peers whose collectives failed too say so within moments; the others are the ones that stopped.
    std::vector<int> silent;
    for (int attempt = 0; attempt < 30; ++attempt) {
      silent.clear();
      for (int r = 0; r < size(); ++r)
        if (r != rank() && !impl_->store->check({fmt::format("failed/{}", r)})) silent.push_back(r);
      if (silent.empty()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (int r : silent) {
      const std::string key = fmt::format("step/{}", r);
      std::string step = "0";
      if (impl_->store->check({key})) {
        const std::vector<std::uint8_t> v = impl_->store->get(key);
        step = std::string(v.begin(), v.end());
      }
      missing.push_back(fmt::format("rank {} (it had completed {} steps)", r, step));
    }
  } catch (const std::exception&) {
    missing = {"rank 0 (the master, which serves the rendezvous store)"};
  }
  if (missing.empty()) throw DistributedError(fmt::format("{}: {}", head, first_line));
  std::string names;
  for (std::size_t i = 0; i < missing.size(); ++i) names += (i ? ", " : "") + missing[i];
  throw DistributedError(fmt::format("{}: {} stopped answering: {}", head, names, first_line));
}

#else  // no c10d backend in this build

bool distributed_available() { return false; }

struct ProcessGroup::Impl {};
ProcessGroup::ProcessGroup(RankPlace place) : place_(std::move(place)) {}
ProcessGroup::~ProcessGroup() = default;

namespace {
[[noreturn]] void unavailable() { throw DistributedError(kNoDistributedBackend); }
}  // namespace

std::shared_ptr<ProcessGroup> ProcessGroup::join(const RankPlace&, std::chrono::seconds, const torch::Device&,
                                                 CollectiveBackend) {
  unavailable();
}
void ProcessGroup::all_reduce_sum(std::vector<torch::Tensor>, const std::string&) { unavailable(); }
void ProcessGroup::broadcast_from_rank0(std::vector<torch::Tensor>, const std::string&) { unavailable(); }
void ProcessGroup::barrier(const std::string&) { unavailable(); }
std::string ProcessGroup::share_from_rank0(const std::string&, const std::string&) { unavailable(); }
void ProcessGroup::completed_step(std::int64_t) { unavailable(); }
void ProcessGroup::fail(const std::string&, const std::string&) { unavailable(); }

#endif

}  // namespace ragrasp
