#pragma once
// A c10d process group for ranks on one machine that meet in a POSIX shared-memory segment instead of Gloo's
// TCP loopback. Gloo copies every gradient bucket through sockets and its own threads, on the cores that
// compute; here a collective is one barrier per chunk: each rank writes its chunk into its slot, meets the
// others, and reads (a broadcast) or sums (an all-reduce, over the slots in rank order, so that every rank holds
// the same bits) what they wrote. Each rank has two slots, used by alternate barriers: a rank that writes the
// next chunk while a slower peer still reads this one writes the other slot, and it cannot get two barriers
// ahead. A barrier spins briefly, then yields, then sleeps, and gives up with an error that names the missing
// rank once the timeout passes or that rank's process has exited. CPU tensors only; the sum is the only
// reduction.
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#include <torch/csrc/distributed/c10d/Store.hpp>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace ragrasp {

class SharedMemoryProcessGroup : public c10d::ProcessGroup {
 public:
  // A chunk's bytes per rank (a rank has two slots of it): collectives on larger tensors go through in chunks.
  static constexpr std::size_t kDefaultSlotBytes = 8u << 20;

  // Rank 0 creates the segment and names it in `store`; the others open it; all wait for each other within
  // `timeout`, which bounds every later wait too. The segment's name is removed once every rank has opened it,
  // so nothing outlives the job.
  SharedMemoryProcessGroup(const c10::intrusive_ptr<c10d::Store>& store, int rank, int size,
                           std::chrono::milliseconds timeout, std::size_t slot_bytes = kDefaultSlotBytes);
  ~SharedMemoryProcessGroup() override;

  const std::string getBackendName() const override { return "shared-memory"; }

  c10::intrusive_ptr<c10d::Work> broadcast(std::vector<at::Tensor>& tensors,
                                           const c10d::BroadcastOptions& options = c10d::BroadcastOptions()) override;
  c10::intrusive_ptr<c10d::Work> allreduce(std::vector<at::Tensor>& tensors,
                                           const c10d::AllreduceOptions& options = c10d::AllreduceOptions()) override;
  c10::intrusive_ptr<c10d::Work> barrier(const c10d::BarrierOptions& options = c10d::BarrierOptions()) override;

 private:
  // `rank`'s slot for the chunk of barrier `generation`.
  std::uint8_t* slot(int rank, std::uint64_t generation) const;
  // Marks this rank's arrival at the next barrier and waits for every other rank's (`what` names it in errors).
  void arrive_and_wait(const char* what);
  // Runs `chunk(data, elements, dtype)` on each slot-sized piece of the collective's one CPU tensor, in order
  // (on a contiguous copy, written back, where the tensor is not contiguous).
  using ChunkFn = std::function<void(std::uint8_t* data, std::int64_t elements, at::ScalarType type)>;
  void in_chunks(std::vector<at::Tensor>& tensors, const char* collective, const ChunkFn& chunk);

  std::chrono::milliseconds timeout_;
  std::size_t slot_bytes_;
  std::size_t mapped_bytes_ = 0;
  void* mapped_ = nullptr;
  std::uint64_t generation_ = 0;  // barriers this rank has arrived at
};

}  // namespace ragrasp
