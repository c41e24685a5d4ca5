// Data-parallel training on c10d (one machine: Gloo's loopback and shared memory): where a rank stands, the
// collectives through each backend, the sharded batches, two ranks taking the steps of one process, and the CLI:
// a 2-rank run writes one run folder, a killed rank stops the other with a message that names it, and the run
// resumes on one rank.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "cli_runner.h"
#include "datasets/prepare.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/distributed.h"
#include "ragrasp/runtime/launcher.h"
#include "ragrasp/train/train_step.h"
#include "test_support.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

// Sets environment variables for one test and restores the previous values after it.
class ScopedEnv {
 public:
  explicit ScopedEnv(std::map<std::string, std::string> values) {
    for (const char* name :
         {"WORLD_SIZE", "RANK", "LOCAL_RANK", "LOCAL_WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT", "SLURM_NTASKS",
          "SLURM_PROCID", "SLURM_LOCALID", "SLURM_NTASKS_PER_NODE", "SLURM_TASKS_PER_NODE", "SLURM_NODEID"}) {
      if (const char* v = std::getenv(name)) saved_[name] = v;
      unsetenv(name);
    }
    for (const auto& [k, v] : values) setenv(k.c_str(), v.c_str(), 1);
    set_ = std::move(values);
  }
  ~ScopedEnv() {
    for (const auto& [k, v] : set_) unsetenv(k.c_str());
    for (const auto& [k, v] : saved_) setenv(k.c_str(), v.c_str(), 1);
  }

 private:
  std::map<std::string, std::string> saved_, set_;
};

TEST(DistributedPlace, ReadsTorchrunsAndSlurmsVariables) {
  {
    ScopedEnv env({});
    EXPECT_FALSE(rank_place_from_environment().has_value());
  }
  {
    ScopedEnv env({{"WORLD_SIZE", "4"},
                   {"RANK", "3"},
                   {"LOCAL_RANK", "1"},
                   {"LOCAL_WORLD_SIZE", "2"},
                   {"MASTER_ADDR", "node7"},
                   {"MASTER_PORT", "1234"}});
    const RankPlace p = *rank_place_from_environment();
    EXPECT_EQ(p.rank, 3);
    EXPECT_EQ(p.world_size, 4);
    EXPECT_EQ(p.local_rank, 1);
    EXPECT_EQ(p.local_world_size, 2);
    EXPECT_EQ(p.master_addr, "node7");
    EXPECT_EQ(p.master_port, 1234);
  }
  {
    ScopedEnv env({{"SLURM_NTASKS", "6"},
                   {"SLURM_PROCID", "4"},
                   {"SLURM_LOCALID", "1"},
                   {"SLURM_NTASKS_PER_NODE", "3(x2)"},
                   {"MASTER_ADDR", "head"}});
    const RankPlace p = *rank_place_from_environment();
    EXPECT_EQ(p.rank, 4);
    EXPECT_EQ(p.world_size, 6);
    EXPECT_EQ(p.local_rank, 1);
    EXPECT_EQ(p.local_world_size, 3);
    EXPECT_EQ(p.master_port, kDefaultMasterPort);
  }
  {
    // srun -n 2 on one node sets no SLURM_NTASKS_PER_NODE; SLURM_TASKS_PER_NODE gives each node's share.
    ScopedEnv env(
        {{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "1"}, {"SLURM_LOCALID", "1"}, {"SLURM_TASKS_PER_NODE", "2"}});
    const RankPlace p = *rank_place_from_environment();
    EXPECT_EQ(p.local_rank, 1);
    EXPECT_EQ(p.local_world_size, 2);
  }
  {
    // An uneven allocation: the third node of "2(x2),1" holds one task.
    ScopedEnv env({{"SLURM_NTASKS", "5"},
                   {"SLURM_PROCID", "4"},
                   {"SLURM_LOCALID", "0"},
                   {"SLURM_NODEID", "2"},
                   {"SLURM_TASKS_PER_NODE", "2(x2),1"}});
    EXPECT_EQ(rank_place_from_environment()->local_world_size, 1);
  }
  {
    // A launcher of one process a machine (or pod) sets no LOCAL_RANK or LOCAL_WORLD_SIZE: the rank is its
    // machine's only one, so that the ranks do not take each other for neighbours.
    ScopedEnv env({{"WORLD_SIZE", "2"}, {"RANK", "1"}, {"MASTER_ADDR", "node0"}});
    const RankPlace p = *rank_place_from_environment();
    EXPECT_EQ(p.local_rank, 0);
    EXPECT_EQ(p.local_world_size, 1);
  }
  {
    ScopedEnv env({{"WORLD_SIZE", "1"}, {"RANK", "0"}});
    EXPECT_FALSE(rank_place_from_environment().has_value());  // a world of one is no job
  }
  const std::vector<std::pair<std::map<std::string, std::string>, std::string>> bad{
      {{{"WORLD_SIZE", "2"}, {"RANK", "2"}}, "RANK=2"},
      {{{"WORLD_SIZE", "two"}, {"RANK", "0"}}, "WORLD_SIZE=two"},
      {{{"WORLD_SIZE", "2"}}, "RANK is not"},
      {{{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "0"}, {"SLURM_NTASKS_PER_NODE", "two"}}, "SLURM_NTASKS_PER_NODE=two"},
      {{{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "0"}, {"SLURM_NTASKS_PER_NODE", "0(x2)"}},
       "SLURM_NTASKS_PER_NODE=0(x2)"},
      {{{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "0"}, {"SLURM_TASKS_PER_NODE", "2(x2"}}, "SLURM_TASKS_PER_NODE=2(x2"},
      {{{"SLURM_NTASKS", "4"}, {"SLURM_PROCID", "3"}, {"SLURM_NODEID", "2"}, {"SLURM_TASKS_PER_NODE", "2(x2)"}},
       "lists 2 nodes, and this is node 2"},
      {{{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "1"}, {"SLURM_LOCALID", "1"}, {"SLURM_TASKS_PER_NODE", "1(x2)"}},
       "SLURM_LOCALID 1 is not below"},
      {{{"WORLD_SIZE", "2"}, {"RANK", "1"}, {"LOCAL_RANK", "1"}}, "LOCAL_RANK 1 is not below LOCAL_WORLD_SIZE 1"}};
  for (const auto& [values, named] : bad) {
    ScopedEnv env(values);
    try {
      rank_place_from_environment();
      ADD_FAILURE() << "accepted " << named;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << e.what();
    }
  }
}

