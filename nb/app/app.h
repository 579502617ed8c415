// The start-up routine every executable's main() goes through: threads, allocator settings,
// command-line parsing and a top-level error handler (message + non-zero exit).
#pragma once
#include <functional>

namespace CLI {
class App;
}

namespace nb {

// Parses `cli` (after adding --threads and --parse-only, which exits 0 once the line parses), applies the
// process settings and runs `body`.
// nb::Error and other exceptions become "<name>: error: <message>" and exit code 1.
// `set_threads` lets libraries that have their own thread pools (libtorch) take the thread count.
int run_app(CLI::App& cli, int argc, char** argv, const std::function<int()>& body,
            const std::function<void(int)>& set_threads = {});

// Threads chosen by --threads (0 = hardware concurrency); valid once run_app has parsed.
int app_threads();

}  // namespace nb
