#include "nb/app/app.h"

#include <malloc.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <thread>

#include "nb/base/error.h"

namespace nb {
namespace {
int g_threads = 1;

void apply_process_settings(int threads) {
  // glibc's default thresholds return large conv buffers to the OS after every op, which makes conv nets
  // several times slower (README, Building).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  cv::setNumThreads(threads);
  Eigen::setNbThreads(threads);
}
}  // namespace

int app_threads() { return g_threads; }

int run_app(CLI::App& cli, int argc, char** argv, const std::function<int()>& body,
            const std::function<void(int)>& set_threads) {
  int threads = 0;
  bool parse_only = false;
  cli.add_option("--threads", threads, "Worker threads (0 = all hardware threads)")->check(CLI::NonNegativeNumber);
  cli.add_flag("--parse-only", parse_only, "Only check that the command line parses, then exit (0: it does)");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }
  if (parse_only) return 0;
  g_threads = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  apply_process_settings(g_threads);
  try {
    if (set_threads) set_threads(g_threads);  // may refuse a malformed setting (NB_CPU_CACHE_MIB)
    return body();
  } catch (const Error& e) {
    std::cerr << cli.get_name() << ": error: " << e.what() << "\n";
  } catch (const std::filesystem::filesystem_error& e) {  // names the path and the system's reason
    std::cerr << cli.get_name() << ": error: " << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << cli.get_name() << ": internal error: " << e.what() << "\n";
  }
  return 1;
}

}  // namespace nb
