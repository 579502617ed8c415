#include "nb/data/kitti_sequence.h"

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"
#include "nb/data/depth_png.h"
#include "nb/io/line_reader.h"
#include "nb/io/pose_io.h"

namespace nb {
namespace fs = std::filesystem;

namespace {

// "1241x376, 3 channels of 8 bits" for messages.
std::string describe_image(const cv::Mat& m) {
  const int bits = m.depth() == CV_8U || m.depth() == CV_8S ? 8 : m.depth() == CV_16U || m.depth() == CV_16S ? 16 : 32;
  return std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", " + std::to_string(m.channels()) + " channel" +
         (m.channels() == 1 ? "" : "s") + " of " + std::to_string(bits) + " bits";
}

std::string frame_file(size_t frame, const std::string& ext) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu", frame);
  return name + ext;
}

// ".pnm" where the first image file found is binary PNM (nb_prepare's frame cache), else KITTI's ".png".
std::string image_extension(const fs::path& dir) {
  for (int cam : {2, 0, 3, 1}) {
    const fs::path folder = dir / ("image_" + std::to_string(cam));
    if (!fs::is_directory(folder)) continue;
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string ext = entry.path().extension().string();
      if (ext == ".png" || ext == ".pnm") return ext;
    }
  }
  return ".png";
}

}  // namespace

std::string kitti_sequence_dir(const std::string& root, const std::string& seq) {
  return (fs::path(root) / "sequences" / seq).string();
}

std::string kitti_pose_path(const std::string& root, const std::string& seq) {
  return (fs::path(root) / "poses" / (seq + ".txt")).string();
}

std::vector<double> read_kitti_times(const std::string& path) {
  LineReader reader(path);
  std::vector<double> times;
  std::string line;
  while (reader.next(line)) {
    const std::vector<double> v = reader.numbers(line);
    if (v.size() != 1) reader.error("expected one timestamp, got " + std::to_string(v.size()) + " numbers");
    times.push_back(v[0]);
  }
  return times;
}

KittiSequence::KittiSequence(const std::string& root, const std::string& seq, bool allow_missing_calib)
    : root_(root), seq_(seq), dir_(kitti_sequence_dir(root, seq)) {
  if (!fs::is_directory(dir_)) fail("KITTI sequence folder not found: ", dir_);
  times_ = read_kitti_times((fs::path(dir_) / "times.txt").string());
  image_ext_ = image_extension(dir_);
  // More images than timestamps would cut the sequence at the last timestamp without a word.
  for (int cam : {0, 1, 2, 3})
    if (fs::exists(image_path(cam, times_.size())))
      fail((fs::path(dir_) / "times.txt").string(), ": ", times_.size(), " timestamps, but ",
           image_path(cam, times_.size()), " exists (one timestamp per frame)");
  // Each camera's format from its first image; the native size from the first camera present (2, 0, 3, 1).
  for (int cam : {2, 0, 3, 1}) {
    if (!fs::is_directory(fs::path(image_path(cam, 0)).parent_path())) continue;  // no such camera here
    size_t first = 0;
    while (first < times_.size() && !fs::exists(image_path(cam, first))) ++first;
    if (first == times_.size()) continue;
    const std::string path = image_path(cam, first);
    const cv::Mat probe = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (probe.empty()) fail("cannot read image ", path);
    if (probe.depth() != CV_8U) fail(path, ": ", describe_image(probe), " (8-bit grey or colour images expected)");
    formats_[static_cast<size_t>(cam)] = {probe.cols, probe.rows, probe.type(), path};
    if (width_ == 0) width_ = probe.cols, height_ = probe.rows;
  }
  const std::string calib_path = (fs::path(dir_) / "calib.txt").string();
  if (fs::exists(calib_path)) {
    calib_ = read_kitti_calib(calib_path, width_, height_);
  } else if (!allow_missing_calib) {
    fail("calibration file not found: ", calib_path);
  }
  const std::string pose_path = kitti_pose_path(root, seq);
  if (fs::exists(pose_path)) {
    poses_ = read_kitti_poses(pose_path);
    if (poses_.size() != times_.size())
      fail(pose_path, ": ", poses_.size(), " poses but ", times_.size(), " timestamps in times.txt");
  }
}

const KittiCalib& KittiSequence::calib() const {
  if (!calib_) fail("sequence ", dir_, " has no calib.txt");
  return *calib_;
}

std::string KittiSequence::image_path(int camera, size_t frame) const {
  if (camera < 0 || camera > 3) fail("camera index must be 0-3, got ", camera);
  return (fs::path(dir_) / ("image_" + std::to_string(camera)) / frame_file(frame, image_ext_)).string();
}

std::string KittiSequence::depth_path(int camera, size_t frame) const {
  if (camera < 0 || camera > 3) fail("camera index must be 0-3, got ", camera);
  return (fs::path(dir_) / ("depth_" + std::to_string(camera)) / frame_file(frame, ".png")).string();
}

bool KittiSequence::has_depth(int camera, size_t frame) const { return fs::exists(depth_path(camera, frame)); }

cv::Mat KittiSequence::depth(int camera, size_t frame, int width, int height) const {
  const std::string path = depth_path(camera, frame);
  if (!fs::exists(path)) fail("depth image not found: ", path);
  cv::Mat d = read_depth_png(path);
  if (width > 0 && height > 0 && (d.cols != width || d.rows != height))
    cv::resize(d, d, cv::Size(width, height), 0, 0, cv::INTER_NEAREST);
  return d;
}

std::vector<size_t> KittiSequence::available_frames(int camera) const {
  std::vector<size_t> frames;
  for (size_t i = 0; i < times_.size(); ++i)
    if (fs::exists(image_path(camera, i))) frames.push_back(i);
  return frames;
}

cv::Mat KittiSequence::image(int camera, size_t frame, bool colour, int width, int height) const {
  if (frame >= size()) fail("frame ", frame, " out of range: sequence ", seq_, " has ", size(), " frames");
  const std::string path = image_path(camera, frame);
  if (!fs::exists(path)) fail("image not found: ", path);
  cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) fail("cannot read image ", path);
  const ImageFormat& f = formats_[static_cast<size_t>(camera)];
  if (img.cols != f.width || img.rows != f.height || img.type() != f.type)
    fail(path, ": ", describe_image(img), ", but ", f.first, " is ", describe_image(cv::Mat(f.height, f.width, f.type)),
         " (every frame of a camera has one size and format)");
  if (colour && img.channels() != 3)
    cv::cvtColor(img, img, img.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  if (!colour && img.channels() != 1)
    cv::cvtColor(img, img, img.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  if (width > 0 && height > 0 && (img.cols != width || img.rows != height))
    cv::resize(img, img, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return img;
}

PinholeCamera KittiSequence::camera(int camera, int width, int height) const {
  const PinholeCamera native = calib().camera(camera);
  return width > 0 && height > 0 ? native.resized(width, height) : native;
}

}  // namespace nb
