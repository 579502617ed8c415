// Chordal initialisation (Carlone et al., ICRA 2015): rotations by linear least squares on the
// rotation matrices (sum w |R_j - R_i R_ij|_F^2) projected to SO(3), then translations by linear
// least squares with those rotations fixed. Avoids the local minima that odometry starts fall into.
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"

namespace nb::posegraph {

// Replaces the poses of all non-gauge nodes; gauge nodes keep theirs. Edge weights come from the
// (PSD-projected) information: the mean eigenvalue of the rotation block for rotations, the full
// translation block for translations. Edges with left_out[k] (when given) are not used. Throws
// nb::Error if the graph is not connected to the gauge.
void chordal_initialisation(PoseGraph& graph, const std::vector<bool>& left_out = {});

// The chordal start without the loops that contradict it (chordal least squares has no kernel, so a
// false loop would bend the whole start): after each chordal solve the loop-rejection rule of
// update_rejected_loops (robust.h) on e^T Omega e at that start, then the start recomputed, until the
// set of left-out loops stops changing or after `rounds` recomputations. Returns left_out per edge.
std::vector<bool> robust_chordal_initialisation(PoseGraph& graph, double reject_chi2, int rounds);

}  // namespace nb::posegraph
