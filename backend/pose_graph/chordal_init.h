// Chordal initialisation (Carlone et al., ICRA 2015): rotations by linear least squares on the
// rotation matrices (sum w |R_j - R_i R_ij|_F^2) projected to SO(3), then translations by linear
// least squares with those rotations fixed. Avoids the local minima that odometry starts fall into.
#pragma once
#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

// Replaces the poses of all non-gauge nodes; gauge nodes keep theirs. Edge weights come from the
// (PSD-projected) information: the mean eigenvalue of the rotation block for rotations, the full
// translation block for translations. Throws nb::Error if the graph is not connected to the gauge.
void chordal_initialisation(PoseGraph& graph);

}  // namespace nb::posegraph
