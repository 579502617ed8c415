#include "nb/io/atomic_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "nb/base/error.h"

namespace nb {
namespace fs = std::filesystem;

void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  // Keep the extension last: writers such as cv::imwrite pick the format from it.
  const std::string tmp = (target.parent_path() / (".tmp." + std::to_string(::getpid()) + "." +
                                                   target.filename().string()))
                              .string();
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    fail("cannot write ", path, ": rename failed: ", ec.message());
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  write_path_atomic(path, [&](const std::string& tmp) {
    std::ofstream out(tmp);
    if (!out) fail("cannot open ", tmp, " for writing");
    write(out);
    out.flush();
    if (!out) fail("error while writing ", path);
  });
}

}  // namespace nb
