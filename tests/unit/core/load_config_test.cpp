// LoadConfig / ParseConfig / ReadConfigFile (client/core/src/load_config.cpp): a file is read
// whole and parsed strictly; errors name the file and the key.
#include "curb/core/load_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace curb {
namespace {

struct Sample {
  double horizon_s = 5.0;
  int threads = 1;
  std::string text;    // the text the parse function was given
  std::string origin;  // the origin it was given
};

void ReadSample(ConfigReader& r, Sample& s) {
  r.Require("horizon_s");
  r.Get("horizon_s", s.horizon_s, 0.5, 20.0);
  r.Get("threads", s.threads, 1, 64);
}

Result<Sample> ParseSample(const std::string& yaml_text, const std::string& origin) {
  Sample initial;
  initial.text = yaml_text;
  initial.origin = origin;
  return ParseConfig(yaml_text, origin, &ReadSample, initial);
}

class LoadConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("curb_load_config_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(LoadConfigTest, ReadsTheFileAndGivesItsTextAndPathToTheParser) {
  const std::string text = "# a comment\nhorizon_s: 4.5\nthreads: 3\n";
  const std::string path = Write("ok.yaml", text);
  const auto loaded = LoadConfig(path, &ParseSample);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_DOUBLE_EQ(loaded->horizon_s, 4.5);
  EXPECT_EQ(loaded->threads, 3);
  EXPECT_EQ(loaded->text, text);
  EXPECT_EQ(loaded->origin, path);
}

TEST_F(LoadConfigTest, MissingFileIsNotFoundNamingThePath) {
  const std::string path = (dir_ / "absent.yaml").string();
  const auto loaded = LoadConfig(path, &ParseSample);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(loaded.status().message(), path + ": cannot open config file");
  EXPECT_EQ(ReadConfigFile(path).status(), loaded.status());
}

TEST_F(LoadConfigTest, UnknownKeyNamesFileAndKey) {
  const std::string path = Write("unknown.yaml", "horizon_s: 4.5\nthread: 3\n");
  const auto loaded = LoadConfig(path, &ParseSample);
  ASSERT_FALSE(loaded.ok());
  EXPECT_EQ(loaded.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(loaded.status().message().find(path + ": thread (line 2): unknown key"), std::string::npos)
      << loaded.status().message();
}

TEST_F(LoadConfigTest, WrongTypeOutOfRangeAndMissingKeysNameFileAndKey) {
  const auto wrong = LoadConfig(Write("type.yaml", "horizon_s: far\n"), &ParseSample);
  EXPECT_EQ(wrong.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(wrong.status().message().find("type.yaml: horizon_s (line 1): expected a number"), std::string::npos)
      << wrong.status().message();
  const auto range = LoadConfig(Write("range.yaml", "horizon_s: 4\nthreads: 65\n"), &ParseSample);
  EXPECT_EQ(range.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(range.status().message().find("range.yaml: threads (line 2): value 65 out of range"), std::string::npos)
      << range.status().message();
  const auto missing = LoadConfig(Write("missing.yaml", "threads: 2\n"), &ParseSample);
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("missing.yaml: horizon_s: required key is missing"), std::string::npos)
      << missing.status().message();
}

TEST_F(LoadConfigTest, NonMappingAndDirectoryAreInvalidArgument) {
  const auto list = LoadConfig(Write("list.yaml", "[1, 2]\n"), &ParseSample);
  EXPECT_EQ(list.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(list.status().message().find("expected a YAML mapping"), std::string::npos) << list.status().message();
  const auto dir = LoadConfig(dir_.string(), &ParseSample);
  EXPECT_EQ(dir.status().code(), StatusCode::kInvalidArgument) << dir.status().ToString();
}

}  // namespace
}  // namespace curb
