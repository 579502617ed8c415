// Noise simulator for tests and bench_posegraph (not part of the back-end): paper-shaped windowed pose
// graphs from a ground-truth trajectory, with drifting odometry, true loops and optional false loops.
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"

namespace nb::test {

// Every frame a node; every ordered pair of frames inside each window of N consecutive frames a local
// edge (N(N-1) per window, so 12 edges at an interior node for N = 3), measured on a drifting odometry
// with noise; loop edges between frames close in space but far apart in time, measured on the ground
// truth; false loops between far-apart frames claimed to be at the same place.
struct WindowedGraphOptions {
  int window = 3;                  // N
  double odom_trans_noise = 0.01;  // m, per frame step, std of each component
  double odom_rot_noise = 2e-4;    // rad
  double drift_yaw = 1e-4;         // rad per frame: systematic rotation bias about the camera y axis
  double drift_scale = 0.005;      // relative translation bias per frame step
  double edge_trans_noise = 0.01;  // extra noise of each window edge (different windows disagree)
  double edge_rot_noise = 2e-4;
  double loop_radius = 4.0;  // m: ground-truth distance below which two frames make a loop
  int loop_min_gap = 300;    // frames
  int loop_stride = 25;      // at most one loop per this many frames (the closest candidate)
  double loop_trans_noise = 0.05;
  double loop_rot_noise = 2e-3;
  int false_loops = 0;
  double false_loop_min_distance = 50.0;  // m
  unsigned seed = 1;
};

struct WindowedGraph {
  posegraph::PoseGraph graph;      // nodes = chained odometry (the drifted start), node 0 fixed
  std::vector<Pose> odometry;      // the drifting trajectory the local edges measure
  std::vector<size_t> true_loops;  // edge indices
  std::vector<size_t> false_loops;
};

WindowedGraph make_windowed_graph(const std::vector<Pose>& T_world_cam, const WindowedGraphOptions& options);

}  // namespace nb::test
