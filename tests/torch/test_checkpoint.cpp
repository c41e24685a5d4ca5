// A ragrasp checkpoint whose keys hold values of the wrong type: the error names the file and the key.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <string>

#include "error_message.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/ram/registry.h"
#include "test_support.h"

namespace ragrasp {
namespace {

// The message of the std::runtime_error that reading `path`'s metadata throws (empty when none is thrown).
std::string meta_error(const std::string& path) {
  return test::runtime_error_of([&] { read_checkpoint_meta(path); });
}

TEST(Checkpoint, AWronglyTypedKeyIsNamedWithTheFile) {
  const std::string dir = test::fresh_temp_dir("checkpoint", "typed");
  // The format key a string, then the model name a number.
  const std::string format = dir + "/format.ckpt";
  torch::serialize::OutputArchive text_format;
  text_format.write("ragrasp_checkpoint_format", c10::IValue(std::string("3")));
  text_format.save_to(format);
  const std::string bad_format = meta_error(format);
  EXPECT_NE(bad_format.find(format + ": "), std::string::npos) << bad_format;
  EXPECT_NE(bad_format.find("'ragrasp_checkpoint_format'"), std::string::npos) << bad_format;

  const std::string model = dir + "/model.ckpt";
  torch::serialize::OutputArchive number_model;
  number_model.write("ragrasp_checkpoint_format", c10::IValue(int64_t{3}));
  number_model.write("model", c10::IValue(int64_t{7}));
  number_model.save_to(model);
  const std::string bad_model = meta_error(model);
  EXPECT_NE(bad_model.find(model + ": "), std::string::npos) << bad_model;
  EXPECT_NE(bad_model.find("'model' is of type int, not str"), std::string::npos) << bad_model;
}

// A checkpoint like save_checkpoint's whose weights' checksum is a string: said so, not taken for weights of
// another model.
TEST(Checkpoint, AWronglyTypedChecksumIsNamedWithTheFile) {
  const std::string dir = test::fresh_temp_dir("checkpoint", "checksum");
  ModelConfig model = load_config(test::kConfigs + "/rast-3.yaml").model;
  model.input_size = square_input(160);
  models::GraspNet net = build_model(model);
  const std::string good = dir + "/good.ckpt", bad = dir + "/bad.ckpt";
  CheckpointMeta meta;
  meta.model = model.name;
  meta.architecture = name_of(model.architecture);
  meta.anchors = model.anchors;
  meta.input_size = model.input_size;
  save_checkpoint(good, net, nullptr, meta);

  torch::serialize::InputArchive saved;
  saved.load_from(good);
  torch::serialize::OutputArchive rewritten;
  for (const std::string& key : saved.keys()) {
    if (key == "weights") {
      torch::serialize::OutputArchive weights;
      net->save(weights);
      rewritten.write(key, weights);
    } else if (key == "weights_checksum") {
      rewritten.write(key, c10::IValue(std::string("0")));
    } else {
      c10::IValue value;
      ASSERT_TRUE(saved.try_read(key, value)) << key;
      rewritten.write(key, value);
    }
  }
  rewritten.save_to(bad);

  models::GraspNet copy = build_model(model);
  EXPECT_EQ(test::runtime_error_of([&] { load_checkpoint(good, copy, nullptr, model.name); }, "none"), "none");
  const std::string error = test::runtime_error_of([&] { load_checkpoint(bad, copy, nullptr, model.name); });
  EXPECT_NE(error.find(bad + ": ragrasp checkpoint whose 'weights_checksum' is of type str, not int"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace ragrasp
