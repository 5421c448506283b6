#include "tests/support.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace sae::test {

std::string shared_data_dir() {
  if (const char* env = std::getenv("SAE_SHARED_DATA")) return env;
  return SAE_SHARED_DATA_DIR;
}

bool shared_data_available(const std::string& relative) {
  const std::string path = shared_data_dir() + "/" + relative;
  if (std::filesystem::exists(path)) return true;
  std::printf("SKIPPED: shared dataset %s is absent\n", path.c_str());
  return false;
}

std::string source_dir() { return SAE_SOURCE_DIR; }
std::string tools_dir() { return SAE_TOOLS_DIR; }

std::string temporary_dir(const std::string& name) {
  const auto path = std::filesystem::temp_directory_path() / ("sae-test-" + name);
  std::filesystem::remove_all(path);
  std::filesystem::create_directories(path);
  return path.string();
}

}  // namespace sae::test
