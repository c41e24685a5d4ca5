#include "ragrasp/train/training_data.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>

#include "datasets/prepare.h"
#include "datasets/synthetic_set.h"
#include "ragrasp/core/files.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

// Several processes may resolve the same data at once (the ranks of a data-parallel job on one machine): the
// first to take the lock generates or prepares, the others wait for it and then find the data ready.
class PreparationLock {
 public:
  explicit PreparationLock(const fs::path& path) {
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0 || flock(fd_, LOCK_EX) != 0)
      throw std::runtime_error(fmt::format("{}: cannot lock ({})", path.string(), std::strerror(errno)));
  }
  ~PreparationLock() {
    if (fd_ >= 0) close(fd_);  // releases the lock; the empty file stays for the next process
  }
  PreparationLock(const PreparationLock&) = delete;
  PreparationLock& operator=(const PreparationLock&) = delete;

 private:
  int fd_ = -1;
};

bool is_prepared(const fs::path& dir) { return fs::is_regular_file(dir / "dataset.json"); }
bool is_raw(const fs::path& dir) { return fs::is_directory(dir / "img") && fs::is_directory(dir / "label"); }

// DIR/prepared-<size>, made from the raw tree in DIR unless an earlier run finished it.
std::string prepared_from_raw(const fs::path& raw, ImageSize input_size, std::ostream& log) {
  const fs::path out = raw / fmt::format("prepared-{}", input_size_name(input_size));
  const PreparationLock lock(out.string() + ".lock");
  if (is_prepared(out)) {
    log << fmt::format("data: {} (prepared earlier)\n", out.string());
    return out.string();
  }
  log << fmt::format("data: preparing {} at {} px into {}\n", raw.string(), input_size_name(input_size), out.string());
  PrepareOptions options;
  options.input_size = input_size;
  const PrepareResult result = prepare_dataset(raw.string(), out.string(), options);
  log << "bad data: " << result.report.format();
  return out.string();
}

// DIR/prepared-<size> of the built-in scenes, rendered straight into it unless an earlier run finished it.
// The record DIR/synthetic.json says which scenes DIR holds; other counts or another seed clear DIR first,
// so that no set of other scenes is mistaken for these.
std::string prepared_synthetic(const SyntheticDefault& s, ImageSize input_size, std::ostream& log) {
  const fs::path root(s.root);
  const fs::path out = root / fmt::format("prepared-{}", input_size_name(input_size));
  const PreparationLock lock(root.string() + ".lock");
  const fs::path record = root / "synthetic.json";
  const nlohmann::json wanted = {{"seed", s.seed}, {"sss", s.sss_images}, {"nss", s.nss_images}};
  bool same_scenes = false;
  if (fs::is_regular_file(record)) {
    std::ifstream in(record);
    same_scenes = nlohmann::json::parse(in, nullptr, false) == wanted;
  }
  if (same_scenes && is_prepared(out)) {
    log << fmt::format("data: {} (prepared earlier)\n", out.string());
    return out.string();
  }
  if (!same_scenes) {
    fs::remove_all(root);
    fs::create_directories(root);
    write_file_atomically(record.string(), wanted.dump() + "\n");
  }
  fs::remove_all(out);  // what a killed run left
  log << fmt::format("data: generating {} SSS + {} NSS synthetic NBMOD scenes at {} px into {}\n", s.sss_images,
                     s.nss_images, input_size_name(input_size), out.string());
  SynthOptions synth;
  synth.seed = s.seed;
  synth.sss = s.sss_images;
  synth.nss = s.nss_images;
  PrepareOptions options;
  options.input_size = input_size;
  options.test_per_subset = s.test_per_subset;
  const PrepareResult result = prepare_synthetic(synth, out.string(), options);
  log << "bad data: " << result.report.format();
  return out.string();
}

}  // namespace

std::string resolve_training_data(const std::string& data, ImageSize input_size, std::ostream& log,
                                  const SyntheticDefault& synthetic) {
  if (data.empty()) return prepared_synthetic(synthetic, input_size, log);
  const fs::path dir(data);
  if (is_prepared(dir)) {
    const DatasetInfo info = read_dataset_info((dir / "dataset.json").string());
    if (info.input_size != input_size)
      throw std::runtime_error(fmt::format(
          "{}: prepared at {} px, but the model takes {} px (give --input-size {}, "
          "or --data the raw tree)",
          data, input_size_name(info.input_size), input_size_name(input_size), input_size_name(info.input_size)));
    return data;
  }
  if (is_raw(dir)) return prepared_from_raw(dir, input_size, log);
  throw std::runtime_error(
      fmt::format("{}: neither a prepared set (dataset.json) nor a raw NBMOD tree (img/ and label/)", data));
}

}  // namespace ragrasp
