// Options of one synthetic stereo sequence (nb_synth): image size, length, seed, route kind, speeds and
// the optional camera realism knobs. Defaults give a clean, static, KITTI-like sequence.
#pragma once
#include <cstdint>
#include <string>

namespace nb::synth {

// loop: drives around blocks of a compact district and revisits streets in both directions.
// open: a long path that never comes back to a place (a monotone staircase through the town).
enum class RouteKind { loop, open };
RouteKind parse_route_kind(const std::string& name);  // "loop" or "open"; nb::Error otherwise
std::string route_kind_name(RouteKind kind);

struct SynthOptions {
  int width = 416, height = 128;  // output size; intrinsics are KITTI's (seq 00) scaled to it
  int frames = 200;               // at 10 Hz
  uint64_t seed = 1;              // town, route and noise all follow from it
  RouteKind route = RouteKind::loop;
  double min_speed = 3, max_speed = 15;  // m/s; the speed varies smoothly inside this range
  bool antialias = true;                 // 4 extra rays on pixels at geometric edges (textures are prefiltered anyway)
  // Realism knobs (0 = off). All are deterministic functions of seed and frame.
  double exposure = 0;      // amplitude of a slow gain drift shared by both cameras (0.2 = +-20 %)
  double noise = 0;         // std of Gaussian sensor noise, in 8-bit grey levels
  double vignetting = 0;    // brightness loss in the image corners (0.3 = 30 %)
  int moving_objects = 0;   // cars driving along the streets (they break the static-world warp; depth shows them)
  bool write_right = true;  // image_3
  bool write_depth = true;  // depth_2
  bool write_grey = false;  // image_0 / image_1: grey versions of image_2 / image_3 (same cameras)
  int threads = 0;          // frames rendered in parallel; 0 = cv::getNumThreads() (--threads; all by default)
};

}  // namespace nb::synth
