#include "ragrasp/train/trainer.h"

#include <fmt/format.h>
#include <fmt/ranges.h>  // fmt::join, there from fmt 11

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <set>

#include "datasets/nbmod_reader.h"
#include "datasets/prepare.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/core/label_weighting.h"
#include "ragrasp/eval/evaluator.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/io/run_split.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/report/progress_bar.h"
#include "ragrasp/report/run_results.h"
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "ragrasp/train/best_epoch.h"
#include "ragrasp/train/data_parallel.h"
#include "ragrasp/train/run_folder.h"
#include "ragrasp/train/train_step.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kConfigComment = "The resolved config of this run: every key, as it trains.";

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// A subset's result, or an empty one when the test split has no image of it.
SweepResult subset_or_empty(const MetricAccumulator& metric, const std::string& code) {
  const auto names = metric.subsets();
  return std::find(names.begin(), names.end(), code) == names.end() ? SweepResult{} : metric.subset(code);
}

// "SSS 50.0% NSS 40.0% mean 45.0%": each subset the split has, then the paper's mean row.
std::string subset_accuracies(const MetricAccumulator& metric) {
  std::string text;
  for (const std::string& name : metric.subsets())
    text += fmt::format("{} {:.1f}% ", name, 100 * metric.subset(name).accuracy());
  return text + fmt::format("mean {:.1f}%", 100 * metric.mean_row().accuracy());
}

// The mean accuracy averaged over the ten thresholds of both sensitivity sweeps (EpochRow::sweeps_acc).
double sweeps_accuracy(const MetricAccumulator& metric) {
  const SweepResult r = metric.mean_row();
  double sum = 0;
  for (std::size_t i = 0; i < r.angle_accuracy.size(); ++i) sum += r.angle_accuracy[i] + r.iou_accuracy[i];
  return sum / (2.0 * r.angle_accuracy.size());
}

// What the epoch line says after the validation scores when the epoch takes best.ckpt.
std::string best_epoch_note(BestEpochChoice choice, int previous_best) {
  switch (choice) {
    case BestEpochChoice::kStays: return "";
    case BestEpochChoice::kHigherMean: return " (best)";
    case BestEpochChoice::kHigherSweeps:
      return fmt::format(" (best: level with epoch {}, ahead over the sensitivity sweeps)", previous_best);
    case BestEpochChoice::kLater:
      return fmt::format(" (best: level with epoch {} over the sensitivity sweeps too, the later kept)", previous_best);
  }
  return "";
}

TestScore test_score(const MetricAccumulator& metric) {
  return {subset_or_empty(metric, "SSS"), subset_or_empty(metric, "NSS"), metric.mean_row(), metric.overall()};
}

// Rank 0 (or a process of its own) writes the run folder; the other ranks only compute.
bool writes_run_folder(const TrainSettings& settings) { return !settings.group || settings.group->rank() == 0; }

