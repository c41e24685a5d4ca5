// Tests of the reader for Python torch.save state dicts.
//
// tiny_state_dict.pth, tiny_state_dict_expected.json and ragt33_state_dict_keys.json are the reference files
// that came with the authors' checkpoint layout (a small checkpoint saved as theirs are, every value of it, and
// their RAGT-3/3 key list). The other files in tests/data were written by Python's torch 1.13 with this
// script, which also wrote python_checkpoints_expected.json (every key, dtype, shape, value,
// requires_grad and `_metadata` version, as Python reads them):
//
//   import collections, json, torch
//   torch.manual_seed(0)
//   def sd_with_meta(entries, meta):
//       sd = collections.OrderedDict(entries)
//       sd._metadata = collections.OrderedDict(meta)
//       return sd
//   expected = {}
//   def record(name, sd, nested_key="", meta=None):
//       expected[name] = {"nested_key": nested_key, "metadata": meta or {}, "entries": [
//           [k, str(t.dtype)[6:], list(t.shape), (t.float() if t.dtype == torch.bfloat16 else t).flatten().tolist(),
//            t.requires_grad] for k, t in sd.items()]}
//   # Every storage type, a wrapping training checkpoint, and integers of every pickle width in _metadata.
//   meta = {"": {"version": 1}, "short": {"version": 300}, "mid": {"version": 70000}, "neg": {"version": -3},
//           "big": {"version": 2**40}, "noversion": {}}
//   model = sd_with_meta([
//       ("f32", torch.randn(2, 3)), ("bf16", torch.tensor([1.5, -0.25, 3e4], dtype=torch.bfloat16)),
//       ("i32", torch.tensor([-2**31, 5, 2**31 - 1], dtype=torch.int32)),
//       ("i16", torch.tensor([[-300], [7]], dtype=torch.int16)), ("i8", torch.tensor([-128, 127], dtype=torch.int8)),
//       ("u8", torch.tensor([0, 200, 255], dtype=torch.uint8)), ("mask", torch.tensor([True, False, True])),
//       ("i64", torch.tensor([-2**40, 2**62], dtype=torch.int64)), ("empty", torch.zeros(0, 4))], meta)
//   torch.save({"epoch": -5, "steps": 2**40, "neg_steps": -2**40, "best": 0.75, "name": "run",
//               "model": model,
//               "optimizer": {"state": {0: {"step": torch.tensor(5.0), "exp_avg": torch.ones(2)}},
//                             "param_groups": [{"lr": 1e-3, "betas": (0.9, 0.999), "params": [0, 1], "only": [7],
//                                               "amsgrad": False, "foreach": None}]}}, "wrapped_checkpoint.pth")
//   record("wrapped_checkpoint.pth", model, "model", {k: v["version"] for k, v in meta.items() if v})
//   # 40 views of one storage (offsets, a column step, a transpose, a zero stride) and enough memo entries
//   # (> 256) for LONG_BINPUT and LONG_BINGET.
//   base = torch.arange(200, dtype=torch.float32)
//   views = [(f"row.{i}", base[5 * i:5 * i + 3]) for i in range(36)]
//   views += [("cols", base.view(10, 20)[:, ::3]), ("transposed", base[:60].view(6, 10).t()),
//             ("expanded", base[7:10].expand(4, 3)), ("scalar", base[199])]
//   meta = {f"m{i}": {"version": i % 3 + 1} for i in range(30)}
//   sd = sd_with_meta(views, meta)
//   torch.save(sd, "many_views.pth")
//   record("many_views.pth", sd, "", {k: v["version"] for k, v in meta.items()})
//   # Protocol 4: FRAME, MEMOIZE, STACK_GLOBAL, SHORT_BINUNICODE.
//   sd = sd_with_meta([("w", torch.tensor([[1.0, 2.0], [3.0, 4.0]])), ("n", torch.tensor(3))], {"": {"version": 1}})
//   torch.save(sd, "protocol4.pth", pickle_protocol=4)
//   record("protocol4.pth", sd, "", {"": 1})
//   # A plain dict holding an nn.Parameter (_rebuild_parameter), no _metadata.
//   sd = {"w": torch.nn.Parameter(torch.tensor([0.5, -1.0])), "h": torch.tensor([2.0], dtype=torch.float16)}
//   torch.save(sd, "parameters.pth")
//   record("parameters.pth", sd)
//   # Files that are not readable state dicts.
//   torch.save(collections.OrderedDict(w=torch.ones(2)), "legacy_format.pth", _use_new_zipfile_serialization=False)
//   torch.save(torch.nn.Linear(2, 2), "pickled_module.pth")
//   torch.jit.save(torch.jit.script(torch.nn.Linear(2, 2)), "torchscript_module.pt")
//   json.dump(expected, open("python_checkpoints_expected.json", "w"), indent=1)
#include "parity_weights.h"
#include "ragrasp/io/state_dict_reader.h"
#include "test_support.h"

