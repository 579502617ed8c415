#include "backend/place_recognition/progress_bar.h"

#include <algorithm>
#include <cstdio>

namespace nb::place {

ProgressBar::ProgressBar(std::string label, bool enabled) : label_(std::move(label)), enabled_(enabled) {}

void ProgressBar::update(double fraction) {
  const int percent = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * 100);
  if (!enabled_ || percent == shown_) return;
  shown_ = percent;
  const int width = 40, filled = percent * width / 100;
  std::fprintf(stderr, "\r%s [%s%s] %3d%%", label_.c_str(), std::string(static_cast<size_t>(filled), '#').c_str(),
               std::string(static_cast<size_t>(width - filled), '.').c_str(), percent);
  std::fflush(stderr);
}

void ProgressBar::done() {
  update(1.0);
  if (enabled_) std::fprintf(stderr, "\n");
}

}  // namespace nb::place
