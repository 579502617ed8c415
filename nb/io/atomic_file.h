// Atomic output: write to a temporary file beside the target, then rename, so readers never see a partial file.
#pragma once
#include <functional>
#include <iosfwd>
#include <string>

namespace nb {

// Calls `write` on a stream to "<path>.tmp.<pid>", flushes, checks for errors and renames over `path`.
// Creates missing parent directories. Throws nb::Error naming the path on failure.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for writers that take a file name (cv::imwrite, torch::save): `write(tmp_path)`.
void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace nb
