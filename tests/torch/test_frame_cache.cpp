// The frame cache (nb_prepare) against the loader's own resize: the same tensors, intrinsics and stereo
// extrinsics from the cache as from the full-size source, on synthetic and real KITTI frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "nb/data/frame_cache.h"
#include "nb/synth/synth_writer.h"
#include "nb/torch/window_dataset.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace {
namespace fs = std::filesystem;

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool same_image(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// Both datasets list the same windows and give equal images; K and T_right_left agree to float precision
// (the cache's calib.txt is text with 13 significant digits).
void expect_same_samples(const nb::WindowDataset& source, const nb::WindowDataset& cache) {
  ASSERT_EQ(source.size(), cache.size());
  for (size_t i = 0; i < source.size(); ++i) {
    EXPECT_EQ(source.first_frame(i), cache.first_frame(i));
    const nb::WindowSample a = source.get(i), b = cache.get(i);
    EXPECT_TRUE(torch::equal(a.frames, b.frames)) << "window " << i;
    EXPECT_TRUE(torch::equal(a.right, b.right)) << "window " << i;
    EXPECT_TRUE(torch::allclose(a.K, b.K, 1e-6, 1e-6)) << a.K << "\n" << b.K;
    EXPECT_TRUE(torch::allclose(a.T_right_left, b.T_right_left, 1e-6, 1e-7)) << a.T_right_left << "\n"
                                                                             << b.T_right_left;
  }
}

// Two short synthetic sequences at an odd size (150x60, so the resize to 64x32 is not by whole factors),
// with grey cameras, depth, poses and loops.
class FrameCache : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = nb::test::temp_dir("frame_cache_src");
    nb::synth::SynthOptions o;
    o.width = 150;
    o.height = 60;
    o.frames = 6;
    o.noise = 1.5;
    o.write_grey = true;
    o.threads = 2;
    for (const char* seq : {"00", "01"}) {
      nb::synth::generate_sequence(o, root_, seq);
      ++o.seed;
    }
  }
  static nb::FrameCacheOptions options(std::vector<std::string> sequences) {
    nb::FrameCacheOptions o;
    o.source = root_;
    o.sequences = std::move(sequences);
    o.width = 64;
    o.height = 32;
    o.cameras = {0, 1, 2, 3};
    o.threads = 2;
    return o;
  }
  static nb::WindowDatasetOptions dataset(const std::string& root, const std::vector<std::string>& sequences) {
    nb::WindowDatasetOptions d;
    d.root = root;
    d.sequences = sequences;
    d.width = 64;
    d.height = 32;
    return d;
  }
  static std::string root_;
};
std::string FrameCache::root_;

TEST_F(FrameCache, PngCacheGivesTheSameTensors) {
  const std::string cache = nb::test::temp_dir("frame_cache_png");
  nb::FrameCacheOptions o = options({"00"});
  o.format = "png";
  nb::prepare_frame_cache(o, cache);
  EXPECT_TRUE(fs::exists(cache + "/sequences/00/image_2/000005.png"));
  expect_same_samples(nb::WindowDataset(dataset(root_, {"00"})), nb::WindowDataset(dataset(cache, {"00"})));
}

TEST_F(FrameCache, GivesTheTensorsTheLoaderMakesFromTheSource) {
  const std::string cache = nb::test::temp_dir("frame_cache_synth");
  const nb::FrameCacheInfo info = nb::prepare_frame_cache(options({"00"}), cache);
  EXPECT_EQ(info.images, 6u * 4u);
  EXPECT_TRUE(fs::exists(cache + "/sequences/00/image_0/000005.pnm"));
  expect_same_samples(nb::WindowDataset(dataset(root_, {"00"})), nb::WindowDataset(dataset(cache, {"00"})));

  const nb::KittiSequence src(root_, "00"), out(cache, "00");
  EXPECT_EQ(out.width(), 64);
  EXPECT_EQ(out.height(), 32);
  for (size_t f = 0; f < src.size(); ++f) {
    EXPECT_TRUE(same_image(out.image(0, f, false), src.image(0, f, false, 64, 32))) << "grey frame " << f;
    EXPECT_TRUE(same_image(out.image(3, f), src.image(3, f, true, 64, 32))) << "right frame " << f;
    // Depth stays at the native size: validation compares with full-resolution ground truth.
    EXPECT_TRUE(same_image(out.depth(2, f), src.depth(2, f))) << "depth " << f;
  }
  EXPECT_EQ(out.times(), src.times());
  ASSERT_EQ(out.poses().size(), src.poses().size());
  EXPECT_TRUE(out.poses().back().isApprox(src.poses().back(), 1e-12));
  EXPECT_EQ(file_text(cache + "/loops/00.txt"), file_text(root_ + "/loops/00.txt"));

  const auto marker = nb::read_frame_cache_info(cache);
  ASSERT_TRUE(marker.has_value());
  EXPECT_EQ(marker->width, 64);
  EXPECT_EQ(marker->height, 32);
  EXPECT_EQ(marker->source, fs::canonical(root_).string());
  EXPECT_EQ(marker->sequences, std::vector<std::string>{"00"});
  EXPECT_EQ(marker->format, "pnm");
  EXPECT_FALSE(nb::read_frame_cache_info(root_).has_value());
}