// One run in memory: what it trains on, its model and optimiser, and its history.
class TrainingRun {
 public:
  // Checks the data and builds the model; nothing is written until start() or restore().
  TrainingRun(Config config, RunRecord record, const TrainSettings& settings, bool new_run)
      : config_(std::move(config)),
        record_(std::move(record)),
        settings_(settings),
        log_(settings.log ? *settings.log : std::cout) {
    configure_torch_threads(settings_.threads);
    data_ = load_prepared(record_.data);
    if (data_.info.input_size != config_.model.input_size)
      throw std::runtime_error(fmt::format("{}: prepared at {} px, but the model takes {} px", record_.data,
                                           input_size_name(data_.info.input_size),
                                           input_size_name(config_.model.input_size)));
    RunSplit split = split_for_run(data_, record_);
    train_ = std::move(split.train);
    validation_ = std::move(split.validation);
    test_ = std::move(split.test);
    selection_ = split.selection;
    validation_is_test_ = split.validation_is_test;
    // A new fold trains on another part of the set than its prepared split: the anchors are its own part's
    // mean (a resumed run has them in its config.yaml).
    if (new_run && record_.folds > 0) {
      double w = 0, h = 0;
      std::size_t n = 0;
      for (const PreparedSample& s : train_)
        for (const Grasp& g : s.grasps) w += g.w, h += g.h, ++n;
      if (n > 0) config_.model.anchor_w = w / n, config_.model.anchor_h = h / n;
    }
    // A run's precision is fixed when it starts: its config.yaml records the one it trains in.
    PrecisionChoice precision;
    try {
      precision = precision_for(config_.train.precision, settings_.device);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(fmt::format("{}: train.precision: {}", config_.path, e.what()));
    }
    if (!precision.fallback.empty()) {
      log_ << fmt::format("{}: train.precision: {}\n", config_.path, precision.fallback);
      record_.precision_fallback = precision.fallback;
      config_.train.precision = precision.precision;
    }
    anchors_ = anchor_config_of(config_.model);
    // Weighted labels need every training label's centre offset: refuse now, naming the file, not mid-epoch.
    if (config_.train.label_weights.enabled)
      for (const PreparedSample& s : train_)
        label_weights(s.centre_offsets, s.grasps.size(), config_.train.label_weights,
                      prepared_label_path(data_.root, s.subset, s.stem));
    torch::manual_seed(config_.train.seed);
    net_ = build_model(config_.model);
    // Built after net_: its random initial weights are overwritten, and each epoch reseeds torch's generator.
    if (config_.train.ema_decay > 0) average_ = build_model(config_.model);
    BatchOptions options;
    options.batch_size = config_.train.batch_size;
    options.seed = config_.train.seed;
    options.workers = settings_.workers;
    if (record_.augment) options.augment = online_augmentation(config_.train.transforms);
    options.all_views = config_.train.epoch_views == EpochViews::kAll;
    if (group()) {
      options.shard = group()->rank();
      options.shards = group()->size();
      check_same_run_on_every_rank();
    }
    batches_ = std::make_unique<GraspBatches>(train_, options);
  }

  // A fresh start in an empty run folder: its files, the ImageNet backbone if the config names one, the
  // optimiser.
  void start(const std::string& dir) {
    dir_ = dir;
    const std::string init = fmt::format("model.init {}", name_of(config_.model.init));
    record_.weights_start = "from scratch (" + init + "), no ImageNet backbone";
    if (!config_.model.pretrained.empty()) {
      const LoadSummary s = load_weights(net_, config_.model.pretrained, config_.model.name);
      record_.weights_start = s.kind == kImageNetBackbone
                                  ? fmt::format("the backbone from ImageNet ({}), the head from scratch ({})",
                                                config_.model.pretrained, init)
                                  : fmt::format("{} tensors of {} ({})", s.loaded, config_.model.pretrained, s.kind);
    }
    if (writes()) {
      write_file_atomically(path("config.yaml"), config_to_yaml(config_, kConfigComment));
      write_dataset_info(path("dataset.json"), data_.info);
      write_run_record(dir_, record_);
    }
    make_step();
    if (average_) copy_weights(net_, average_);
  }

