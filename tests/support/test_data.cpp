#include "support/test_data.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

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

std::string shared_temp_dir(const std::string& name, const std::vector<std::string>& inputs,
                            const std::function<void(const std::string&)>& make) {
  std::string key;
  for (const std::string& input : inputs)
    key += input + ":" + std::to_string(fs::last_write_time(input).time_since_epoch().count()) + ";";
  char hash[17];
  std::snprintf(hash, sizeof(hash), "%016zx", std::hash<std::string>{}(key));
  const fs::path dir = fs::temp_directory_path() / ("nb_test_shared_" + name + "_" + hash);
  const std::string lock_path = dir.string() + ".lock";
  const int fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd < 0 || ::flock(fd, LOCK_EX) != 0) throw std::runtime_error("cannot lock " + lock_path);
  const fs::path done = dir / ".complete";
  if (!fs::exists(done)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    try {
      make(dir.string());
      std::ofstream(done.string()) << "made by pid " << ::getpid() << "\n";
    } catch (...) {
      ::close(fd);
      throw;
    }
  }
  ::close(fd);  // releases the lock
  return dir.string();
}

}  // namespace nb::test
