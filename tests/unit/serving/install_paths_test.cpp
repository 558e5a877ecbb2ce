// Where curbd finds its files (curb/serving/install_paths.hpp), on directory trees laid out as a
// checkout and as an installed prefix in a temporary directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "curb/serving/install_paths.hpp"

namespace curb::serving {
namespace {
namespace fs = std::filesystem;

class InstallPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("curb_install_paths_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "prefix" / "bin");
    fs::create_directories(root_ / "prefix" / "share" / "curb" / "config");
    fs::create_directories(root_ / "checkout" / "build" / "bin");
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(InstallPaths, AnInstalledProgramUsesItsPrefixsShareCurb) {
  EXPECT_EQ(DataRoot(root_ / "prefix" / "bin" / "curbd", nullptr), root_ / "prefix" / "share" / "curb");
}

TEST_F(InstallPaths, ABuildTreeProgramUsesTheWorkingDirectory) {
  // build/bin has no ../share/curb: a checkout's programs run from the repository root.
  EXPECT_EQ(DataRoot(root_ / "checkout" / "build" / "bin" / "curbd", nullptr), fs::current_path());
  EXPECT_EQ(DataRoot(root_ / "elsewhere" / "curbd", ""), fs::current_path());
}

TEST_F(InstallPaths, CurbDataDirWins) {
  EXPECT_EQ(DataRoot(root_ / "prefix" / "bin" / "curbd", (root_ / "checkout").c_str()), root_ / "checkout");
}

TEST_F(InstallPaths, TheSystemConfigIsReadFirstWhenItExists) {
  const fs::path share = root_ / "prefix" / "share" / "curb";
  const fs::path etc = root_ / "etc" / "curbd.yaml";
  EXPECT_EQ(DefaultCurbdConfigPath(share, etc), (share / "config" / "curbd.yaml").string());
  fs::create_directories(etc.parent_path());
  std::ofstream(etc) << "backend: rule_based\n";
  EXPECT_EQ(DefaultCurbdConfigPath(share, etc), etc.string());
}

TEST_F(InstallPaths, RelativeConfigPathsAreResolvedAgainstTheDataRoot) {
  CurbdConfig c;
  c.model_dir = "models/default";
  c.rule_based_config = "/etc/curb/rule_based.yaml";
  c.fastdds_profile_file = "";
  ResolveConfigPaths(root_ / "prefix" / "share" / "curb", &c);
  EXPECT_EQ(c.model_dir, (root_ / "prefix" / "share" / "curb" / "models" / "default").string());
  EXPECT_EQ(c.rule_based_config, "/etc/curb/rule_based.yaml") << "absolute paths stay";
  EXPECT_EQ(c.fastdds_profile_file, "") << "\"\" (Fast DDS's defaults) stays";
}

}  // namespace
}  // namespace curb::serving
