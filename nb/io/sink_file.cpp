#include "nb/io/sink_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "nb/base/error.h"

namespace nb {

void write_through_sink(const std::string& path, const std::string& what,
                        const std::function<void(const ByteSink&)>& produce) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot write ", what, ": cannot create ", path, ": ", std::strerror(errno));
  int error = 0;
  const ByteSink sink = [&](const void* data, size_t n) -> size_t {
    const char* p = static_cast<const char*>(data);
    for (size_t left = n; left > 0 && error == 0;) {
      const ssize_t w = ::write(fd, p, left);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        error = w < 0 ? errno : EIO;
      } else {
        p += w;
        left -= static_cast<size_t>(w);
      }
    }
    return n;
  };
  try {
    produce(sink);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (error == 0 && ::fsync(fd) != 0) error = errno;  // on disk before a rename makes it the file
  if (::close(fd) != 0 && error == 0) error = errno;
  if (error != 0) fail("cannot write ", what, ": ", std::strerror(error));
}

}  // namespace nb
