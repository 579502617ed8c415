#include "train/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

namespace nb {

ProgressBar::ProgressBar(long long total, long long start)
    : total_(total), last_step_(start), last_time_(std::chrono::steady_clock::now()), tty_(isatty(STDERR_FILENO) != 0) {}

void ProgressBar::update(long long step, const std::map<std::string, double>& terms) {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_time_).count();
  if (step > last_step_ && dt > 0) {
    const double r = static_cast<double>(step - last_step_) / dt;
    rate_ = rate_ > 0 ? 0.7 * rate_ + 0.3 * r : r;  // smoothed over updates
  }
  last_step_ = step;
  last_time_ = now;
  constexpr int kWidth = 24;
  const double frac = total_ > 0 ? static_cast<double>(step) / static_cast<double>(total_) : 0;
  const int fill = static_cast<int>(frac * kWidth);
  const long long eta = rate_ > 0 ? static_cast<long long>(static_cast<double>(total_ - step) / rate_) : 0;
  std::ostringstream os;
  os << '[' << std::string(fill, '=') << (fill < kWidth ? ">" : "") << std::string(std::max(0, kWidth - fill - 1), ' ')
     << "] " << step << '/' << total_;
  char buf[96];
  std::snprintf(buf, sizeof buf, " %.2f it/s ETA %lld:%02lld:%02lld", rate_, eta / 3600, eta / 60 % 60, eta % 60);
  os << buf;
  for (const auto& [k, v] : terms) {
    std::snprintf(buf, sizeof buf, " %s %.4g", k.c_str(), v);
    os << buf;
  }
  if (tty_) {
    std::cerr << '\r' << os.str() << "\033[K" << std::flush;
    dirty_ = true;
  } else {
    std::cerr << os.str() << '\n';
  }
}

void ProgressBar::break_line() {
  if (dirty_) std::cerr << '\n';
  dirty_ = false;
}

}  // namespace nb