  // Back to the end of the last completed epoch of the run in `dir`.
  // Refuses `requested_epochs` (--epochs; 0: none asked) fewer than last.ckpt has done before it changes a file.
  void restore(const std::string& dir, int requested_epochs) {
    dir_ = dir;
    make_step();
    const std::string last = path("last.ckpt");
    if (!fs::is_regular_file(last)) {
      // epochs.csv is written just before last.ckpt, and best.ckpt after it: a row of epoch 1 alone, without a
      // best.ckpt, is an epoch that did not complete.
      int recorded = 0;
      if (fs::is_regular_file(path("epochs.csv")))
        for (const EpochRow& r : read_epochs_csv(path("epochs.csv"))) recorded = std::max(recorded, r.epoch);
      throw std::runtime_error(
          recorded > 1 || (recorded == 1 && fs::is_regular_file(path("best.ckpt")))
              ? fmt::format("{}: no such checkpoint, though {} records completed epochs (was it moved or deleted?)",
                            last, path("epochs.csv"))
              : fmt::format("{}: no such checkpoint: the run has not completed an epoch; start it again", last));
    }
    // With an average, last.ckpt's weights are the average and the raw weights lie beside them.
    torch::optim::Optimizer* optimizer = &step_->optimizer();
    const CheckpointMeta meta = average_ ? load_checkpoint(last, average_, optimizer, config_.model.name, &net_)
                                         : load_checkpoint(last, net_, optimizer, config_.model.name);
    step_->place_loaded_state();
    done_ = meta.epoch;
    if (requested_epochs > 0 && requested_epochs < done_)
      throw std::runtime_error(
          fmt::format("{}: --epochs {} is fewer than the {} epochs the run has done", dir_, requested_epochs, done_));
    best_accuracy_ = meta.best_accuracy;
    // Epoch 1 always takes best.ckpt, after last.ckpt: a kill between the two leaves no best.ckpt at all, and
    // catch_up_best_checkpoint writes it. Later, a missing best.ckpt was moved or deleted: its weights are gone.
    if (fs::is_regular_file(path("best.ckpt")))
      best_epoch_ = read_checkpoint_meta(path("best.ckpt")).epoch;
    else if (done_ == 1)
      best_epoch_ = 0;
    else
      throw std::runtime_error(fmt::format(
          "{}: no such checkpoint, though {} epochs are done (was it moved or deleted?)", path("best.ckpt"), done_));
    // A run killed between writing the table and the checkpoint has a row too many.
    rows_ = read_epochs_csv(path("epochs.csv"));
    rows_.erase(std::remove_if(rows_.begin(), rows_.end(), [&](const EpochRow& r) { return r.epoch > done_; }),
                rows_.end());
    if (static_cast<int>(rows_.size()) != done_)
      throw std::runtime_error(
          fmt::format("{}: {} rows for the {} epochs of {}", path("epochs.csv"), rows_.size(), done_, last));
    refuse_another_preparation();
    catch_up_best_checkpoint();
    log_ << fmt::format("resumed {} after epoch {} (best mean accuracy {:.1f}% at epoch {})\n", dir_, done_,
                        100 * best_accuracy_, best_epoch_);
  }

  TrainResult run() {
    log_ << fmt::format(
        "{}: {} training, {} validation, {} test images at {}, batch {}, anchors w {:.2f} h {:.2f}, {}, {}{}, "
        "{} threads, {} workers{} -> {}\n"
        "  weights: {}\n"
        "  epoch: {} images ({}), AdamW beta ({}, {}), weight decay {}\n"
        "  best.ckpt is chosen on {}{}\n",
        config_.model.name, train_.size(), validation_is_test_ ? 0 : validation_.size(), test_.size(), input_sizes(),
        config_.train.batch_size, anchors_.anchor_w, anchors_.anchor_h, settings_.device.str(),
        name_of(config_.train.precision),
        record_.precision_fallback.empty() ? "" : " (" + record_.precision_fallback + ")", torch::get_num_threads(),
        settings_.workers,
        group() ? fmt::format(" per rank, {} data-parallel ranks (c10d {}{})", group()->size(),
                              group()->c10d_group()->getBackendName(),
                              config_.train.sync_batchnorm ? ", synchronised BatchNorm" : "")
                : "",
        dir_, record_.weights_start.empty() ? "as recorded before weights_start existed" : record_.weights_start,
        batches_->items(), epoch_contents(), config_.train.optimizer.beta1, config_.train.optimizer.beta2,
        config_.train.optimizer.weight_decay, selection_,
        config_.model.flip_average ? "\n  test scores: each image averaged with its three flips (model.flip_average), "
                                     "best.ckpt in one pass beside; validation runs one pass"
                                   : "");
    double images = 0, seconds = 0;
    for (int epoch = done_ + 1; epoch <= config_.train.epochs; ++epoch) {
      const EpochRow row = run_epoch(epoch);
      const auto items = static_cast<double>(batches_->items());
      images += items;
      seconds += row.images_per_s > 0 ? items / row.images_per_s : 0;
    }
    TrainResult result = finish();
    result.images_per_s = seconds > 0 ? images / seconds : 0;
    return result;
  }

 private:
  std::string path(const std::string& name) const { return (fs::path(dir_) / name).string(); }

  // With progressive resizing, "epochs 1-3 trained at 128 px"; else empty.
  std::string smaller_epochs() const {
    const ProgressiveResize& p = config_.train.progressive;
    if (p.epochs == 0) return "";
    return fmt::format("{} trained at {} px", p.epochs == 1 ? "epoch 1" : fmt::format("epochs 1-{}", p.epochs),
                       input_size_name(p.input_size));
  }

