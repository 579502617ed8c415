// Loop constraints from the two crossed windows (nb::crossed_windows), as the paper builds them: the edges
// of those windows that join the two places become loop edges of the global graph.
#pragma once
#include <vector>

#include "backend/pose_graph/pose_graph.h"
#include "nb/geometry/window_edges.h"

namespace nb {

// Of the edges predicted on crossed windows (WindowEdge::window = the window's first frame), those with
// exactly one end at the window's first frame, as graph edges (kind loop) measuring T_from_to.
std::vector<posegraph::Edge> crossed_loop_edges(const std::vector<WindowEdge>& edges, const Mat6& information);

}  // namespace nb
