// Atomic output: write to a temporary file beside the target, then rename, so readers never see a partial file.
#pragma once
#include <functional>
#include <iosfwd>
#include <string>

namespace nb {

// Calls `write` on a stream to a temporary file beside `path`, flushes, checks for errors and renames it
// over `path`. Creates missing parent directories. A target that exists and is not a regular file (a
// device such as /dev/null, a pipe) is written through, never replaced; a symlink keeps pointing at its
// file, which is replaced; a folder is an error. Throws nb::Error naming the path and the reason.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for writers that take a file name (cv::imwrite, torch::save): `write(tmp_path)`.
void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write);

// Removes from `dir` the temporary files (".tmp.<pid>.<name>") of atomic writes that a kill interrupted; a
// missing folder has none. Call it holding the folder's run lock (nb/io/run_lock.h), so that no live writer's
// temporary is there. Returns how many it removed.
size_t remove_stale_temporaries(const std::string& dir);

}  // namespace nb
