#include "support/test_data.h"

#include <cstdlib>
#include <unistd.h>

#include <filesystem>

namespace nb::test {
namespace fs = std::filesystem;

std::string shared_data_dir() {
  const char* env = std::getenv("NB_SHARED_DATA");
  const fs::path dir = env ? fs::path(env) : fs::path(NB_SHARED_DATA_DEFAULT);
  return fs::is_directory(dir) ? fs::canonical(dir).string() : std::string();
}

std::string shared_data(const std::string& relative) { return (fs::path(shared_data_dir()) / relative).string(); }

std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("nb_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

}  // namespace nb::test
