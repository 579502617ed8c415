// One-line training progress: bar, step, it/s, ETA and the loss terms. Redrawn in place on a terminal,
// a plain line per update otherwise (logs, nohup).
#pragma once
#include <chrono>
#include <map>
#include <string>

namespace nb {

class ProgressBar {
 public:
  ProgressBar(long long total, long long start);
  // Step `step` is done; `terms` are shown in key order.
  void update(long long step, const std::map<std::string, double>& terms);
  // Ends the in-place line (before other output).
  void break_line();
  double its_per_second() const { return rate_; }

 private:
  long long total_, last_step_;
  std::chrono::steady_clock::time_point last_time_;
  double rate_ = 0;
  bool tty_, dirty_ = false;
};

}  // namespace nb
