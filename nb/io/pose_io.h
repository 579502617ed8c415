// Trajectory files: KITTI (12 floats a line, 3x4 row-major [R|t] of T_world_cam), KITTI with a leading
// frame index (13 columns, frames may be missing) and TUM (`t x y z qx qy qz qw`).
#pragma once
#include <string>
#include <vector>

#include "nb/geometry/se3.h"

namespace nb {

enum class PoseFormat { kitti, kitti_indexed, tum, detect };

struct Trajectory {
  std::vector<Pose> poses;     // T_world_cam
  std::vector<long> frames;    // frame index of each pose (0, 1, ... for plain KITTI files)
  std::vector<double> stamps;  // TUM timestamps; empty for KITTI files
  size_t size() const { return poses.size(); }
};

// `detect` picks the format from the first line's column count (12, 13 or 8).
// Malformed lines raise nb::Error naming the file and line.
Trajectory read_trajectory(const std::string& path, PoseFormat format = PoseFormat::detect);
// Written atomically; `tum` needs stamps (or uses the frame index as the stamp).
void write_trajectory(const std::string& path, const Trajectory& trajectory, PoseFormat format);

// Plain KITTI convenience forms.
std::vector<Pose> read_kitti_poses(const std::string& path);
void write_kitti_poses(const std::string& path, const std::vector<Pose>& poses);

PoseFormat parse_pose_format(const std::string& name);  // "kitti", "kitti13", "tum", "auto"

}  // namespace nb