  // "192 px", or with progressive resizing "192 px (epochs 1-3 trained at 128 px)", for the run header and results.
  std::string input_sizes() const {
    const std::string size = fmt::format("{} px", input_size_name(config_.model.input_size));
    return smaller_epochs().empty() ? size : fmt::format("{} ({})", size, smaller_epochs());
  }

  // What an epoch is made of, for the run header and results.
  std::string epoch_contents() const {
    if (!record_.augment) return fmt::format("{} training images as stored, no online augmentation", train_.size());
    if (config_.train.transforms.empty())
      return fmt::format("{} training images as stored (train.transforms: [])", train_.size());
    if (batches_->views() > 1)
      return fmt::format("{} training images x {} views: as stored and each of {}", train_.size(), batches_->views(),
                         transform_names());
    return fmt::format("{} training images, one view each drawn online: as stored or one of {}", train_.size(),
                       transform_names());
  }

  // "the authors' 7 transforms", or those train.transforms lists instead.
  std::string transform_names() const {
    const std::vector<Transform>& listed = config_.train.transforms;
    if (listed == all_transforms()) return "the authors' 7 transforms";
    std::vector<std::string> names;
    for (Transform t : listed) names.push_back(std::string(name_of(t)));
    return fmt::format("{} (train.transforms)", fmt::join(names, ", "));
  }

  // The weights that are scored and saved as the run's result: the average when the config keeps one.
  models::GraspNet& scored() { return average_ ? average_ : net_; }

  // The epoch table's row of `epoch`; null when it has none.
  const EpochRow* row_of(int epoch) const {
    const auto it = std::find_if(rows_.begin(), rows_.end(), [&](const EpochRow& r) { return r.epoch == epoch; });
    return it == rows_.end() ? nullptr : &*it;
  }

  // The set the run resumes on must be the one it started on (start() keeps its dataset.json in the run folder): a
  // set prepared again into the same folder has other anchors and lists, and its test images may be ones the run
  // has trained on.
  void refuse_another_preparation() const {
    const std::string kept = path("dataset.json");
    if (!fs::is_regular_file(kept)) return;  // a run folder from before the copy was kept
    const DatasetInfo then = read_dataset_info(kept), &now = data_.info;
    const auto images = [](const DatasetInfo& info) {
      std::map<std::string, std::size_t> out;
      for (const auto& [subset, splits] : info.counts)
        for (const auto& [split, c] : splits) out[subset + "/" + split] = c.images;
      return out;
    };
    if (then.anchor_w == now.anchor_w && then.anchor_h == now.anchor_h && then.grasps == now.grasps &&
        images(then) == images(now))
      return;
    throw std::runtime_error(fmt::format(
        "{}: the run started on another preparation of {} (anchors w {:.3f} h {:.3f} and {} grasps then, w {:.3f} h "
        "{:.3f} and {} now): resume it on the set it started on, or start a new run",
        kept, record_.data, then.anchor_w, then.anchor_h, then.grasps, now.anchor_w, now.anchor_h, now.grasps));
  }

  // A run killed after last.ckpt and before best.ckpt (run_epoch writes them in that order) holds a best.ckpt of an
  // earlier epoch where the last one took it, or none after epoch 1: the last epoch's weights, which last.ckpt
  // holds, become best.ckpt.
  void catch_up_best_checkpoint() {
    const EpochRow *latest = row_of(done_), *held = row_of(best_epoch_);
    if (best_epoch_ >= done_ || latest == nullptr) return;
    // As run_epoch chooses: with no best epoch yet (best_epoch_ 0, restore's mark of epoch 1's) the latest takes it.
    if (held == nullptr ? best_epoch_ != 0 : weigh_against_best(*latest, *held) == BestEpochChoice::kStays) return;
    log_ << (held == nullptr
                 ? fmt::format("{}: epoch 1 had not written it when the run stopped; it now holds epoch 1\n",
                               path("best.ckpt"))
                 : fmt::format(
                       "{}: epoch {} took best.ckpt from epoch {} before the run stopped; it now holds epoch {}\n",
                       path("best.ckpt"), done_, best_epoch_, done_));
    best_epoch_ = done_;
    if (writes()) save_checkpoint(path("best.ckpt"), scored(), nullptr, meta(done_));
  }

  void make_step() {
    step_ = std::make_unique<TrainStep>(config_, net_, average_, settings_.device,
                                        static_cast<std::int64_t>(batches_->batches()), settings_.group);
  }

