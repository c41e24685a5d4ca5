#include "ragrasp/cli/paths.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

// Whether two paths name the same file or folder (an existing one, through links, or the same text).
bool same(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::absolute(a, ec).lexically_normal() == fs::absolute(b, ec).lexically_normal();
}

void refuse_inputs(const NamedPath& output, const std::vector<NamedPath>& inputs) {
  for (const NamedPath& input : inputs)
    if (!input.path.empty() && same(output.path, input.path))
      throw std::invalid_argument(fmt::format("{} {} is also the command's input {}: it would be overwritten",
                                              output.flag, output.path, input.flag));
}

// The folder a new file or folder at `path` is created in must exist (for a file) and be writable.
void check_writable(const NamedPath& output, const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw std::invalid_argument(
        fmt::format("{} {}: cannot write: no such folder {}", output.flag, output.path, folder.string()));
  if (::access(folder.c_str(), W_OK) != 0)
    throw std::invalid_argument(fmt::format("{} {}: cannot write into {} ({})", output.flag, output.path,
                                            folder.string(), std::strerror(errno)));
}

}  // namespace

void check_output_files(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const NamedPath& output = outputs[i];
    if (output.path.empty()) continue;
    refuse_inputs(output, inputs);
    for (std::size_t j = 0; j < i; ++j)
      if (!outputs[j].path.empty() && same(output.path, outputs[j].path))
        throw std::invalid_argument(
            fmt::format("{} and {} name the same file {}", outputs[j].flag, output.flag, output.path));
    if (fs::is_directory(output.path))
      throw std::invalid_argument(fmt::format("{} {}: is a folder, not a file", output.flag, output.path));
    const fs::path folder = fs::path(output.path).parent_path();
    check_writable(output, folder.empty() ? fs::path(".") : folder);
  }
}

void check_output_folder(const NamedPath& output, const std::vector<NamedPath>& inputs) {
  if (output.path.empty()) throw std::invalid_argument(fmt::format("{}: an empty path, not a folder", output.flag));
  refuse_inputs(output, inputs);
  fs::path existing = fs::absolute(output.path).lexically_normal();
  while (!fs::exists(existing) && existing.has_parent_path() && existing != existing.parent_path())
    existing = existing.parent_path();
  if (fs::exists(existing) && !fs::is_directory(existing))
    throw std::invalid_argument(
        fmt::format("{} {}: {} is a file, not a folder", output.flag, output.path, existing.string()));
  check_writable(output, existing);
}

}  // namespace ragrasp::cli