TEST_F(FrameCache, RefusesAnotherSizeAnotherSourceAndTheSourceItself) {
  const std::string cache = nb::test::temp_dir("frame_cache_refuse");
  nb::prepare_frame_cache(options({"00"}), cache);

  nb::WindowDatasetOptions other = dataset(cache, {"00"});
  other.width = 96;
  std::string message = nb::test::error_message([&] { nb::WindowDataset{other}; });
  EXPECT_NE(message.find(nb::frame_cache_marker(cache)), std::string::npos) << message;
  EXPECT_NE(message.find("64x32"), std::string::npos) << message;

  nb::FrameCacheOptions bigger = options({"00"});
  bigger.width = 96;
  message = nb::test::error_message([&] { nb::prepare_frame_cache(bigger, cache); });
  EXPECT_NE(message.find(nb::frame_cache_marker(cache)), std::string::npos) << message;

  nb::FrameCacheOptions png = options({"00"});
  png.format = "png";  // one image extension per sequence
  message = nb::test::error_message([&] { nb::prepare_frame_cache(png, cache); });
  EXPECT_NE(message.find(nb::frame_cache_marker(cache)), std::string::npos) << message;

  nb::FrameCacheOptions of_cache = options({"00"});
  of_cache.source = cache;  // writing over its own frames
  message = nb::test::error_message([&] { nb::prepare_frame_cache(of_cache, cache); });
  EXPECT_NE(message.find("the source dataset itself"), std::string::npos) << message;

  message = nb::test::error_message([&] { nb::prepare_frame_cache(options({"07"}), cache); });
  EXPECT_NE(message.find("sequences/07"), std::string::npos) << message;
}

TEST_F(FrameCache, AddsSequencesToAnExistingCache) {
  const std::string cache = nb::test::temp_dir("frame_cache_add");
  nb::prepare_frame_cache(options({"01"}), cache);
  nb::prepare_frame_cache(options({"00"}), cache);
  EXPECT_EQ(nb::read_frame_cache_info(cache)->sequences, (std::vector<std::string>{"00", "01"}));
  expect_same_samples(nb::WindowDataset(dataset(root_, {"00", "01"})), nb::WindowDataset(dataset(cache, {"00", "01"})));
}

// Real calib (P2, P3 with all three rows of the 4th column non-zero) and a partial folder (2 colour frames).
TEST(FrameCacheKitti, RealFramesKeepIntrinsicsBaselineAndMissingFrames) {
  NB_REQUIRE_SHARED_DATA();
  const std::string kitti = nb::test::shared_data("kitti"), cache = nb::test::temp_dir("frame_cache_kitti");
  nb::FrameCacheOptions o;
  o.source = kitti;
  o.sequences = {"00"};
  o.cameras = {0, 2, 3};
  o.threads = 2;
  const nb::FrameCacheInfo info = nb::prepare_frame_cache(o, cache);
  EXPECT_EQ(info.images, 6u + 2u + 2u);

  const nb::KittiSequence src(kitti, "00"), out(cache, "00");
  EXPECT_EQ(out.available_frames(2), src.available_frames(2));
  EXPECT_EQ(out.available_frames(0), src.available_frames(0));
  const nb::PinholeCamera a = src.camera(2, 416, 128), b = out.camera(2);
  EXPECT_NEAR(b.fx, a.fx, 1e-9);
  EXPECT_NEAR(b.fy, a.fy, 1e-9);
  EXPECT_NEAR(b.cx, a.cx, 1e-9);
  EXPECT_NEAR(b.cy, a.cy, 1e-9);
  EXPECT_EQ(b.width, 416);
  for (int cam = 0; cam < 4; ++cam) EXPECT_TRUE(out.calib().offset(cam).isApprox(src.calib().offset(cam), 1e-9)) << cam;
  EXPECT_TRUE(same_image(out.image(0, 5, false), src.image(0, 5, false, 416, 128)));

  nb::WindowDatasetOptions d;
  d.sequences = {"00"};
  d.window = 2;
  d.root = kitti;
  const nb::WindowDataset from_source(d);
  d.root = cache;
  expect_same_samples(from_source, nb::WindowDataset(d));
}

}  // namespace