  ProcessGroup* group() const { return settings_.group.get(); }
  bool writes() const { return writes_run_folder(settings_); }

  // Ranks that were given different configs or data would train different models under one name.
  void check_same_run_on_every_rank() {
    const std::string run = config_to_yaml(config_, "") +
                            fmt::format("{}|{}|{}|{}|{}|{}|{}", record_.data, record_.train_limit, record_.test_limit,
                                        record_.augment, record_.validation_share, record_.split_seed, train_.size());
    const auto hash = static_cast<std::int64_t>(std::hash<std::string>{}(run) >> 1);
    auto hashes = torch::zeros({group()->size()}, torch::kLong);
    hashes[group()->rank()] = hash;
    group()->all_reduce_sum({hashes}, "comparing the ranks' configs");
    std::string differ;
    for (int r = 1; r < group()->size(); ++r)
      if (hashes[r].item<std::int64_t>() != hashes[0].item<std::int64_t>()) differ += fmt::format(" {}", r);
    if (!differ.empty())
      throw std::runtime_error(
          fmt::format("rank {}: the config or data of rank(s){} differ from rank 0's ({}, {}): "
                      "every rank must be started with the same config, data and flags",
                      group()->rank(), differ, config_.path, record_.data));
  }

  // The metric of `samples`, with each image averaged over its flips when `flips`: with ranks, each scores
  // every size()-th image and the counts are added up.
  MetricAccumulator evaluate(models::GraspNet& model, const std::vector<PreparedSample>& samples, bool flips = false) {
    if (!group()) return evaluate_model(model, samples, anchors_, eval_options(flips));
    const std::vector<PreparedSample> mine = share_of(samples);
    MetricAccumulator local;
    if (!mine.empty()) local = evaluate_model(model, mine, anchors_, eval_options(flips));
    return pooled({local}, subsets_of(samples)).front();
  }

  // The same flip-averaged, with the one-pass metric of the same passes' unflipped view beside it.
  FlipAveragedScores evaluate_flip_averaged(models::GraspNet& model, const std::vector<PreparedSample>& samples) {
    if (!group()) return evaluate_model_flip_averaged(model, samples, anchors_, eval_options(true));
    const std::vector<PreparedSample> mine = share_of(samples);
    FlipAveragedScores local;
    if (!mine.empty()) local = evaluate_model_flip_averaged(model, mine, anchors_, eval_options(true));
    std::vector<MetricAccumulator> both = pooled({local.averaged, local.single_pass}, subsets_of(samples));
    return {std::move(both[0]), std::move(both[1])};
  }

  // This rank's every size()-th sample.
  std::vector<PreparedSample> share_of(const std::vector<PreparedSample>& samples) const {
    std::vector<PreparedSample> mine;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (static_cast<int>(i % group()->size()) == group()->rank()) mine.push_back(samples[i]);
    return mine;
  }

  // The metric's names of the samples' subsets (SSS, NSS), not their folders: the same on every rank.
  static std::vector<std::string> subsets_of(const std::vector<PreparedSample>& samples) {
    std::set<std::string> names;
    for (const PreparedSample& s : samples) names.insert(subset_code(s.subset));
    return {names.begin(), names.end()};
  }

  // Each rank's metrics, their counts added up over the ranks.
  std::vector<MetricAccumulator> pooled(const std::vector<MetricAccumulator>& local,
                                        const std::vector<std::string>& subsets) {
    std::vector<torch::Tensor> counts;
    for (const MetricAccumulator& m : local) counts.push_back(torch::tensor(m.counts(subsets), torch::kDouble));
    group()->all_reduce_sum(counts, "adding up the evaluation");
    std::vector<MetricAccumulator> out(local.size());
    for (std::size_t j = 0; j < local.size(); ++j)
      out[j].add_counts(
          subsets, std::vector<double>(counts[j].data_ptr<double>(), counts[j].data_ptr<double>() + counts[j].numel()));
    return out;
  }

  EvalOptions eval_options(bool flips = false) const {
    EvalOptions o;
    o.batch_size = config_.train.batch_size;
    o.workers = settings_.workers;
    o.inference.device = settings_.device;
    o.flip_average = flips;
    return o;
  }

