#include "curb/serving/install_paths.hpp"

#include <cstdlib>
#include <system_error>

namespace curb::serving {
namespace fs = std::filesystem;

fs::path DataRoot(const fs::path& executable, const char* data_dir_env) {
  if (data_dir_env != nullptr && *data_dir_env != '\0') return fs::absolute(data_dir_env);
  const fs::path bin = executable.parent_path();
  if (bin.filename() == "bin") {
    const fs::path share = bin.parent_path() / "share" / "curb";
    std::error_code ec;
    if (fs::is_directory(share, ec)) return share;
  }
  return fs::current_path();
}

fs::path DataRootOfThisProcess() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return DataRoot(ec ? fs::path() : exe, std::getenv("CURB_DATA_DIR"));
}

std::string DefaultCurbdConfigPath(const fs::path& data_root, const fs::path& system_config) {
  std::error_code ec;
  if (fs::exists(system_config, ec)) return system_config.string();
  return (data_root / "config" / "curbd.yaml").string();
}

void ResolveConfigPaths(const fs::path& data_root, CurbdConfig* config) {
  for (std::string* path : {&config->model_dir, &config->rule_based_config, &config->fastdds_profile_file}) {
    if (!path->empty() && fs::path(*path).is_relative()) *path = (data_root / *path).lexically_normal().string();
  }
}

}  // namespace curb::serving
