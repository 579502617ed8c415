// The test-time pose refinement's settings (the training config's `refine` section, an export's metadata,
// nb_infer's flags): which method, at which pyramid levels, how many steps. Torch-free.
#pragma once
#include <string>
#include <vector>

#include "nb/refine/direct_alignment.h"

namespace nb {

// The settings' valid ranges, declared once for the training config's reader (and its settings reference)
// and for nb_infer's reader of an export's metadata.
struct RefinementLimits {
  static constexpr int max_level = 5, max_iterations = 10000;
  static constexpr double min_step = 1e-9, max_translation_step = 10.0, max_rotation_step = 1.0;
};

struct PoseRefinementOptions {
  // direct: Levenberg-Marquardt per frame pair on high-gradient pixels (nb/refine/direct_alignment.h);
  // adam: Adam through autograd on the training's photometric term (the reference, nb/refine/adam_refinement.h).
  std::string method = "direct";
  std::vector<int> levels;         // images 2^level times smaller, refined at in this order; empty: off
  int iterations = 10;             // steps per level (direct: at most, it stops early on a small step)
  bool brightness = true;          // direct: an affine brightness change per frame pair (exposure)
  double translation_step = 0.03;  // adam: its step at the start of each level, metres (decays linearly to 1/10)
  double rotation_step = 1e-3;     // adam: the same for the Euler angles, radians
  bool enabled() const { return !levels.empty() && iterations > 0; }
  DirectAlignmentOptions direct() const;  // levels, iterations, brightness; the other settings their defaults
  std::string describe() const;           // "direct, levels 2 1 0, 10 iterations each" or "off"
};

// Fails (naming `where`) unless method is direct or adam.
void check_refinement_method(const std::string& method, const std::string& where);

}  // namespace nb