  CheckpointMeta meta(int epoch) const {
    CheckpointMeta m = checkpoint_meta_of(config_);
    m.epoch = epoch;
    m.best_accuracy = best_accuracy_;
    return m;
  }

  EpochRow run_epoch(int epoch) {
    const auto epoch_start = Clock::now();
    // Dropout draws from torch's generator: seeding it per epoch makes a resumed epoch draw the same.
    torch::manual_seed(epoch_seed(config_.train.seed, epoch));
    net_->train();
    GraspBatches& batches = *batches_;
    ProgressBar bar(log_, fmt::format("epoch {}/{}", epoch, config_.train.epochs), batches.batches(),
                    settings_.interactive);
    double sum_total = 0, sum_pos = 0, sum_neg = 0, sum_reg = 0, sum_rank = 0;
    const bool ranking = config_.train.loss.rank > 0;
    std::size_t seen = 0, done_batches = 0;
    double data_wait = 0;  // time spent waiting for the workers: near 0 when loading keeps up
    batches.start_epoch(epoch);
    for (;;) {
      const auto wait_start = Clock::now();
      auto batch = batches.next();
      data_wait += seconds_since(wait_start);
      if (!batch) break;
      const std::int64_t step = (epoch - 1) * static_cast<std::int64_t>(batches.batches()) + done_batches;
      StepLosses losses;
      const auto where = [&] { return fmt::format("epoch {}, batch {}", epoch, done_batches + 1); };
      try {
        losses = step_->run(*batch, epoch, step);
      } catch (const DistributedError&) {
        throw;
      } catch (const c10::Error& e) {
        // With ranks, a failed collective inside backward (the Reducer's) surfaces as LibTorch's error.
        if (group()) group()->fail(where(), e.what_without_backtrace());
        throw std::runtime_error(fmt::format("{}: {}", where(), e.what_without_backtrace()));
      } catch (const std::runtime_error& e) {
        if (group()) group()->fail(where(), e.what());
        throw std::runtime_error(fmt::format("{}: {}", where(), e.what()));
      }
      if (group()) group()->completed_step(step + 1);
      const double n = losses.images;
      sum_total += n * losses.total, sum_pos += n * losses.pos, sum_neg += n * losses.neg, sum_reg += n * losses.reg;
      sum_rank += n * losses.rank;
      seen += static_cast<std::size_t>(n);
      ++done_batches;
      const double m = static_cast<double>(seen);
      std::vector<std::pair<std::string, double>> shown{
          {"loss", sum_total / m}, {"L1", sum_pos / m}, {"L2", sum_neg / m}, {"L3", sum_reg / m}};
      if (ranking) shown.emplace_back("L4", sum_rank / m);
      shown.emplace_back("lr", losses.lr);
      bar.update(done_batches, seen, shown);
    }
    bar.finish();
    const double train_seconds = seconds_since(epoch_start);

    const MetricAccumulator metric = evaluate(scored(), validation_);
    EpochRow row;
    row.epoch = epoch;
    row.loss = sum_total / seen, row.loss_pos = sum_pos / seen, row.loss_neg = sum_neg / seen;
    row.loss_reg = sum_reg / seen;
    row.sss_acc = subset_or_empty(metric, "SSS").accuracy();
    row.nss_acc = subset_or_empty(metric, "NSS").accuracy();
    row.mean_acc = metric.mean_row().accuracy();
    row.sweeps_acc = sweeps_accuracy(metric);
    row.images_per_s = seen / train_seconds;
    row.seconds = seconds_since(epoch_start);
    const EpochRow* held = row_of(best_epoch_);
    const BestEpochChoice choice = held == nullptr ? BestEpochChoice::kHigherMean : weigh_against_best(row, *held);
    const bool best = choice != BestEpochChoice::kStays;
    const std::string best_note = best_epoch_note(choice, best_epoch_);
    rows_.push_back(row);

    if (best) {
      best_accuracy_ = row.mean_acc;
      best_epoch_ = epoch;
    }
    // last.ckpt marks the epoch complete: restore() drops a table row written before it. best.ckpt comes after it,
    // so that a kill between the two leaves the previous best.ckpt whole and restore() can catch up.
    if (writes()) {
      write_file_atomically(path("epochs.csv"), epochs_csv(rows_));
      write_curves_png(path("curves.png"), rows_, validation_is_test_);
      save_checkpoint(path("last.ckpt"), scored(), &step_->optimizer(), meta(epoch), average_ ? &net_ : nullptr);
      if (best) save_checkpoint(path("best.ckpt"), scored(), nullptr, meta(epoch));
    }
    done_ = epoch;
    std::string communication;
    if (DataParallel* parallel = step_->data_parallel()) {
      const DataParallel::Timing t = parallel->timing();
      communication = fmt::format(" | all-reduce {:.0f} ms per step ({:.0f} ms of it during backward's compute)",
                                  1e3 * t.backward_comm, 1e3 * t.overlap);
    }
    const std::string rank_term = ranking ? fmt::format(", L4 {:.4f}", sum_rank / seen) : "";
    log_ << fmt::format(
        "epoch {}/{}: loss {:.4f} (L1 {:.4f}, L2 {:.4f}, L3 {:.4f}{}) | {} {}{} | {:.2f} images/s, "
        "{:.1f} s waiting for data{} | {}\n",
        epoch, config_.train.epochs, row.loss, row.loss_pos, row.loss_neg, row.loss_reg, rank_term,
        validation_is_test_ ? "test" : "validation", subset_accuracies(metric), best_note, row.images_per_s, data_wait,
        communication, format_duration(row.seconds));
    return row;
  }