#include <caffe2/serialize/inline_container.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace {

namespace fs = std::filesystem;
using ragrasp::PythonStateDict;
using ragrasp::read_python_state_dict;

std::string data_path(const std::string& name) { return std::string(RAGRASP_TEST_DATA) + "/" + name; }

nlohmann::ordered_json read_json(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  return nlohmann::ordered_json::parse(in);
}

void write_bytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

// A fresh directory, removed with everything in it at the end of the test. In memory where /dev/shm
// exists: the tests below write thousands of small files.
class TempDir {
 public:
  TempDir() {
    std::error_code ec;
    const fs::path parent = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string pattern = (parent / "ragrasp_sdr_XXXXXX").string();
    if (!mkdtemp(&pattern[0])) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// The message of the std::runtime_error that reading `path` throws; fails the test if it reads.
std::string read_error(const std::string& path, const std::string& nested_key = "") {
  try {
    read_python_state_dict(path, nested_key);
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << "the error must start by naming the file: " << message;
    return message;
  }
  ADD_FAILURE() << path << " was read without an error";
  return "";
}

void expect_contains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' is not in: " << message;
}

std::string python_dtype(torch::ScalarType t) {
  switch (t) {
    case torch::kFloat: return "float32";
    case torch::kHalf: return "float16";
    case torch::kBFloat16: return "bfloat16";
    case torch::kDouble: return "float64";
    case torch::kLong: return "int64";
    case torch::kInt: return "int32";
    case torch::kShort: return "int16";
    case torch::kChar: return "int8";
    case torch::kByte: return "uint8";
    case torch::kBool: return "bool";
    default: return "unexpected " + std::string(c10::toString(t));
  }
}

// Exact comparison: every expected value is what Python printed for the stored number.
void expect_tensor(const std::string& key, const torch::Tensor& t, const std::string& dtype,
                   const nlohmann::ordered_json& shape, const nlohmann::ordered_json& values) {
  SCOPED_TRACE(key);
  EXPECT_EQ(python_dtype(t.scalar_type()), dtype);
  EXPECT_EQ(t.sizes().vec(), shape.get<std::vector<int64_t>>());
  EXPECT_TRUE(t.is_contiguous());
  ASSERT_EQ(t.numel(), static_cast<int64_t>(values.size()));
  const torch::Tensor flat = t.detach().flatten();
  for (int64_t i = 0; i < t.numel(); ++i) {
    if (t.scalar_type() == torch::kBool) {
      EXPECT_EQ(flat[i].item<bool>(), values[i].get<bool>()) << "index " << i;
    } else if (t.is_floating_point()) {
      EXPECT_EQ(flat[i].item<double>(), values[i].get<double>()) << "index " << i;
    } else {
      EXPECT_EQ(flat[i].item<int64_t>(), values[i].get<int64_t>()) << "index " << i;
    }
  }
}

std::string tiny_pickle() {
  caffe2::serialize::PyTorchStreamReader reader(data_path("tiny_state_dict.pth"));
  auto [data, size] = reader.getRecord("data.pkl");
  return std::string(static_cast<const char*>(data.get()), size);
}

// Rewrites tiny_state_dict.pth with its records changed by `edit` (name -> bytes; erase one to drop it).
using Records = std::map<std::string, std::string>;
std::string rewrite_tiny(const std::string& path, const std::function<void(Records&)>& edit) {
  Records records;
  {
    caffe2::serialize::PyTorchStreamReader reader(data_path("tiny_state_dict.pth"));
    for (const std::string& name : reader.getAllRecords()) {
      if (name == "version") continue;  // the writer adds it
      auto [data, size] = reader.getRecord(name);
      records[name] = std::string(static_cast<const char*>(data.get()), size);
    }
  }
  edit(records);
  caffe2::serialize::PyTorchStreamWriter writer(path);
  for (const auto& [name, bytes] : records) writer.writeRecord(name, bytes.data(), bytes.size());
  writer.writeEndOfFile();
  return path;
}

TEST(StateDictReader, TinyStateDictMatchesPython) {
  const std::string path = data_path("tiny_state_dict.pth");
  EXPECT_TRUE(ragrasp::is_zip_checkpoint(path));
  const PythonStateDict sd = read_python_state_dict(path);
  const auto expected = read_json(data_path("tiny_state_dict_expected.json"));
  ASSERT_EQ(sd.entries.size(), expected.size());
  size_t i = 0;
  for (const auto& [key, e] : expected.items()) {
    EXPECT_EQ(sd.entries[i].first, key) << "entry " << i;
    expect_tensor(key, sd.entries[i].second, e["dtype"], e["shape"], e["values"]);
    ++i;
  }
  const std::map<std::string, int64_t> versions{{"", 1}, {"conv", 1}, {"bn", 2}};
  EXPECT_EQ(sd.metadata_versions, versions);
  // The two views of one storage come back as tensors of their own.
  auto find = [&](const std::string& key) {
    for (const auto& [k, t] : sd.entries)
      if (k == key) return t;
    throw std::runtime_error("no " + key);
  };
  EXPECT_NE(find("view.transposed").data_ptr(), find("view.rows").data_ptr());
  EXPECT_EQ(find("bn.num_batches_tracked").dim(), 0);
}

TEST(StateDictReader, PythonCheckpointsMatchPython) {
  const auto all = read_json(data_path("python_checkpoints_expected.json"));
  ASSERT_EQ(all.size(), 4u);
  for (const auto& [file, e] : all.items()) {
    SCOPED_TRACE(file);
    const PythonStateDict sd = read_python_state_dict(data_path(file), e["nested_key"]);
    ASSERT_EQ(sd.entries.size(), e["entries"].size());
    for (size_t i = 0; i < sd.entries.size(); ++i) {
      const auto& x = e["entries"][i];
      EXPECT_EQ(sd.entries[i].first, x[0].get<std::string>());
      expect_tensor(x[0], sd.entries[i].second, x[1], x[2], x[3]);
      EXPECT_EQ(sd.entries[i].second.requires_grad(), x[4].get<bool>()) << x[0];
    }
    EXPECT_EQ(sd.metadata_versions, (e["metadata"].get<std::map<std::string, int64_t>>()));
  }
}

TEST(StateDictReader, WrappedStateDictNeedsItsKey) {
  const std::string path = data_path("wrapped_checkpoint.pth");
  const std::string message = read_error(path);
  expect_contains(message, "entry 'epoch' is an int, not a tensor");
  expect_contains(message, "wraps one under 'model': pass that as nested_key");
  expect_contains(read_error(path, "state_dict"),
                  "has no key 'state_dict' (its str keys: 'epoch', 'steps', 'neg_steps', 'best', 'name', 'model', "
                  "'optimizer')");
  expect_contains(read_error(path, "name"), "'name' holds a str, not a state_dict");
  // The optimizer state is a dict, but not of str -> tensor.
  expect_contains(read_error(path, "optimizer"), "entry 'state' is a dict, not a tensor");
}

TEST(StateDictReader, TruncatedFilesGiveAnError) {
  const std::string bytes = ragrasp::test::read_file(data_path("tiny_state_dict.pth"));
  ASSERT_EQ(bytes.size(), 2391u);
  TempDir dir;
  const std::string path = dir.file("truncated.pth");
  // Every length near either end (headers, central directory), every 7th in between.
  for (size_t n = 0; n < bytes.size(); n += (n < 128 || n + 128 >= bytes.size()) ? 1 : 7) {
    write_bytes(path, bytes.substr(0, n));
    const std::string message = read_error(path);
    if (n >= 2) expect_contains(message, "truncated");
  }
}

TEST(StateDictReader, DamagedPickleGivesAnErrorNotACrash) {
  TempDir dir;
  const std::string pickle = tiny_pickle();
  for (size_t n = 0; n < pickle.size(); ++n) {
    const std::string path = rewrite_tiny(dir.file("cut.pth"), [&](auto& r) { r["data.pkl"] = pickle.substr(0, n); });
    expect_contains(read_error(path), "data.pkl");
  }
  // Any byte replaced by opcodes that index, count or end things: each file reads or gives an error.
  int errors = 0;
  for (size_t i = 0; i < pickle.size(); ++i) {
    for (char b : {'\x00', '\xff', 'h', 'j', '.', 'u', 't'}) {
      std::string damaged = pickle;
      damaged[i] = b;
      const std::string path = rewrite_tiny(dir.file("damaged.pth"), [&](auto& r) { r["data.pkl"] = damaged; });
      try {
        read_python_state_dict(path);
      } catch (const std::runtime_error&) {
        ++errors;
      }
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(StateDictReader, MissingDataRecord) {
  TempDir dir;
  const std::string path = rewrite_tiny(dir.file("tiny_state_dict.pth"), [](auto& r) { r.erase("data/3"); });
  expect_contains(read_error(path), "missing data record 'data/3' (storage of 'view.transposed')");
}

TEST(StateDictReader, ShortDataRecord) {
  TempDir dir;
  const std::string path = rewrite_tiny(dir.file("tiny_state_dict.pth"), [](auto& r) { r["data/3"].resize(95); });
  expect_contains(read_error(path), "data record 'data/3' holds 95 bytes, its tensors need 96");
}

TEST(StateDictReader, UnsupportedOpcodeIsNamed) {
  TempDir dir;
  // Protocol 2, then INT (a protocol-0 opcode torch.save never writes).
  const std::string path =
      rewrite_tiny(dir.file("tiny_state_dict.pth"), [](auto& r) { r["data.pkl"] = "\x80\x02I5\n."; });
  expect_contains(read_error(path), "data.pkl: unsupported pickle opcode INT (0x49) at offset 2");
}

TEST(StateDictReader, MalformedPickles) {
  TempDir dir;
  const auto error_for = [&](const std::string& pickle) {
    return read_error(rewrite_tiny(dir.file("tiny_state_dict.pth"), [&](auto& r) { r["data.pkl"] = pickle; }));
  };
  expect_contains(error_for("."), "data.pkl: stack underflow at offset 0");
  expect_contains(error_for("\x80\x02h\x05."), "data.pkl: memo entry 5 read before it was written at offset 2");
  expect_contains(error_for("\x80\x02]."), "holds a list, not a state_dict");
  // A protocol-4 set, as in a pickled module's _non_persistent_buffers_set.
  expect_contains(error_for("\x80\x04\x8f(K\x01\x90."), "holds a pickled builtins.set object, not a state_dict");

  // view.rows starts at element 6 of its 24-element storage (BININT1 6 at offset 441); at 13 its last
  // row would end past the storage.
  std::string pickle = tiny_pickle();
  ASSERT_EQ(pickle.substr(441, 2), "K\x06");
  pickle[442] = 13;
  expect_contains(error_for(pickle), "data.pkl: tensor view reaches past the end of storage 3 at offset 467");
}

TEST(StateDictReader, NotAZipArchive) {
  TempDir dir;
  const std::string legacy = data_path("legacy_format.pth");
  EXPECT_FALSE(ragrasp::is_zip_checkpoint(legacy));
  std::string message = read_error(legacy);
  expect_contains(message, "legacy (pre-1.6) torch.save format");
  expect_contains(message, "torch.save(sd, f, _use_new_zipfile_serialization=True)");

  const std::string text = dir.file("weights.txt");
  write_bytes(text, "conv.weight 0.5 0.25\n");
  EXPECT_FALSE(ragrasp::is_zip_checkpoint(text));
  expect_contains(read_error(text), "a text file, not a torch.save zip archive");

  const std::string lfs = dir.file("lfs.pth");
  write_bytes(lfs, "version https://git-lfs.github.com/spec/v1\noid sha256:0\nsize 71539613\n");
  expect_contains(read_error(lfs), "a Git LFS pointer");

  const std::string binary = dir.file("weights.bin");
  write_bytes(binary, std::string("\x89HDF\r\n\x1a\n", 8));
  expect_contains(read_error(binary), "not a zip archive (starts with 89 48 44 46)");

  const std::string empty = dir.file("empty.pth");
  write_bytes(empty, "");
  expect_contains(read_error(empty), "empty file");

  expect_contains(read_error(dir.file("")), "a directory, not a checkpoint file");
  EXPECT_FALSE(ragrasp::is_zip_checkpoint(dir.file("missing.pth")));
  expect_contains(read_error(dir.file("missing.pth")), "cannot open the file");
}

TEST(StateDictReader, PickledModuleIsNotAStateDict) {
  const std::string message = read_error(data_path("pickled_module.pth"));
  expect_contains(message, "holds a pickled torch.nn.modules.linear.Linear object, not a state_dict");
  expect_contains(message, "torch.save(model.state_dict(), f)");
  expect_contains(read_error(data_path("torchscript_module.pt")),
                  "TorchScript archive (torch.jit.save), load it with torch::jit::load");
}

// The authors'-format RAGT-3/3 checkpoint (parity_weights.h).
TEST(StateDictReader, ParityCheckpointHasTheAuthorsKeys) {
  const char* weights = ragrasp::test::parity_weights();
  if (!weights) GTEST_SKIP() << ragrasp::test::kNoParityWeights;
  const auto start = std::chrono::steady_clock::now();
  const PythonStateDict sd = read_python_state_dict(weights);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "read " << sd.entries.size() << " entries of " << weights << " in " << seconds << " s\n";
  RecordProperty("read_seconds", std::to_string(seconds));

  const auto expected = read_json(data_path("ragt33_state_dict_keys.json"));
  const auto& keys = expected["keys"];
  ASSERT_EQ(sd.entries.size(), 560u);
  ASSERT_EQ(keys.size(), 560u);
  int64_t values = 0, expected_values = 0;
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto& [key, tensor] = sd.entries[i];
    EXPECT_EQ(key, keys[i][0].get<std::string>()) << "entry " << i;
    EXPECT_EQ(tensor.sizes().vec(), keys[i][1].get<std::vector<int64_t>>()) << key;
    EXPECT_EQ("torch." + python_dtype(tensor.scalar_type()), keys[i][2].get<std::string>()) << key;
    values += tensor.numel();
    expected_values += c10::multiply_integers(keys[i][1].get<std::vector<int64_t>>());
  }
  EXPECT_EQ(values, expected_values);
  std::map<std::string, int64_t> versions;
  for (const auto& [prefix, entry] : expected["metadata"].items()) versions[prefix] = entry["version"];
  EXPECT_EQ(versions.size(), 508u);
  EXPECT_EQ(sd.metadata_versions, versions);
}

}  // namespace
