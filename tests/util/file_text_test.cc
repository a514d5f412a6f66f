#include "d2delta/util/file_text.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace d2delta::util {
namespace {

using ::testing::HasSubstr;

class FileTextTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/d2delta_file_text_XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& bytes) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  std::string dir_;
};

TEST_F(FileTextTest, ReadsEveryByteAsItIs) {
  // CRLF, a NUL and more than one read buffer (16 KiB) of data.
  std::string bytes = "a\r\nb";
  bytes.push_back('\0');
  bytes += std::string(40000, 'x');
  const std::string path = Write("data.bin", bytes);
  absl::StatusOr<std::string> text = ReadFileText(path);
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_EQ(*text, bytes);
}

TEST_F(FileTextTest, MissingFileIsNotFoundNamingWhatAndPath) {
  const std::string path = dir_ + "/absent.yaml";
  absl::StatusOr<std::string> text = ReadFileText(path, "config file");
  ASSERT_EQ(text.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(text.status().message(),
              HasSubstr("config file \"" + path + "\" cannot be read: "));
  EXPECT_THAT(text.status().message(), HasSubstr("No such file"));
}

TEST_F(FileTextTest, MissingFileIsNothingSavedForIfExists) {
  absl::StatusOr<std::optional<std::string>> text =
      ReadFileIfExists(dir_ + "/cell.json");
  ASSERT_TRUE(text.ok()) << text.status();
  EXPECT_FALSE(text->has_value());
}

TEST_F(FileTextTest, EmptyFileExists) {
  absl::StatusOr<std::optional<std::string>> text =
      ReadFileIfExists(Write("empty", ""));
  ASSERT_TRUE(text.ok()) << text.status();
  ASSERT_TRUE(text->has_value());
  EXPECT_EQ(**text, "");
}

TEST_F(FileTextTest, DirectoryIsAnErrorNotNothingSaved) {
  // A state file that exists but cannot be read must never be taken for
  // "nothing saved" (the next save would overwrite what it holds).
  absl::StatusOr<std::optional<std::string>> text =
      ReadFileIfExists(dir_, "cell state file");
  ASSERT_FALSE(text.ok());
  EXPECT_THAT(text.status().message(), HasSubstr("cell state file"));
}

TEST_F(FileTextTest, PathThroughAFileIsAnErrorNotNothingSaved) {
  // ENOTDIR, not ENOENT: the code follows errno (FAILED_PRECONDITION).
  const std::string file = Write("plain", "x");
  absl::StatusOr<std::optional<std::string>> text =
      ReadFileIfExists(file + "/cell.json", "cell state file");
  EXPECT_EQ(text.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(text.status().message(), HasSubstr("Not a directory"));
}

}  // namespace
}  // namespace d2delta::util