  // The test images, scored once at the end: best.ckpt (the run's result) and last.ckpt, for results.md /
  // results.json, as the model predicts (model.flip_average), and best.ckpt in one pass beside when that
  // averages over flips; then a few of best.ckpt's detections drawn.
  TrainResult finish() {
    const bool flips = config_.model.flip_average;
    // Chosen at the last epoch, best.ckpt holds last.ckpt's weights: scoring them again would give the same.
    const bool best_is_last = best_epoch_ == done_;
    // best.ckpt's figure in one pass comes from the unflipped view of its flip-averaged passes.
    std::optional<TestScore> single_pass;
    const auto test_of = [&](models::GraspNet& model, bool is_best) {
      if (!flips || !is_best) return test_score(evaluate(model, test_, flips));
      const FlipAveragedScores scores = evaluate_flip_averaged(model, test_);
      single_pass = test_score(scores.single_pass);
      return test_score(scores.averaged);
    };
    const TestScore last = test_of(scored(), best_is_last);
    const std::string best = path("best.ckpt");
    CheckpointMeta meta;
    meta.epoch = best_epoch_;
    if (writes()) meta = load_checkpoint(best, net_, nullptr, config_.model.name);
    net_->to(settings_.device);
    if (DataParallel* parallel = step_->data_parallel())
      parallel->broadcast_weights(net_, "sharing best.ckpt's weights");
    const TestScore score = best_is_last ? last : test_of(net_, true);
    RunResults r;
    r.model = config_.model.name;
    r.run_dir = dir_;
    r.checkpoint = best;
    r.epoch = meta.epoch;
    r.epochs = done_;
    r.sss = score.sss, r.nss = score.nss, r.mean = score.mean, r.overall = score.overall;
    r.last = last;
    r.single_pass = single_pass;
    r.selection = selection_;
    r.weights_start = record_.weights_start;
    double speed = 0;
    for (const EpochRow& row : rows_) speed += row.images_per_s / rows_.size();
    r.training = {{"data", record_.data},
                  {"train_images", train_.size()},
                  {"validation_images", validation_is_test_ ? 0 : validation_.size()},
                  {"test_images", test_.size()},
                  {"input_size", config_.model.input_size},
                  {"input_sizes", input_sizes()},
                  {"batch_size", config_.train.batch_size},
                  {"anchor_w", anchors_.anchor_w},
                  {"anchor_h", anchors_.anchor_h},
                  {"augment", record_.augment ? "online" : "none"},
                  {"epoch_images", batches_->items()},
                  {"epoch", epoch_contents()},
                  {"precision", name_of(config_.train.precision)},
                  {"mean_images_per_s", speed},
                  {"device", settings_.device.str()}};
    if (group()) r.training["ranks"] = group()->size();
    if (!record_.precision_fallback.empty()) r.notes.push_back("train.precision: " + record_.precision_fallback);
    if (config_.train.progressive.epochs > 0)
      r.notes.push_back(fmt::format("train.progressive: {}; the later epochs, validation and the test scores at {} px",
                                    smaller_epochs(), input_size_name(config_.model.input_size)));
    if (writes()) {
      write_results(dir_, r);
      write_detection_images(net_, test_, anchors_, path("detections"), settings_.detection_images,
                             eval_options(flips));
    }
    log_ << fmt::format(
        "test ({} images{}): best.ckpt (epoch {}, chosen on {}) mean {:.1f}% (SSS {:.1f}% NSS {:.1f}%); last.ckpt mean "
        "{:.1f}%{} -> {}\n",
        test_.size(), flips ? ", each averaged with its three flips" : "", meta.epoch,
        validation_is_test_ ? "the test images" : "validation", 100 * r.mean.accuracy(), 100 * r.sss.accuracy(),
        100 * r.nss.accuracy(), 100 * last.mean.accuracy(),
        r.single_pass ? fmt::format("; best.ckpt in one pass mean {:.1f}% (SSS {:.1f}% NSS {:.1f}%)",
                                    100 * r.single_pass->mean.accuracy(), 100 * r.single_pass->sss.accuracy(),
                                    100 * r.single_pass->nss.accuracy())
                      : "",
        path("results.md"));
    TrainResult result;
    result.run_dir = dir_;
    result.epochs = done_;
    result.best_epoch = best_epoch_;
    result.best_accuracy = best_accuracy_;
    result.results = std::move(r);
    return result;
  }

