#pragma once
// Output paths are checked before any work starts. An output that is one of the command's inputs would be
// overwritten and the input lost; one whose folder is missing or cannot be written would fail only after the
// work is done.
#include <string>
#include <utility>
#include <vector>

namespace ragrasp::cli {

// A path a command reads or writes, and the flag (or argument) that named it.
struct NamedPath {
  std::string flag, path;
};

// Throws std::invalid_argument naming the flags when an output file (empty ones are skipped) is one of
// `inputs` or another of `outputs`, is a folder, or lies in a folder that does not exist or cannot be written.
void check_output_files(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

// The same for an output folder, which may not exist yet: it must not be one of `inputs`, and the nearest
// folder of its path that exists must be writable.
void check_output_folder(const NamedPath& output, const std::vector<NamedPath>& inputs);

}  // namespace ragrasp::cli
