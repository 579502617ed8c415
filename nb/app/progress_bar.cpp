#include "nb/app/progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

namespace nb {

ProgressBar::ProgressBar(std::string label, long long total, long long start, bool enabled)
    : label_(std::move(label)),
      total_(total),
      last_done_(start),
      last_time_(std::chrono::steady_clock::now()),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0) {}

void ProgressBar::update(long long done, const std::map<std::string, double>& terms) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_time_).count();
  const int percent = total_ > 0 ? static_cast<int>(100 * std::clamp(done, 0LL, total_) / total_) : 0;
  // Per-item callers (thousands of frames) redraw only when the percentage moves, at the end or every 0.5 s;
  // finish() right after the last update draws nothing.
  if (terms.empty() && percent == shown_percent_ && (done == last_done_ || (done < total_ && dt < 0.5))) return;
  if (done > last_done_ && dt > 0) {
    const double r = static_cast<double>(done - last_done_) / dt;
    rate_ = rate_ > 0 ? 0.7 * rate_ + 0.3 * r : r;  // smoothed over redraws
  }
  last_done_ = done;
  last_time_ = now;
  // A log gets a line per 10 % (or per update with terms, the trainer's log interval).
  const bool logged_step = percent / 10 != shown_percent_ / 10 || done == total_;
  shown_percent_ = percent;
  if (!tty_ && !logged_step && terms.empty()) return;

  constexpr int kWidth = 24;
  const int fill = percent * kWidth / 100;
  const long long eta = rate_ > 0 ? static_cast<long long>(static_cast<double>(total_ - done) / rate_) : 0;
  std::ostringstream os;
  if (!label_.empty()) os << label_ << ' ';
  os << '[' << std::string(fill, '=') << (fill < kWidth ? ">" : "") << std::string(std::max(0, kWidth - fill - 1), ' ')
     << "] " << done << '/' << total_;
  char buf[96];
  std::snprintf(buf, sizeof buf, " %.2f/s ETA %lld:%02lld:%02lld", rate_, eta / 3600, eta / 60 % 60, eta % 60);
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

void ProgressBar::finish() {
  update(total_);
  break_line();
}

}  // namespace nb