// Runs `body(rank, group)` on `world` threads, each a rank of one loopback job whose collectives go through
// `backend`.
template <class Body>
void run_ranks(int world, Body body, CollectiveBackend backend = CollectiveBackend::kAuto) {
  const int port = free_local_port();
  std::vector<std::thread> threads;
  std::vector<std::string> errors(world);
  for (int r = 0; r < world; ++r)
    threads.emplace_back([&, r] {
      try {
        RankPlace place;
        place.rank = r, place.world_size = world, place.local_rank = r, place.local_world_size = world;
        place.master_port = port;
        body(r, ProcessGroup::join(place, std::chrono::seconds(30), torch::kCPU, backend));
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  for (int r = 0; r < world; ++r) EXPECT_EQ(errors[r], "") << "rank " << r;
}

// Every collective the trainer uses, through each backend; auto picks shared memory for ranks on one machine.
class EachBackend : public ::testing::TestWithParam<CollectiveBackend> {};
INSTANTIATE_TEST_SUITE_P(Backends, EachBackend,
                         ::testing::Values(CollectiveBackend::kGloo, CollectiveBackend::kSharedMemory),
                         [](const auto& info) {
                           return info.param == CollectiveBackend::kGloo ? "Gloo" : "SharedMemory";
                         });

TEST_P(EachBackend, AllReducesBroadcastsAndShares) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  std::vector<torch::Tensor> sums(2), sent(2), counts(2);
  std::vector<std::string> shared(2), backends(2);
  run_ranks(
      2,
      [&](int r, std::shared_ptr<ProcessGroup> group) {
        backends[r] = group->c10d_group()->getBackendName();
        auto a = torch::full({3}, r + 1.0), b = torch::full({2, 2}, 10.0 * (r + 1));
        auto c = torch::tensor({std::int64_t(r + 5)});
        group->all_reduce_sum({a, b, c}, "test sum");  // two dtypes, three tensors
        sums[r] = torch::cat({a, b.reshape(-1)});
        counts[r] = c;
        auto w = torch::full({4}, r == 0 ? 7.0 : -1.0);
        group->broadcast_from_rank0({w}, "test broadcast");
        sent[r] = w;
        shared[r] = group->share_from_rank0("folder", r == 0 ? "runs/x" : "");
        group->barrier("test barrier");
      },
      GetParam());
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(backends[r], name_of(GetParam()));
    EXPECT_TRUE(torch::equal(sums[r], torch::tensor({3.0, 3.0, 3.0, 30.0, 30.0, 30.0, 30.0}).to(torch::kFloat)))
        << sums[r];
    EXPECT_EQ(counts[r].item<std::int64_t>(), 11);
    EXPECT_TRUE(torch::equal(sent[r], torch::full({4}, 7.0)));
    EXPECT_EQ(shared[r], "runs/x");
  }
}

TEST(DistributedGroup, NoRankZeroMeansAClearErrorNamingTheMaster) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  RankPlace place;
  place.rank = 1, place.world_size = 2, place.local_rank = 1, place.local_world_size = 2;
  place.master_port = free_local_port();
  try {
    ProcessGroup::join(place, std::chrono::seconds(5));
    ADD_FAILURE() << "joined a job without a master";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot reach the master at 127.0.0.1:"), std::string::npos) << e.what();
  }
}

