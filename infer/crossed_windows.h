// Loop constraints from the two crossed windows (nb::crossed_windows), as the paper builds them: the edges
// of those windows that join the two places become loop edges of the global graph; their starts for the
// direct refinement from a metric loop pose (PnP).
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"
#include "nb/geometry/window_edges.h"

namespace nb {

// Of the edges predicted on crossed windows (WindowEdge::window = the window's first frame), those with
// exactly one end at the window's first frame, as graph edges (kind loop) measuring T_from_to.
std::vector<posegraph::Edge> crossed_loop_edges(const std::vector<WindowEdge>& edges, const Mat6& information);

// The joining edges of a loop's two crossed windows (crossed_windows(earlier, later, N)), started for the
// refinement from a metric loop pose instead of the pose net: frames near `earlier` placed by the odometry
// T_world_cam, frames near `later` by the odometry relative to `later`, put at T_earlier_later from `earlier`.
std::vector<WindowEdge> crossed_edges_from_loop_pose(int earlier, int later, const Pose& T_earlier_later,
                                                     const std::vector<Pose>& odometry, int N);

}  // namespace nb
