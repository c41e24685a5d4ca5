// Reader for state dicts saved by Python's torch.save (the zip format, default since PyTorch 1.6), or by
// LibTorch's torch::pickle_save (the same format, its dict tagged with a TorchScript type).
//
// LibTorch 1.13's torch::pickle_load cannot read them: it turns collections.OrderedDict into None.
// This reader opens the archive with caffe2::serialize::PyTorchStreamReader and interprets data.pkl
// with its own small unpickler, which builds nothing but plain values and tensors (no code runs).
//
// Accepted: a dict or OrderedDict of str -> tensor (its `_metadata` attribute is kept), either at the
// top of the pickle or under one key of a wrapping dict (e.g. {"model": sd, "optimizer": ..., "epoch": 3}).
// Storages may be any of float, half, bfloat16, double, int64, int32, int16, int8, uint8 and bool;
// their saved location (cpu, cuda:0, ...) is ignored and every tensor comes back on the CPU.
// Little-endian archives on a little-endian host only (what every PyTorch build writes on x86 and ARM).
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace ragrasp {

struct PythonStateDict {
  // In the order of the file. Each tensor owns its memory and is contiguous, even where the checkpoint
  // stored it as a strided view sharing a storage with other entries; requires_grad is as saved.
  std::vector<std::pair<std::string, torch::Tensor>> entries;
  // The OrderedDict's `_metadata`: module prefix ("" for the root) -> its "version".
  // Empty for a plain dict; prefixes whose entry has no integer "version" are left out.
  std::map<std::string, int64_t> metadata_versions;
};

// Reads the state dict in the torch.save archive at `path`. With `nested_key` empty the pickled object
// must itself be the state dict; otherwise it must be a dict holding the state dict under that key.
// Throws std::runtime_error naming the file and the problem (not a zip archive, truncated or corrupt
// archive, unsupported pickle opcode, not a state dict, missing data record, ...).
PythonStateDict read_python_state_dict(const std::string& path, const std::string& nested_key = "");

// The state dict of a checkpoint saved either way: the pickled object itself when it is a state dict, else
// the one under the first of `wrapper_keys` that the pickled dict has (training scripts, ml-cvnets among
// them, save {"state_dict": sd, ...} or {"model": sd, ...}). Throws as read_python_state_dict.
PythonStateDict read_state_dict_or_wrapped(const std::string& path, const std::vector<std::string>& wrapper_keys);

// True when the file starts with the zip signature "PK" (false when it cannot be read).
bool is_zip_checkpoint(const std::string& path);

}  // namespace ragrasp
