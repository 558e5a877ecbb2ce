// WriteFileAtomically / ReplaceFileAtomically (client/core/src/atomic_file.cpp): whole or not at
// all, errors naming the path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "curb/core/atomic_file.hpp"

namespace curb {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("curb_atomic_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

TEST_F(AtomicFile, ReplacesTheContentAndLeavesNoTemporaryFile) {
  const std::string p = Path("a.json");
  ASSERT_TRUE(WriteFileAtomically(p, "old").ok());
  ASSERT_TRUE(WriteFileAtomically(p, std::string(100000, 'x')).ok());
  EXPECT_EQ(Read(p), std::string(100000, 'x'));
  EXPECT_FALSE(std::filesystem::exists(TemporaryPathFor(p)));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir_), std::filesystem::directory_iterator()), 1);
}

TEST_F(AtomicFile, AFailedWriteKeepsTheOldFile) {
  const std::string p = Path("model.yaml");
  ASSERT_TRUE(WriteFileAtomically(p, "old").ok());
  const Status s = ReplaceFileAtomically(p, [](const std::string& tmp) {
    std::ofstream(tmp) << "half";
    return DataLossError("the writer failed");
  });
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(Read(p), "old");
  EXPECT_FALSE(std::filesystem::exists(TemporaryPathFor(p)));
}

TEST_F(AtomicFile, AMissingDirectoryIsNamed) {
  const std::string p = Path("no/such/dir/out.json");
  const Status s = WriteFileAtomically(p, "x");
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_NE(s.message().find(p), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace curb
