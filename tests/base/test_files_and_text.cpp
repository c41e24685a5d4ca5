// Files written atomically (copies too), temporary-file names and their cleanup, and the number parsers of
// ragrasp/core/text.h.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "error_message.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/text.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

TEST(Text, OneSignOnly) {
  double number = 0;
  EXPECT_TRUE(parse_number("+12.5", number));
  EXPECT_EQ(number, 12.5);
  EXPECT_TRUE(parse_number(" -12.5 ", number));
  EXPECT_EQ(number, -12.5);
  EXPECT_FALSE(parse_number("+-12.5", number));
  EXPECT_FALSE(parse_number("+", number));
  int integer = 0;
  EXPECT_TRUE(parse_integer("+3", integer));
  EXPECT_EQ(integer, 3);
  EXPECT_FALSE(parse_integer("+-3", integer));
  EXPECT_FALSE(parse_integer("--3", integer));
}

// A temporary file is `<name>.tmp.<pid>`: a data file whose name merely holds ".tmp." is not one.
TEST(Files, TemporaryFileNames) {
  EXPECT_TRUE(is_temporary_file_name("config.yaml.tmp.4242"));
  EXPECT_FALSE(is_temporary_file_name("a.tmp.b.png"));
  EXPECT_FALSE(is_temporary_file_name("config.yaml.tmp."));
  EXPECT_FALSE(is_temporary_file_name(".tmp.4242"));
  EXPECT_FALSE(is_temporary_file_name("config.yaml"));
}

// A stray file whose "pid" overflows a long is left alone, and writing beside it still works.
TEST(Files, AnOverlongPidIsNotATemporaryOfAnyProcess) {
  const test::TempDir dir("stale_pid");
  const std::string stray = dir / "config.yaml.tmp.99999999999999999999";
  test::write_text(stray, "x");
  EXPECT_NO_THROW(remove_stale_temporaries(dir.str()));
  EXPECT_NO_THROW(write_file_atomically(dir / "config.yaml", "a: 1\n"));
  EXPECT_EQ(read_text_file(dir / "config.yaml"), "a: 1\n");
  EXPECT_TRUE(fs::exists(stray));
}

// A copy replaces its target whole and leaves no temporary file; a missing source is named.
TEST(Files, CopiesAreWrittenAtomically) {
  const test::TempDir dir("copy");
  test::write_text(dir / "from.png", std::string("\x89PNG\0bytes", 10));
  test::write_text(dir / "to.png", "old, longer content than the new one");
  for (const Flush flush : {Flush::kEach, Flush::kByCaller}) {
    copy_file(dir / "from.png", dir / "to.png", flush);
    EXPECT_EQ(read_text_file(dir / "to.png"), std::string("\x89PNG\0bytes", 10));
  }
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.str())) {
    EXPECT_FALSE(is_temporary_file_name(entry.path().filename().string())) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 2);
  const std::string error = test::runtime_error_of([&] { copy_file(dir / "missing.png", dir / "to.png"); });
  EXPECT_NE(error.find("missing.png"), std::string::npos) << error;
  EXPECT_EQ(read_text_file(dir / "to.png"), std::string("\x89PNG\0bytes", 10));
}

}  // namespace
}  // namespace ragrasp