  Config config_;
  RunRecord record_;
  std::string dir_;
  TrainSettings settings_;
  std::ostream& log_;
  PreparedDataset data_;
  std::vector<PreparedSample> train_, validation_, test_;
  std::string selection_;            // what chooses best.ckpt, as results.md says it
  bool validation_is_test_ = false;  // no validation share: the test images choose it
  AnchorConfig anchors_;
  models::GraspNet net_{nullptr};
  models::GraspNet average_{nullptr};  // the moving average of net_'s weights (train.ema_decay > 0)
  std::unique_ptr<GraspBatches> batches_;
  std::unique_ptr<TrainStep> step_;
  std::vector<EpochRow> rows_;
  int done_ = 0, best_epoch_ = 0;
  double best_accuracy_ = 0;
};

}  // namespace

TrainResult train_new_run(Config config, const RunRecord& record, const TrainSettings& settings) {
  // Before the data is read: the backbone is loaded only when the run starts, and a resume never reads it.
  if (!config.model.pretrained.empty() && !fs::is_regular_file(config.model.pretrained))
    throw std::runtime_error(
        fmt::format("model.pretrained names a file that does not exist: {}", config.model.pretrained));
  const DatasetInfo info = read_dataset_info((fs::path(record.data) / "dataset.json").string());
  // The anchors are the mean label size of the data set's training split (docs/method.md §3), not the config's.
  config.model.anchor_w = info.anchor_w;
  config.model.anchor_h = info.anchor_h;
  TrainingRun run(config, record, settings, /*new_run=*/true);
  std::string dir = settings.run_folder;
  if (writes_run_folder(settings)) {
    if (dir.empty()) {
      dir = create_run_folder(settings.out_root, config.model.name);
    } else if (!fs::create_directories(dir)) {
      throw std::runtime_error(fmt::format("{}: the run folder exists already", dir));
    }
  }
  if (settings.group) dir = settings.group->share_from_rank0("run_folder", dir);
  run.start(dir);
  return run.run();
}

TrainResult resume_run(const std::string& run_dir, int epochs, const TrainSettings& settings) {
  const std::string config_path = (fs::path(run_dir) / "config.yaml").string();
  if (!fs::is_regular_file(config_path))
    throw std::runtime_error(fmt::format("{}: not a run folder (no config.yaml)", run_dir));
  Config config = load_config(config_path);
  const int recorded_epochs = config.train.epochs;
  if (epochs > 0) config.train.epochs = epochs;
  TrainingRun run(config, read_run_record(run_dir), settings, /*new_run=*/false);
  run.restore(run_dir, epochs);
  // The run's config.yaml changes only once the run has resumed.
  if (epochs > 0 && epochs != recorded_epochs && writes_run_folder(settings))
    write_file_atomically(config_path, config_to_yaml(config, kConfigComment));
  return run.run();
}

}  // namespace ragrasp
