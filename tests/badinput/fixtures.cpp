#include "badinput/fixtures.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "backend/place_recognition/vocabulary_io.h"

namespace nb::test {
namespace fs = std::filesystem;

::testing::AssertionResult exits_with(const CommandResult& r, int code, const std::string& message) {
  if (r.exit_code != code || r.output.find(message) == std::string::npos ||
      r.output.find("internal error") != std::string::npos)
    return ::testing::AssertionFailure() << "exit code " << r.exit_code << " (want " << code << "), output:\n"
                                         << r.output << "\n(want '" << message << "')";
  return ::testing::AssertionSuccess();
}

std::string app(const std::string& relative) { return std::string(NB_BINARY_DIR) + "/" + relative; }

void write_text(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* const kKittiCalib =
    "P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 0.000000000000e+00 "
    "7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 "
    "1.000000000000e+00 0.000000000000e+00\n"
    "P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 0.000000000000e+00 "
    "7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 "
    "1.000000000000e+00 0.000000000000e+00\n"
    "P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 0.000000000000e+00 "
    "7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 0.000000000000e+00 0.000000000000e+00 "
    "1.000000000000e+00 3.779761000000e-03\n"
    "P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 0.000000000000e+00 "
    "7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 0.000000000000e+00 0.000000000000e+00 "
    "1.000000000000e+00 4.915215000000e-03\n";

std::string make_dataset(const std::string& dir, int frames, const std::string& calib) {
  const std::string root = dir + "/data", seq = root + "/sequences/00";
  fs::create_directories(seq + "/image_2");
  cv::RNG rng(1);
  std::ostringstream times;
  for (int f = 0; f < frames; ++f) {
    cv::Mat image(32, 64, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, 0, 256);
    char name[32];
    std::snprintf(name, sizeof name, "/image_2/%06d.png", f);
    cv::imwrite(seq + name, image);
    times << 0.1 * f << "\n";
  }
  write_text(seq + "/times.txt", times.str());
  write_text(seq + "/calib.txt", calib);
  write_text(root + "/poses/00.txt", kitti_trajectory(frames));
  return root;
}

std::string kitti_trajectory(int frames) {
  std::ostringstream os;
  os.precision(12);
  for (int f = 0; f < frames; ++f) {
    const double yaw = 0.5 * M_PI / 180 * f, c = std::cos(yaw), s = std::sin(yaw);
    os << c << " 0 " << s << " " << 0.01 * f * f << " 0 1 0 0 " << -s << " 0 " << c << " " << f << "\n";
  }
  return os.str();
}

std::string small_g2o() {
  const std::string info = " 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 100 0 0 100 0 100\n";
  return "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
         "VERTEX_SE3:QUAT 1 1.1 0 0 0 0 0.7071 0.7071\n"
         "VERTEX_SE3:QUAT 2 1 0.9 0 0 0 1 0\n"
         "VERTEX_SE3:QUAT 3 0 1.1 0 0 0 -0.7071 0.7071\n"
         "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071 0.7071" +
         info + "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0.7071 0.7071" + info + "EDGE_SE3:QUAT 2 3 1 0 0 0 0 0.7071 0.7071" +
         info + "EDGE_SE3:QUAT 3 0 1 0 0 0 0 0.7071 0.7071" + info + "FIX 0\n";
}

void write_small_vocabulary(const std::string& path) {
  std::mt19937_64 rng(7);
  std::vector<std::vector<place::Descriptor>> images(4);
  for (auto& image : images)
    for (int i = 0; i < 50; ++i) {
      place::Descriptor d;
      for (uint64_t& b : d.bits) b = rng();
      image.push_back(d);
    }
  place::VocabularyParams params;
  params.k = 3, params.L = 2;
  place::save_vocabulary(path, place::Vocabulary::train(images, params));
}

}  // namespace nb::test
