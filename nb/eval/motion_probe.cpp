#include "nb/eval/motion_probe.h"

#include <cmath>

#include "nb/base/error.h"
#include "nb/geometry/euler.h"

namespace nb {

void LinearFit::add(double x, double y) {
  ++n_;
  sx_ += x, sy_ += y, sxx_ += x * x, syy_ += y * y, sxy_ += x * y;
}

double LinearFit::slope() const {
  const double n = static_cast<double>(n_), vxx = sxx_ - sx_ * sx_ / n, vxy = sxy_ - sx_ * sy_ / n;
  return n_ > 1 && vxx > 0 ? vxy / vxx : 0;
}

double LinearFit::correlation() const {
  const double n = static_cast<double>(n_), vxx = sxx_ - sx_ * sx_ / n, vyy = syy_ - sy_ * sy_ / n,
               vxy = sxy_ - sx_ * sy_ / n;
  return n_ > 1 && vxx > 0 && vyy > 0 ? vxy / std::sqrt(vxx * vyy) : 0;
}

double LinearFit::slope_through_origin() const { return sxx_ > 0 ? sxy_ / sxx_ : 0; }

double LinearFit::correlation_through_origin() const {
  return sxx_ > 0 && syy_ > 0 ? sxy_ / std::sqrt(sxx_ * syy_) : 0;
}

double LinearFit::mean_ratio() const { return sx_ != 0 ? sy_ / sx_ : 0; }

MotionProbe motion_probe(const std::vector<Pose>& gt, const std::vector<Pose>& est) {
  if (gt.size() != est.size()) fail("motion probe: ", gt.size(), " ground-truth poses but ", est.size(), " estimated");
  MotionProbe p;
  for (size_t k = 1; k < gt.size(); ++k) {
    const Pose t = se3::between(gt[k - 1], gt[k]), e = se3::between(est[k - 1], est[k]);
    p.forward.add(t.translation().z(), e.translation().z());
    p.yaw.add(rotation_to_euler(t.linear()).y(), rotation_to_euler(e.linear()).y());
  }
  return p;
}

}  // namespace nb
