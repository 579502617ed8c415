// Appearance of the synthetic town: procedural textures in world units (so every view of a point sees
// the same colour), a per-object seed so places differ, fixed sun and sky lighting with no
// view-dependent terms, and the sky.
#pragma once
#include <vector>

#include <Eigen/Core>

#include "nb/synth/world.h"

namespace nb::synth {

// Linear RGB in [0, 1] of the surface at `hit`; `footprint` is the pixel's size on the surface (m).
Eigen::Vector3f shade(const World& world, const Hit& hit, float footprint, const std::vector<Box>* extra = nullptr);
// Colour of a ray that hits nothing (direction in the map frame, y down).
Eigen::Vector3f sky(const Eigen::Vector3f& direction, uint32_t seed);

}  // namespace nb::synth
