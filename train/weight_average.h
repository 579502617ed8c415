// The exponential moving average of the nets' weights (Polyak averaging, optim.ema_decay): the nets that
// are validated, kept and exported in place of the last step's, so one step's noise is averaged out.
#pragma once
#include <c10/core/Device.h>

#include "nb/models/depth_net.h"
#include "nb/models/pose_net.h"

namespace nb {

class WeightAverage {
 public:
  // Starts as a copy of the nets (on `device`); `decay` in (0, 1).
  WeightAverage(DepthNet& depth, PoseNet& pose, const c10::Device& device, double decay);
  // The decay applied after optimiser step `step` (1 for the first): min(decay, (1 + step) / (10 + step)),
  // so the first steps' weights, far from trained, do not weigh for hundreds of steps.
  double decay_at(long long step) const;
  // average = d * average + (1 - d) * weights (d = decay_at(step)) for every parameter and floating-point
  // buffer (batch-norm statistics); other buffers (batch counts) are copied.
  void update(DepthNet& depth, PoseNet& pose, long long step);

  DepthNet depth{nullptr};
  PoseNet pose{nullptr};

 private:
  double decay_;
};

}  // namespace nb