TEST(DistributedGroup, SharedMemoryIsRefusedForAJobAcrossMachines) {
  // Without Gloo, join() refuses every job before it looks at the backend.
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  RankPlace place;
  place.rank = 0, place.world_size = 4, place.local_rank = 0, place.local_world_size = 2;
  place.master_port = free_local_port();
  try {
    ProcessGroup::join(place, std::chrono::seconds(5), torch::kCPU, CollectiveBackend::kSharedMemory);
    ADD_FAILURE() << "shared memory across machines";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0 of 4: shared memory carries the collectives of CPU ranks on one "
                                         "machine, and this job has 2 of its 4 ranks here"),
              std::string::npos)
        << e.what();
  }
}

TEST(DistributedGroup, APortInUseIsNamed) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  // A first job's rank 0 holds the port while a second job's rank 0 tries it.
  const int port = free_local_port();
  std::thread first([&] {
    RankPlace place;
    place.world_size = 2, place.local_world_size = 2, place.master_port = port;
    try {
      ProcessGroup::join(place, std::chrono::seconds(6));
    } catch (const DistributedError&) {  // its peer never comes
    }
  });
  std::this_thread::sleep_for(std::chrono::seconds(1));
  RankPlace place;
  place.world_size = 2, place.local_world_size = 2, place.master_port = port;
  try {
    ProcessGroup::join(place, std::chrono::seconds(5));
    ADD_FAILURE() << "two masters on one port";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("the port is in use"), std::string::npos) << e.what();
  }
  first.join();
}

std::vector<PreparedSample> tiny_train_samples() {
  return load_prepared(testing::TinyTrainingSet::get().prepared).train;
}

