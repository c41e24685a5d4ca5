// A ragrasp checkpoint whose metadata keys hold values of the wrong type: the error names the file and the key.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <string>

#include "error_message.h"
#include "ragrasp/io/checkpoint.h"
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

}  // namespace
}  // namespace ragrasp
