// The shared-memory process group on its own: sums and broadcasts of every dtype the trainer sends, across
// chunk boundaries and for non-contiguous tensors, the same bits on every rank, and the two ways a peer goes
// missing (it never comes; its process exits), each an error within the timeout that names the rank.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/HashStore.hpp>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "ragrasp/runtime/shared_memory_group.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

// Runs `body(rank, group)` on `world` threads sharing one in-process store, with slots of `slot_bytes`.
template <class Body>
void run_ranks(int world, std::size_t slot_bytes, Body body) {
  auto store = c10::make_intrusive<c10d::HashStore>();
  store->setTimeout(std::chrono::seconds(20));
  std::vector<std::thread> threads;
  std::vector<std::string> errors(world);
  for (int r = 0; r < world; ++r)
    threads.emplace_back([&, r] {
      try {
        SharedMemoryProcessGroup group(store, r, world, milliseconds(20000), slot_bytes);
        body(r, group);
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  for (int r = 0; r < world; ++r) EXPECT_EQ(errors[r], "") << "rank " << r;
}

// The segments this process has left in /dev/shm.
std::vector<std::string> own_segments() {
  std::vector<std::string> names;
  const std::string prefix = "ragrasp-" + std::to_string(getpid()) + "-";
  for (const auto& e : fs::directory_iterator("/dev/shm"))
    if (e.path().filename().string().rfind(prefix, 0) == 0) names.push_back(e.path().filename());
  return names;
}

TEST(SharedMemoryGroup, SumsAndBroadcastsAcrossChunksForEveryDtype) {
  constexpr int kWorld = 3;
  constexpr std::size_t kSlot = 256;  // 64 floats: the tensors below take several chunks, the last one short
  // Each rank's tensors, drawn before the ranks start (torch's generator is one for all threads).
  std::vector<std::vector<torch::Tensor>> inputs(kWorld);
  for (int r = 0; r < kWorld; ++r) {
    torch::manual_seed(100 + r);
    inputs[r] = {torch::randn({1000}), torch::randn({7, 9}, torch::kDouble),
                 torch::randint(-50, 50, {333}, torch::kLong), torch::randint(-50, 50, {5}, torch::kInt),
                 torch::randn({6, 10}).t()};  // the last not contiguous
  }
  // The expected sums, in the group's order: rank 0's, plus rank 1's, plus rank 2's.
  std::vector<torch::Tensor> expected;
  for (const torch::Tensor& t : inputs[0]) expected.push_back(t.clone());
  for (int r = 1; r < kWorld; ++r)
    for (std::size_t i = 0; i < expected.size(); ++i) expected[i] = expected[i] + inputs[r][i];
  std::vector<torch::Tensor> sent(kWorld);
  run_ranks(kWorld, kSlot, [&](int r, SharedMemoryProcessGroup& group) {
    for (torch::Tensor& t : inputs[r]) {
      std::vector<torch::Tensor> one{t};
      group.allreduce(one)->wait();
    }
    sent[r] = torch::full({130}, r == 1 ? 4.5 : -1.0);
    std::vector<torch::Tensor> one{sent[r]};
    c10d::BroadcastOptions from1;
    from1.rootRank = 1;
    group.broadcast(one, from1)->wait();
    group.barrier()->wait();
  });
  for (int r = 0; r < kWorld; ++r) {
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(inputs[r][i].scalar_type(), expected[i].scalar_type()) << i;
      EXPECT_TRUE(torch::equal(inputs[r][i], expected[i])) << "rank " << r << ", tensor " << i;
    }
    EXPECT_TRUE(torch::equal(sent[r], torch::full({130}, 4.5))) << "rank " << r;
  }
  EXPECT_TRUE(own_segments().empty());
}

TEST(SharedMemoryGroup, AReductionOtherThanTheSumIsRefused) {
  run_ranks(2, 1024, [](int, SharedMemoryProcessGroup& group) {
    std::vector<torch::Tensor> one{torch::ones({4})};
    c10d::AllreduceOptions max;
    max.reduceOp = c10d::ReduceOp::MAX;
    EXPECT_THROW(group.allreduce(one, max), std::invalid_argument);
    std::vector<torch::Tensor> two{torch::ones({4}), torch::ones({4})};
    EXPECT_THROW(group.allreduce(two), std::invalid_argument);
  });
}

TEST(SharedMemoryGroup, APeerThatNeverComesIsNamedAfterTheTimeout) {
  auto store = c10::make_intrusive<c10d::HashStore>();
  const auto start = std::chrono::steady_clock::now();
  try {
    SharedMemoryProcessGroup group(store, 0, 2, milliseconds(1500));
    ADD_FAILURE() << "joined without rank 1";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("joining: rank 1 did not arrive within 1.5 s"), std::string::npos) << e.what();
  }
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(1500));  // the whole timeout, not less
  EXPECT_TRUE(own_segments().empty());                                      // rank 0 removed the segment it had made
}

// Rank 1 is a child process that joins and exits: rank 0's next collective says so at once, not after the
// timeout.
TEST(SharedMemoryGroup, APeerWhoseProcessExitedIsNamed) {
  const std::string path = test::fresh_temp_dir("shm", "exit") + "/store";
  fs::remove(path);
  const pid_t child = fork();
  if (child == 0) {
    try {
      auto store = c10::make_intrusive<c10d::FileStore>(path, 2);
      SharedMemoryProcessGroup group(store, 1, 2, milliseconds(20000));
    } catch (...) {
      _exit(2);
    }
    _exit(0);
  }
  auto store = c10::make_intrusive<c10d::FileStore>(path, 2);
  SharedMemoryProcessGroup group(store, 0, 2, milliseconds(60000));
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::vector<torch::Tensor> one{torch::ones({16})};
  try {
    group.allreduce(one);
    ADD_FAILURE() << "a sum with a rank that has exited";
  } catch (const std::runtime_error& e) {
    // Named as exited, which the timeout's message (60 s away) is not.
    EXPECT_NE(std::string(e.what()).find("allreduce: rank 1 (pid " + std::to_string(child) + ") has exited"),
              std::string::npos)
        << e.what();
    EXPECT_EQ(std::string(e.what()).find("did not arrive"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ragrasp