TEST(DataParallelBatches, ShardsSplitEveryGlobalBatchInOrder) {
  const auto samples = tiny_train_samples();  // 8 training images: batches of 3, 3, 2
  ASSERT_EQ(samples.size(), 8u);
  auto collect = [&](int shard, int shards, int epoch) {
    BatchOptions o;
    o.batch_size = 3, o.seed = 9, o.shard = shard, o.shards = shards;
    GraspBatches batches(samples, o);
    std::vector<Batch> out;
    batches.start_epoch(epoch);
    while (auto b = batches.next()) out.push_back(std::move(*b));
    return out;
  };
  for (int epoch : {1, 2}) {
    const auto whole = collect(0, 1, epoch);
    for (int shards : {2, 3}) {
      std::vector<std::vector<Batch>> parts;
      for (int s = 0; s < shards; ++s) parts.push_back(collect(s, shards, epoch));
      for (std::size_t b = 0; b < whole.size(); ++b) {
        std::vector<std::size_t> joined;
        torch::Tensor images;
        for (int s = 0; s < shards; ++s) {
          const Batch& part = parts[s][b];
          if (!part.counted) {
            EXPECT_EQ(part.indices.size(), 1u);  // a stand-in, the batch's first image
            EXPECT_EQ(part.indices[0], whole[b].indices[0]);
            continue;
          }
          joined.insert(joined.end(), part.indices.begin(), part.indices.end());
          images = images.defined() ? torch::cat({images, part.images}) : part.images;
        }
        EXPECT_EQ(joined, whole[b].indices) << "epoch " << epoch << ", " << shards << " shards, batch " << b;
        EXPECT_TRUE(torch::equal(images, whole[b].images));  // the same augmentation, whatever the split
      }
    }
  }
}

// Two ranks, each given the same two images A and B, take the steps one process takes: their global batch is
// A, B, A, B, whose loss and gradient are those of A, B (means over duplicates), and one process on A, B runs the
// same kernels as each rank, so any difference is the data-parallel machinery's: the loss dividing by the global
// batch's counts, the Reducer's average scaled back to the sum, rank 0's broadcast (rank 1 starts from other
// weights). BatchNorm agrees too: each rank's batch has the global batch's statistics. The ranking term is on, so
// its mean too must divide by the global batch's images.
TEST_P(EachBackend, TwoRanksTakeTheStepsOfOneProcess) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  torch::set_num_threads(1);
  Config config =
      load_config(testing::tiny_config(testing::TinyTrainingSet::get().root + "/dp-steps", 1, "  dropout: 0.0\n"));
  config.train.loss.rank = 0.5;
  BatchOptions o;
  o.batch_size = 2, o.shuffle = false;
  GraspBatches pairs(tiny_train_samples(), o);
  pairs.start_epoch(1);
  const Batch two = *pairs.next();
  constexpr int kSteps = 3;
  auto build = [&](std::uint64_t seed) {
    torch::manual_seed(seed);
    return build_model(config.model);
  };
  auto gradients = [](models::GraspNet& net) {
    std::vector<torch::Tensor> g;
    for (const torch::Tensor& p : net->parameters())
      g.push_back(p.grad().defined() ? p.grad().clone() : torch::Tensor());
    return g;
  };
  models::GraspNet alone = build(1);
  std::vector<models::GraspNet> ranks{build(1), build(2)};
  std::vector<double> alone_losses, rank_losses(kSteps);
  std::vector<torch::Tensor> alone_grads;
  std::vector<std::vector<torch::Tensor>> rank_grads(2);
  {
    TrainStep step(config, alone, nullptr, torch::kCPU, kSteps);
    alone->train();
    for (int s = 0; s < kSteps; ++s) {
      alone_losses.push_back(step.run(two, 1, s).total);
      if (s == 0) alone_grads = gradients(alone);
    }
  }
  run_ranks(
      2,
      [&](int r, std::shared_ptr<ProcessGroup> group) {
        TrainStep step(config, ranks[r], nullptr, torch::kCPU, kSteps, group);
        ranks[r]->train();
        for (int s = 0; s < kSteps; ++s) {
          const StepLosses l = step.run(two, 1, s);
          if (r == 0) rank_losses[s] = l.total;
          if (s == 0) rank_grads[r] = gradients(ranks[r]);
          EXPECT_EQ(l.images, 4);
        }
      },
      GetParam());
  for (int s = 0; s < kSteps; ++s) EXPECT_NEAR(rank_losses[s], alone_losses[s], 1e-6 * alone_losses[s]) << s;
  for (int r = 0; r < 2; ++r) {
    ASSERT_EQ(rank_grads[r].size(), alone_grads.size());
    double worst = 0, largest = 0;
    for (std::size_t i = 0; i < alone_grads.size(); ++i) {
      ASSERT_EQ(rank_grads[r][i].defined(), alone_grads[i].defined()) << i;
      if (!alone_grads[i].defined()) continue;
      largest = std::max(largest, alone_grads[i].abs().max().item<double>());
      worst = std::max(worst, (rank_grads[r][i] - alone_grads[i]).abs().max().item<double>());
    }
    EXPECT_LT(worst, 1e-6 * largest) << "rank " << r << ": first step's gradients";
  }
  const auto reference = alone->named_parameters();
  for (int r = 0; r < 2; ++r) {
    const auto params = ranks[r]->named_parameters();
    double worst = 0;
    for (const auto& item : reference)
      worst = std::max(worst, (params[item.key()] - item.value()).abs().max().item<double>());
    EXPECT_LT(worst, 1e-5) << "rank " << r << ": weights after " << kSteps << " steps";
  }
}

