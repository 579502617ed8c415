// A one-line text progress bar on stderr for long command-line steps ("label [#####.....]  50%").
#pragma once
#include <string>

namespace nb::place {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool enabled = true);
  void update(double fraction);  // redraws only when the shown percentage changes
  void done();                   // 100 % and a newline

 private:
  std::string label_;
  bool enabled_;
  int shown_ = -1;
};

}  // namespace nb::place
