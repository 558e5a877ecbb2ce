#include "curb/core/load_config.hpp"

#include <fstream>
#include <sstream>

namespace curb {

Result<std::string> ReadConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError(path + ": cannot open config file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace curb