// The first image of `batch` alone, or its second.
Batch one_of(const Batch& batch, std::size_t i) {
  Batch one;
  one.images = batch.images.narrow(0, static_cast<int64_t>(i), 1);
  one.labels = {batch.labels[i]};
  one.centre_offsets = {batch.centre_offsets[i]};
  one.indices = {batch.indices[i]};
  return one;
}

// The gradients of the first step of `ranks` ranks given `shares` against one process given `whole`, relative
// to the largest gradient, and rank 0's BatchNorm statistics after it against the process's, relative to the
// largest statistic.
struct FirstStep {
  double gradient_difference = 0, statistics_difference = 0, loss_difference = 0;
};

FirstStep compare_first_step(const Config& config, const Batch& whole, const std::vector<Batch>& shares) {
  const auto world = static_cast<int>(shares.size());
  auto build = [&] {
    torch::manual_seed(1);
    return build_model(config.model);
  };
  auto grads_and_stats = [](models::GraspNet& net) {
    std::vector<torch::Tensor> out;
    for (const torch::Tensor& p : net->parameters())
      if (p.grad().defined()) out.push_back(p.grad().reshape(-1));
    torch::Tensor stats;
    for (const auto& b : net->named_buffers())
      if (b.key().find("running_") != std::string::npos)
        stats = stats.defined() ? torch::cat({stats, b.value().reshape(-1)}) : b.value().reshape(-1);
    return std::make_pair(torch::cat(out), stats);
  };
  models::GraspNet alone = build();
  alone->train();
  double alone_loss = TrainStep(config, alone, nullptr, torch::kCPU, 1).run(whole, 1, 0).total;
  const auto [alone_grads, alone_stats] = grads_and_stats(alone);
  std::vector<models::GraspNet> nets;
  for (int r = 0; r < world; ++r) nets.push_back(build());
  std::vector<torch::Tensor> grads(world), stats(world);
  double rank_loss = 0;
  run_ranks(world, [&](int r, std::shared_ptr<ProcessGroup> group) {
    TrainStep step(config, nets[r], nullptr, torch::kCPU, 1, group);
    nets[r]->train();
    const double loss = step.run(shares[r], 1, 0).total;
    if (r == 0) rank_loss = loss;
    std::tie(grads[r], stats[r]) = grads_and_stats(nets[r]);
  });
  FirstStep out;
  out.loss_difference = std::abs(rank_loss - alone_loss) / alone_loss;
  out.gradient_difference =
      (grads[0] - alone_grads).abs().max().item<double>() / alone_grads.abs().max().item<double>();
  out.statistics_difference =
      (stats[0] - alone_stats).abs().max().item<double>() / alone_stats.abs().max().item<double>();
  return out;
}

