#include "ragrasp/runtime/shared_memory_group.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <new>
#include <random>
#include <stdexcept>
#include <thread>

namespace ragrasp {

namespace {

constexpr std::uint64_t kMagic = 0x7261677261737031ull;  // "ragrasp1"
constexpr std::size_t kLine = 64;                        // one cache line per rank's state: no false sharing
constexpr std::size_t kPage = 4096;
constexpr const char* kSegmentKey = "segment";  // under the job store's prefix for this group

struct alignas(kLine) RankState {
  std::atomic<std::uint64_t> arrived{0};  // the last barrier this rank arrived at
  std::atomic<std::int64_t> pid{0};
};

// The segment: this header in its first line, each rank's state in a line of its own, then two slots per rank.
struct Header {
  std::uint64_t magic;
  std::uint64_t world;
  std::uint64_t slot_bytes;
};

Header* header_of(void* mapped) { return static_cast<Header*>(mapped); }

RankState* state_of(void* mapped, int rank) {
  return reinterpret_cast<RankState*>(static_cast<std::uint8_t*>(mapped) +
                                      kLine * (1 + static_cast<std::size_t>(rank)));
}

std::size_t header_bytes(int world) {
  const std::size_t bytes = kLine * (1 + static_cast<std::size_t>(world));
  return (bytes + kPage - 1) / kPage * kPage;
}

void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Whether the process has exited (gone, or a zombie its parent has not reaped yet).
bool process_exited(std::int64_t pid) {
  if (kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return true;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const std::size_t paren = text.rfind(')');  // the command name may hold spaces and parentheses
  if (paren == std::string::npos || paren + 2 >= text.size()) return false;
  const char state = text[paren + 2];
  return state == 'Z' || state == 'X';
}

c10::intrusive_ptr<c10d::Work> completed(const std::vector<at::Tensor>& tensors) {
  auto future = c10::make_intrusive<c10::ivalue::Future>(c10::ListType::create(c10::TensorType::get()));
  future->markCompleted(c10::IValue(tensors));
  return c10d::Work::create_from_future(future);
}

}  // namespace

std::uint8_t* SharedMemoryProcessGroup::slot(int rank, std::uint64_t generation) const {
  const std::size_t index = 2 * static_cast<std::size_t>(rank) + (generation & 1);
  return static_cast<std::uint8_t*>(mapped_) + header_bytes(size_) + slot_bytes_ * index;
}

SharedMemoryProcessGroup::SharedMemoryProcessGroup(const c10::intrusive_ptr<c10d::Store>& store, int rank, int size,
                                                   std::chrono::milliseconds timeout, std::size_t slot_bytes)
    : c10d::ProcessGroup(rank, size), timeout_(timeout), slot_bytes_(slot_bytes) {
  if (size < 2) throw std::invalid_argument(fmt::format("shared memory: a world of {} (at least 2)", size));
  if (slot_bytes_ == 0 || slot_bytes_ % kLine != 0)
    throw std::invalid_argument(
        fmt::format("shared memory: a slot of {} bytes (a multiple of {})", slot_bytes_, kLine));
  mapped_bytes_ = header_bytes(size) + 2 * slot_bytes_ * static_cast<std::size_t>(size);
  std::string name;
  int fd = -1;
  const auto fail = [&](const std::string& doing) {
    const std::string cause = std::strerror(errno);
    if (fd >= 0) close(fd);
    if (rank == 0 && !name.empty()) shm_unlink(name.c_str());
    throw std::runtime_error(
        fmt::format("shared memory: cannot {} {} ({} bytes): {}", doing, name, mapped_bytes_, cause));
  };
  if (rank == 0) {
    name = fmt::format("/ragrasp-{}-{:016x}", getpid(), std::random_device{}() * 0x9e3779b97f4a7c15ull);
    fd = shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR, 0600);
    if (fd < 0) fail("create");
    // Reserved now, so that a full /dev/shm is an error here and not a SIGBUS in the middle of a step.
    if (const int e = posix_fallocate(fd, 0, static_cast<off_t>(mapped_bytes_)); e != 0) {
      errno = e;
      fail("reserve");
    }
  } else {
    const std::vector<std::uint8_t> value = store->get(kSegmentKey);
    name.assign(value.begin(), value.end());
    fd = shm_open(name.c_str(), O_RDWR, 0);
    if (fd < 0) fail("open");
    struct stat st {};
    if (fstat(fd, &st) != 0) fail("inspect");
    if (static_cast<std::size_t>(st.st_size) != mapped_bytes_) {
      close(fd);
      throw std::runtime_error(fmt::format("shared memory: {} holds {} bytes where a world of {} needs {}", name,
                                           st.st_size, size, mapped_bytes_));
    }
  }
  mapped_ = mmap(nullptr, mapped_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (mapped_ == MAP_FAILED) {
    mapped_ = nullptr;
    fail("map");
  }
  close(fd);
  if (rank == 0) {
    *header_of(mapped_) = Header{kMagic, static_cast<std::uint64_t>(size), slot_bytes_};
    for (int r = 0; r < size; ++r) new (state_of(mapped_, r)) RankState();
    store->set(kSegmentKey, std::vector<std::uint8_t>(name.begin(), name.end()));
  } else if (const Header* h = header_of(mapped_);
             h->magic != kMagic || h->world != static_cast<std::uint64_t>(size) || h->slot_bytes != slot_bytes_) {
    munmap(mapped_, mapped_bytes_);
    mapped_ = nullptr;
    throw std::runtime_error(fmt::format("shared memory: {} belongs to another job (not a world of {})", name, size));
  }
  state_of(mapped_, rank)->pid.store(getpid());
  try {
    arrive_and_wait("joining");
  } catch (...) {
    if (rank == 0) shm_unlink(name.c_str());
    munmap(mapped_, mapped_bytes_);
    mapped_ = nullptr;
    throw;
  }
  // Every rank holds its mapping: the name is no longer needed, and a crash later leaves nothing behind.
  if (rank == 0) shm_unlink(name.c_str());
  init();
}

SharedMemoryProcessGroup::~SharedMemoryProcessGroup() {
  if (mapped_ != nullptr) munmap(mapped_, mapped_bytes_);
}

void SharedMemoryProcessGroup::arrive_and_wait(const char* what) {
  using Clock = std::chrono::steady_clock;
  const std::uint64_t generation = ++generation_;
  state_of(mapped_, rank_)->arrived.store(generation, std::memory_order_release);
  const auto start = Clock::now();
  auto next_check = start + std::chrono::milliseconds(100);
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    RankState* peer = state_of(mapped_, r);
    for (std::uint32_t spins = 0; peer->arrived.load(std::memory_order_acquire) < generation; ++spins) {
      // A peer at most a few microseconds behind (the usual case: the ranks run the same step) is met by
      // spinning; one that is computing is waited for without holding the core its loader threads may need.
      if (spins < 256)
        cpu_relax();
      else if (spins < 4096)
        sched_yield();
      else
        std::this_thread::sleep_for(std::chrono::microseconds(50));
      if ((spins & 255) != 255) continue;
      const auto now = Clock::now();
      if (now < next_check) continue;
      next_check = now + std::chrono::milliseconds(100);
      const std::int64_t pid = peer->pid.load();
      if (pid > 0 && process_exited(pid))
        throw std::runtime_error(fmt::format("shared memory: {}: rank {} (pid {}) has exited", what, r, pid));
      if (now - start > timeout_)
        throw std::runtime_error(fmt::format("shared memory: {}: rank {} did not arrive within {:g} s", what, r,
                                             std::chrono::duration<double>(timeout_).count()));
    }
  }
}

void SharedMemoryProcessGroup::in_chunks(std::vector<at::Tensor>& tensors, const char* collective,
                                         const ChunkFn& chunk) {
  if (tensors.size() != 1)
    throw std::invalid_argument(
        fmt::format("shared memory: {} takes one tensor per rank, not {}", collective, tensors.size()));
  at::Tensor& t = tensors[0];
  if (!t.device().is_cpu())
    throw std::invalid_argument(
        fmt::format("shared memory: {} of a {} tensor (CPU only)", collective, t.device().str()));
  at::Tensor flat = t.is_contiguous() ? t : t.contiguous();
  const auto element = static_cast<std::int64_t>(flat.element_size());
  const std::int64_t n = flat.numel(), per_chunk = static_cast<std::int64_t>(slot_bytes_) / element;
  auto* data = static_cast<std::uint8_t*>(flat.data_ptr());
  for (std::int64_t begin = 0; begin < n; begin += per_chunk)
    chunk(data + begin * element, std::min(per_chunk, n - begin), flat.scalar_type());
  if (!flat.is_same(t)) t.copy_(flat);
}

c10::intrusive_ptr<c10d::Work> SharedMemoryProcessGroup::allreduce(std::vector<at::Tensor>& tensors,
                                                                   const c10d::AllreduceOptions& options) {
  if (options.reduceOp != c10d::ReduceOp::SUM)
    throw std::invalid_argument("shared memory: allreduce sums (no other reduction)");
  in_chunks(tensors, "allreduce", [&](std::uint8_t* data, std::int64_t len, at::ScalarType type) {
    const auto options_of = at::TensorOptions().dtype(type);
    std::memcpy(slot(rank_, generation_ + 1), data, static_cast<std::size_t>(len) * at::elementSize(type));
    arrive_and_wait("allreduce");
    // The sum over the slots in rank order, so that every rank computes the same bits.
    const auto from = [&](int r) { return at::from_blob(slot(r, generation_), {len}, options_of); };
    at::Tensor sum = at::from_blob(data, {len}, options_of);
    at::add_out(sum, from(0), from(1));
    for (int r = 2; r < size_; ++r) sum.add_(from(r));
  });
  return completed(tensors);
}

c10::intrusive_ptr<c10d::Work> SharedMemoryProcessGroup::broadcast(std::vector<at::Tensor>& tensors,
                                                                   const c10d::BroadcastOptions& options) {
  if (options.rootRank < 0 || options.rootRank >= size_ || options.rootTensor != 0)
    throw std::invalid_argument(fmt::format("shared memory: broadcast from rank {} of {}", options.rootRank, size_));
  const int root = static_cast<int>(options.rootRank);
  in_chunks(tensors, "broadcast", [&](std::uint8_t* data, std::int64_t len, at::ScalarType type) {
    const auto bytes = static_cast<std::size_t>(len) * at::elementSize(type);
    if (rank_ == root) std::memcpy(slot(root, generation_ + 1), data, bytes);
    arrive_and_wait("broadcast");
    if (rank_ != root) std::memcpy(data, slot(root, generation_), bytes);
  });
  return completed(tensors);
}

c10::intrusive_ptr<c10d::Work> SharedMemoryProcessGroup::barrier(const c10d::BarrierOptions&) {
  arrive_and_wait("barrier");
  return completed({});
}

}  // namespace ragrasp
