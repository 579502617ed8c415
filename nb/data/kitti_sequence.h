// Reader of one KITTI odometry sequence: <root>/sequences/XX/{image_0..3, calib.txt, times.txt} and
// <root>/poses/XX.txt (ground truth, optional). The synthetic world (nb_synth) writes the same layout;
// images are NNNNNN.png, or NNNNNN.pnm (binary PNM, fast to decode) in nb_prepare's frame caches.
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nb/data/kitti_calib.h"
#include "nb/geometry/se3.h"

namespace nb {

class KittiSequence {
 public:
  // root: the folder holding sequences/ and poses/; seq: "00".."21" (or any folder name).
  // Reads times.txt (required), calib.txt (required unless allow_missing_calib) and poses (if present).
  // The native image size is read from the first image of camera 2 (or 0).
  KittiSequence(const std::string& root, const std::string& seq, bool allow_missing_calib = false);

  const std::string& name() const { return seq_; }
  const std::string& dir() const { return dir_; }
  size_t size() const { return times_.size(); }
  const std::vector<double>& times() const { return times_; }
  bool has_calib() const { return calib_.has_value(); }
  const KittiCalib& calib() const;  // at the native image size
  int width() const { return width_; }
  int height() const { return height_; }
  // Ground truth T_world_cam0 per frame; empty if poses/XX.txt is absent.
  const std::vector<Pose>& poses() const { return poses_; }
  bool has_poses() const { return !poses_.empty(); }

  std::string image_path(int camera, size_t frame) const;
  // Frames of `camera` whose image exists (for partial folders).
  std::vector<size_t> available_frames(int camera) const;
  // Image of `camera` (0-3) at `frame`, resized to (width, height) if given (0 = native), as 8-bit
  // BGR (colour = true; grey images are expanded) or grey. Missing or unreadable, or of another size or format
  // (channels, bits) than the camera's first frame: nb::Error with the path (and the first frame's).
  cv::Mat image(int camera, size_t frame, bool colour = true, int width = 0, int height = 0) const;
  // Ground-truth depth of `camera` (depth_<camera>/NNNNNN.png, KITTI's 16-bit depth x 256, as nb_synth
  // writes it): CV_32F metres, 0 = unknown, resized (nearest) to (width, height) if given. Missing
  // file: nb::Error with the path (check has_depth first).
  std::string depth_path(int camera, size_t frame) const;
  bool has_depth(int camera, size_t frame) const;
  cv::Mat depth(int camera, size_t frame, int width = 0, int height = 0) const;
  // Intrinsics of `camera` for images resized to (width, height) (0 = native).
  PinholeCamera camera(int camera, int width = 0, int height = 0) const;

 private:
  std::string root_, seq_, dir_;
  std::string image_ext_;  // ".png" or ".pnm", from the files present
  std::vector<double> times_;
  std::optional<KittiCalib> calib_;
  std::vector<Pose> poses_;
  int width_ = 0, height_ = 0;
  // Per camera, its first frame's size and OpenCV type, which every frame of that camera must have.
  struct ImageFormat {
    int width = 0, height = 0, type = -1;
    std::string first;  // that frame's path
  };
  std::array<ImageFormat, 4> formats_;
};

// "<root>/sequences/<seq>" and "<root>/poses/<seq>.txt".
std::string kitti_sequence_dir(const std::string& root, const std::string& seq);
std::string kitti_pose_path(const std::string& root, const std::string& seq);
// Reads times.txt: one timestamp (seconds) a line.
std::vector<double> read_kitti_times(const std::string& path);

}  // namespace nb