// With train.sync_batchnorm, two ranks given one image each normalise with the statistics of both, as one
// process given the two does; without it, each rank's BatchNorm sees only its image and the step differs.
TEST(DataParallel, SynchronisedBatchNormSeesTheWholeGlobalBatch) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  torch::set_num_threads(1);
  const std::string root = testing::TinyTrainingSet::get().root;
  const std::string synced = testing::tiny_config(root + "/dp-syncbn", 1, "  dropout: 0.0\n");
  std::ofstream(synced, std::ios::app) << "  sync_batchnorm: true\n";
  const std::string plain = testing::tiny_config(root + "/dp-plainbn", 1, "  dropout: 0.0\n");
  BatchOptions o;
  o.batch_size = 2, o.shuffle = false;
  GraspBatches pairs(tiny_train_samples(), o);
  pairs.start_epoch(1);
  const Batch two = *pairs.next();
  const std::vector<Batch> ones{one_of(two, 0), one_of(two, 1)};
  const FirstStep with = compare_first_step(load_config(synced), two, ones);
  // Rounding apart: the statistics of the whole batch, reduced by the process's fused BatchNorm + SiLU
  // (models/batch_norm_silu.h) or LibTorch's BatchNorm, against the sums of the ranks' shares; BatchNorm over
  // the few values a channel of two 64 px images holds at the deep layers amplifies the rounding.
  EXPECT_LT(with.loss_difference, 3e-5);
  EXPECT_LT(with.gradient_difference, 1e-3);
  EXPECT_LT(with.statistics_difference, 1e-4);
  const FirstStep without = compare_first_step(load_config(plain), two, ones);
  EXPECT_GT(without.loss_difference, 1e-3);
  EXPECT_GT(without.gradient_difference, 1e-2);
}

// --- the CLI ---

struct Job {
  std::string root, config;
};

Job tiny_job(const std::string& name, int epochs, const std::string& model_keys = "") {
  Job j;
  j.root = testing::TinyTrainingSet::get().root + "/" + name;
  fs::remove_all(j.root);
  j.config = testing::tiny_config(j.root, epochs, model_keys);
  return j;
}

std::string data_flags() {
  return "--data '" + testing::TinyTrainingSet::get().prepared + "' --train-limit 3 --test-limit 1 --detections 0";
}

TEST(DataParallelCli, TwoRanksWriteOneRunFolder) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  const Job job = tiny_job("dp-cli", 1, "  flip_average: true\n");
  const auto run = test::run_ragrasp("train '" + job.config + "' " + data_flags() + " --nproc-per-node 2 --out '" +
                                     job.root + "/runs'");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("2 data-parallel ranks (c10d shared-memory)"), std::string::npos) << run.output;
  // Rank 1 prints nothing but errors: the summary appears once.
  const auto first = run.output.find("train: 1 epochs");
  ASSERT_NE(first, std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("train: 1 epochs", first + 1), std::string::npos) << run.output;
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(job.root + "/runs")) runs.push_back(e.path());
  ASSERT_EQ(runs.size(), 1u);
  for (const char* file : {"config.yaml", "epochs.csv", "last.ckpt", "best.ckpt", "results.md", "results.json"})
    EXPECT_TRUE(fs::is_regular_file(runs[0] / file)) << file;
  const auto results = test::read_json_file((runs[0] / "results.json").string());
  EXPECT_EQ(results["training"]["ranks"], 2);
  // The pooled scores keep their subsets: the mean row is SSS's and NSS's, as in one process.
  EXPECT_NE(run.output.find("| validation NSS"), std::string::npos) << run.output;
  EXPECT_EQ(results["sss"]["images"].get<int>() + results["nss"]["images"].get<int>(),
            results["overall"]["images"].get<int>());
  EXPECT_GT(results["sss"]["images"].get<int>(), 0);
  // The flip-averaged figure and the one-pass figure beside it, both pooled over the ranks.
  EXPECT_EQ(results["flip_average"], true);
  EXPECT_EQ(results["single_pass"]["overall"]["images"], results["overall"]["images"]);
  EXPECT_EQ(results["single_pass"]["sss"]["images"], results["sss"]["images"]);
}

TEST(DataParallelCli, AnOutsideLauncherAndNprocPerNodeDoNotMix) {
  const auto run = test::run_ragrasp("train x.yaml --nproc-per-node 2", "WORLD_SIZE=2 RANK=0");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("an outside launcher starts the ranks"), std::string::npos) << run.output;
}

