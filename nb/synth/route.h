// Routes through the synthetic town: a walk over the street grid (right-hand lane, rounded corners),
// a smooth speed profile (slower in turns) sampled at 10 Hz, and small pitch, roll and bounce.
#pragma once
#include <cstdint>
#include <vector>

#include "nb/geometry/se3.h"
#include "nb/synth/street_grid.h"
#include "nb/synth/synth_options.h"

namespace nb::synth {

struct RouteOptions {
  RouteKind kind = RouteKind::loop;
  int frames = 200;
  double rate_hz = 10;
  double min_speed = 3, max_speed = 15;  // m/s
  double camera_height = 1.65;           // m above the road
  double turn_radius = 8;                // m, of the lane's arc at a corner
  double turn_speed = 5.5;               // m/s in corners (3.8 m/s^2 sideways)
  double acceleration = 2.5;             // m/s^2, the most it speeds up or brakes
};

// T_map_cam of the left camera for each frame (map frame: x east, y down, z north; ground y = 0).
std::vector<Pose> make_route(const StreetGrid& streets, const RouteOptions& options, uint64_t seed);

}  // namespace nb::synth
