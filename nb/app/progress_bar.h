// One-line progress on stderr for long command-line work: label, bar, count, rate, ETA and named values.
// Redrawn in place on a terminal; on a pipe (logs, nohup) a plain line per 10 % or per update with values.
#pragma once
#include <chrono>
#include <map>
#include <string>

namespace nb {

class ProgressBar {
 public:
  // Counts run from `start` (a resumed run) to `total`; a disabled bar prints nothing.
  ProgressBar(std::string label, long long total, long long start = 0, bool enabled = true);
  // `done` of `total` are finished; `terms` are shown in key order.
  void update(long long done, const std::map<std::string, double>& terms = {});
  // Ends the in-place line (before other output).
  void break_line();
  // Shows the total and ends the line.
  void finish();
  double rate_per_second() const { return rate_; }

 private:
  std::string label_;
  long long total_, last_done_;
  std::chrono::steady_clock::time_point last_time_;
  double rate_ = 0;
  bool enabled_, tty_, dirty_ = false;
  int shown_percent_ = -1;
};

}  // namespace nb
