#include "nb/refine/pose_refinement_options.h"

#include "nb/base/error.h"

namespace nb {

DirectAlignmentOptions PoseRefinementOptions::direct() const {
  DirectAlignmentOptions o;
  o.levels = levels;
  o.iterations = iterations;
  o.brightness = brightness;
  return o;
}

std::string PoseRefinementOptions::describe() const {
  if (!enabled()) return "off";
  std::string s = method + ", levels";
  for (const int level : levels) s += " " + std::to_string(level);
  s += ", " + std::to_string(iterations) + " iterations each";
  if (method == "direct") s += brightness ? ", affine brightness" : ", no brightness change";
  return s;
}

void check_refinement_method(const std::string& method, const std::string& where) {
  if (method != "direct" && method != "adam")
    fail(where, ": refinement method '", method, "' (must be direct or adam)");
}

}  // namespace nb
