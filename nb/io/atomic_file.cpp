#include "nb/io/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "nb/base/error.h"
#include "nb/io/path_checks.h"

namespace nb {
namespace fs = std::filesystem;

void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);  // follows symlinks
  if (fs::is_directory(status)) fail("cannot write ", path, ": is a folder");
  // Renaming onto a device node or a pipe would replace it (as root, even /dev/full) with a plain file.
  if (fs::exists(status) && !fs::is_regular_file(status)) return write(path);
  // Through a symlink the file it names is replaced, so the link stays.
  const fs::path target =
      fs::is_symlink(fs::symlink_status(path, ec)) && fs::exists(status) ? fs::canonical(path) : fs::path(path);
  if (target.has_parent_path()) create_output_dir(target.parent_path().string());
  // Keep the extension last: writers such as cv::imwrite pick the format from it.
  const std::string tmp =
      (target.parent_path() / (".tmp." + std::to_string(::getpid()) + "." + target.filename().string())).string();
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    const std::string reason = ec.message();
    fs::remove(tmp, ec);
    fail("cannot write ", path, ": rename failed: ", reason);
  }
}

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  write_path_atomic(path, [&](const std::string& tmp) {
    // errno is what the stream's system calls left; cleared first so that a stale value is never reported.
    const auto reason = [] { return errno ? std::string(": ") + std::strerror(errno) : std::string(); };
    errno = 0;
    std::ofstream out(tmp);
    if (!out) fail("cannot write ", path, reason());
    write(out);
    out.close();
    if (!out) fail("error while writing ", path, reason());
  });
}

size_t remove_stale_temporaries(const std::string& dir) {
  std::error_code ec;
  size_t removed = 0;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().filename().string().rfind(".tmp.", 0) == 0) removed += fs::remove(entry.path(), ec);
  return removed;
}

}  // namespace nb