// Starts one rank of a 2-rank job as an outside launcher would; its output goes to `log`.
pid_t start_rank(int rank, int port, const std::string& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setenv("RANK", std::to_string(rank).c_str(), 1);
    setenv("WORLD_SIZE", "2", 1);
    setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
    setenv("LOCAL_WORLD_SIZE", "2", 1);
    setenv("MASTER_ADDR", "127.0.0.1", 1);
    setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    const std::string command = "exec '" + std::string(RAGRASP_BINARY) + "' " + args + " > '" + log + "' 2>&1";
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Ranks started with different configs stop before training, each saying which rank differs.
TEST(DataParallelCli, RanksWithDifferentConfigsStopBeforeTraining) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  const Job a = tiny_job("dp-mismatch-a", 1), b = tiny_job("dp-mismatch-b", 2);
  const int port = free_local_port();
  const auto args = [&](const Job& j) {
    return "train '" + j.config + "' " + data_flags() + " --out '" + j.root + "/runs' --dist-timeout 20 --threads 1";
  };
  const pid_t rank0 = start_rank(0, port, args(a), a.root + "/rank0.log");
  const pid_t rank1 = start_rank(1, port, args(b), b.root + "/rank1.log");
  int status0 = 0, status1 = 0;
  waitpid(rank0, &status0, 0);
  waitpid(rank1, &status1, 0);
  for (const auto& [status, log] : {std::pair{status0, test::read_file(a.root + "/rank0.log")},
                                    std::pair{status1, test::read_file(b.root + "/rank1.log")}}) {
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << log;
    EXPECT_NE(log.find("the config or data of rank(s) 1 differ from rank 0's"), std::string::npos) << log;
    EXPECT_EQ(log.find("epoch 1/"), std::string::npos) << log;
  }
}

// Rank 1 is killed once the first epoch is complete; rank 0 stops within the timeout and names it, last.ckpt
// is intact, and one rank resumes the run to its end.
TEST(DataParallelCli, AKilledRankStopsTheOtherAndTheRunResumesOnOneRank) {
  if (!distributed_available()) GTEST_SKIP() << kNoDistributedBackend;
  const Job job = tiny_job("dp-kill", 40);
  const std::string runs = job.root + "/runs";
  const std::string args =
      "train '" + job.config + "' " + data_flags() + " --out '" + runs + "' --dist-timeout 10 --threads 1";
  const int port = free_local_port();
  const pid_t rank0 = start_rank(0, port, args, job.root + "/rank0.log");
  const pid_t rank1 = start_rank(1, port, args, job.root + "/rank1.log");
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(3);
  std::string dir;
  while (std::chrono::steady_clock::now() < give_up) {
    if (fs::is_directory(runs))
      for (const auto& e : fs::directory_iterator(runs))
        if (fs::exists(e.path() / "last.ckpt")) dir = e.path().string();
    if (!dir.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (dir.empty()) kill(rank0, SIGKILL), kill(rank1, SIGKILL);
  ASSERT_FALSE(dir.empty()) << test::read_file(job.root + "/rank0.log");
  kill(rank1, SIGKILL);
  int status = 0;
  waitpid(rank1, &status, 0);
  waitpid(rank0, &status, 0);  // rank 0 stops by itself; were it to hang, ctest's timeout would say so
  const std::string log = test::read_file(job.root + "/rank0.log");
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << log;
  EXPECT_NE(log.find("rank 0 of 2: "), std::string::npos) << log;
  EXPECT_NE(log.find("rank 1 (it had completed"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped answering"), std::string::npos) << log;
  const CheckpointMeta meta = read_checkpoint_meta(dir + "/last.ckpt");
  ASSERT_GE(meta.epoch, 1);
  const int target = meta.epoch + 1;
  const auto resumed =
      test::run_ragrasp("train --resume '" + dir + "' --epochs " + std::to_string(target) + " --threads 1");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed"), std::string::npos) << resumed.output;
  EXPECT_EQ(read_checkpoint_meta(dir + "/last.ckpt").epoch, target);
}

}  // namespace
}  // namespace ragrasp
