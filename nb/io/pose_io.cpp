#include "nb/io/pose_io.h"

#include <cmath>
#include <iomanip>
#include <ostream>

#include "nb/base/error.h"
#include "nb/geometry/quaternion.h"
#include "nb/io/atomic_file.h"
#include "nb/io/line_reader.h"
#include "nb/io/pose_checks.h"

namespace nb {
namespace {

Pose pose_from_row_major(const double* v) {
  Pose T = Pose::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = v[4 * r + c];
    T.translation()(r) = v[4 * r + 3];
  }
  return T;
}

size_t expected_columns(PoseFormat f) {
  switch (f) {
    case PoseFormat::kitti:
      return 12;
    case PoseFormat::kitti_indexed:
      return 13;
    case PoseFormat::tum:
      return 8;
    case PoseFormat::detect:
      break;
  }
  return 0;
}

const char* format_name(PoseFormat f) {
  switch (f) {
    case PoseFormat::kitti:
      return "KITTI (12 columns)";
    case PoseFormat::kitti_indexed:
      return "indexed KITTI (13 columns)";
    case PoseFormat::tum:
      return "TUM (8 columns)";
    case PoseFormat::detect:
      break;
  }
  return "?";
}

// A pose that the metrics and solvers can use, else an error naming the line and the frame.
void check_pose(const LineReader& reader, const Pose& T, long frame) {
  for (const std::string& problem : {rotation_problem(T.linear()), translation_problem(T.translation())})
    if (!problem.empty()) reader.error("frame " + std::to_string(frame) + ": " + problem);
}

}  // namespace

PoseFormat parse_pose_format(const std::string& name) {
  if (name == "kitti") return PoseFormat::kitti;
  if (name == "kitti13") return PoseFormat::kitti_indexed;
  if (name == "tum") return PoseFormat::tum;
  if (name == "auto") return PoseFormat::detect;
  fail("unknown pose format '", name, "' (expected kitti, kitti13, tum or auto)");
}

Trajectory read_trajectory(const std::string& path, PoseFormat format) {
  LineReader reader(path);
  Trajectory traj;
  std::string line;
  while (reader.next(line)) {
    const std::vector<double> v = reader.numbers(line);
    if (format == PoseFormat::detect) {
      if (v.size() == 12)
        format = PoseFormat::kitti;
      else if (v.size() == 13)
        format = PoseFormat::kitti_indexed;
      else if (v.size() == 8)
        format = PoseFormat::tum;
      else
        reader.error("cannot tell the pose format from " + std::to_string(v.size()) +
                     " columns (expected 12 for KITTI, 13 for indexed KITTI, 8 for TUM)");
    }
    if (v.size() != expected_columns(format))
      reader.error("expected " + std::to_string(expected_columns(format)) + " numbers for " + format_name(format) +
                   ", got " + std::to_string(v.size()));
    switch (format) {
      case PoseFormat::kitti:
        traj.frames.push_back(static_cast<long>(traj.poses.size()));
        traj.poses.push_back(pose_from_row_major(v.data()));
        break;
      case PoseFormat::kitti_indexed: {
        if (!(v[0] >= 0 && v[0] <= 1e9) || v[0] != std::floor(v[0]))
          reader.error("frame index must be an integer in [0, 1e9]");
        const long frame = static_cast<long>(v[0]);
        if (!traj.frames.empty() && frame <= traj.frames.back())
          reader.error("frame indices must increase (" + std::to_string(frame) + " after " +
                       std::to_string(traj.frames.back()) + ")");
        traj.frames.push_back(frame);
        traj.poses.push_back(pose_from_row_major(v.data() + 1));
        break;
      }
      case PoseFormat::tum: {
        const Eigen::Vector4d q(v[4], v[5], v[6], v[7]);
        const std::string problem = quaternion_problem(q);
        if (!problem.empty()) reader.error("frame " + std::to_string(traj.poses.size()) + ": " + problem);
        Pose T = Pose::Identity();
        T.translation() << v[1], v[2], v[3];
        T.linear() = quaternion_to_rotation(q);
        traj.frames.push_back(static_cast<long>(traj.poses.size()));
        traj.stamps.push_back(v[0]);
        traj.poses.push_back(T);
        break;
      }
      case PoseFormat::detect:
        break;
    }
    check_pose(reader, traj.poses.back(), traj.frames.back());
  }
  return traj;
}

void write_trajectory(const std::string& path, const Trajectory& traj, PoseFormat format) {
  if (format == PoseFormat::detect) fail("write_trajectory: a format must be given for ", path);
  write_file_atomic(path, [&](std::ostream& os) {
    os << std::setprecision(9) << std::scientific;
    for (size_t i = 0; i < traj.poses.size(); ++i) {
      const Pose& T = traj.poses[i];
      if (format == PoseFormat::tum) {
        const Eigen::Vector4d q = rotation_to_quaternion(T.linear());
        const double stamp =
            i < traj.stamps.size() ? traj.stamps[i] : static_cast<double>(i < traj.frames.size() ? traj.frames[i] : i);
        os << std::fixed << std::setprecision(6) << stamp << std::setprecision(9) << ' ' << T.translation().x() << ' '
           << T.translation().y() << ' ' << T.translation().z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' '
           << q.w() << '\n';
        continue;
      }
      if (format == PoseFormat::kitti_indexed) os << (i < traj.frames.size() ? traj.frames[i] : long(i)) << ' ';
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) os << T.linear()(r, c) << ' ';
        os << T.translation()(r) << (r == 2 ? '\n' : ' ');
      }
    }
  });
}

std::vector<Pose> read_kitti_poses(const std::string& path) { return read_trajectory(path, PoseFormat::kitti).poses; }

void write_kitti_poses(const std::string& path, const std::vector<Pose>& poses) {
  Trajectory t;
  t.poses = poses;
  write_trajectory(path, t, PoseFormat::kitti);
}

}  // namespace nb
