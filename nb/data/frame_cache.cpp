#include "nb/data/frame_cache.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "nb/app/progress_bar.h"
#include "nb/base/error.h"
#include "nb/base/parallel_for.h"
#include "nb/data/kitti_sequence.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"

namespace nb {
namespace fs = std::filesystem;

namespace {

constexpr const char* kFormat = "neuralbundler-frame-cache-1";

void copy_atomic(const fs::path& from, const fs::path& to) {
  write_path_atomic(to.string(), [&](const std::string& tmp) {
    std::error_code ec;
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing, ec);
    if (ec) fail("cannot copy ", from.string(), " to ", to.string(), ": ", ec.message());
  });
}

void copy_if_present(const fs::path& from, const fs::path& to) {
  if (fs::exists(from)) copy_atomic(from, to);
}

// P_i = K [I | t_i] with K scaled as PinholeCamera::resized does: rows 0 and 1 of P by sx, sy, so t_i stays.
KittiCalib resized_calib(const KittiCalib& calib, int width, int height) {
  KittiCalib c = calib;
  const double sx = static_cast<double>(width) / calib.width, sy = static_cast<double>(height) / calib.height;
  for (auto& P : c.P) {
    P.row(0) *= sx;
    P.row(1) *= sy;
  }
  c.width = width;
  c.height = height;
  return c;
}

std::vector<std::string> all_sequences(const fs::path& source) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(source / "sequences"))
    if (entry.is_directory()) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

void write_marker(const std::string& root, const FrameCacheInfo& info) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["source"] = info.source;
  j["width"] = info.width;
  j["height"] = info.height;
  j["sequences"] = info.sequences;
  j["cameras"] = info.cameras;
  j["resize"] = "cv::INTER_AREA from each sequence's native size (KittiSequence::image)";
  j["image_format"] = info.format;
  j["png_compression"] = info.png_compression;
  write_file_atomic(frame_cache_marker(root), [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

struct Job {
  const KittiSequence* seq;
  fs::path dir;  // the sequence's folder in the cache
  int camera;
  size_t frame;
};

// One frame of one camera: the image exactly as the loader would resize it (lossless), and its depth
// map unchanged.
void run_job(const Job& job, const FrameCacheOptions& o) {
  const cv::Mat image = job.seq->image(job.camera, job.frame, job.camera >= 2, o.width, o.height);
  const fs::path src(job.seq->image_path(job.camera, job.frame));
  const fs::path dst = job.dir / src.parent_path().filename() / src.filename().replace_extension("." + o.format);
  const std::vector<int> params = o.format == "png"
                                      ? std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, o.png_compression,
                                                         cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE}
                                      : std::vector<int>{cv::IMWRITE_PXM_BINARY, 1};
  write_path_atomic(dst.string(), [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, image, params)) fail("cannot write image ", dst.string());
  });
  if (job.seq->has_depth(job.camera, job.frame)) {
    const fs::path depth(job.seq->depth_path(job.camera, job.frame));
    copy_atomic(depth, job.dir / depth.parent_path().filename() / depth.filename());
  }
}

}  // namespace

std::string frame_cache_marker(const std::string& root) { return (fs::path(root) / "frame_cache.json").string(); }

std::optional<FrameCacheInfo> read_frame_cache_info(const std::string& root) {
  const std::string path = frame_cache_marker(root);
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path);
  if (!in) fail(path, ": cannot read the frame cache marker");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail(path, ": not JSON");
  if (j.value("format", std::string()) != kFormat) fail(path, ": 'format' must be \"", kFormat, "\"");
  FrameCacheInfo info;
  try {
    info.source = j.at("source").get<std::string>();
    info.width = j.at("width").get<int>();
    info.height = j.at("height").get<int>();
    info.sequences = j.at("sequences").get<std::vector<std::string>>();
    info.cameras = j.at("cameras").get<std::vector<int>>();
    info.format = j.at("image_format").get<std::string>();
    info.png_compression = j.at("png_compression").get<int>();
  } catch (const nlohmann::json::exception& e) {
    fail(path, ": ", e.what());
  }
  return info;
}

FrameCacheInfo prepare_frame_cache(const FrameCacheOptions& o, const std::string& out, bool progress) {
  if (o.width <= 0 || o.height <= 0) fail("cache size must be positive, got ", o.width, "x", o.height);
  if (o.format != "pnm" && o.format != "png") fail("cache image format must be pnm or png, got '", o.format, "'");
  if (o.png_compression < 0 || o.png_compression > 9) fail("PNG compression must be 0-9, got ", o.png_compression);
  for (int cam : o.cameras)
    if (cam < 0 || cam > 3) fail("camera index must be 0-3, got ", cam);
  const fs::path source = fs::absolute(o.source).lexically_normal();
  if (!fs::is_directory(source / "sequences"))
    fail("dataset root has no sequences/ folder: ", (source / "sequences").string());
  fs::create_directories(out);
  if (fs::equivalent(source, out)) fail("the cache folder ", out, " is the source dataset itself");
  refuse_links_below(out, "the cache folder's entry");  // a linked copy of the source (cp -rs) would be rewritten

  FrameCacheInfo info;
  info.source = fs::canonical(source).string();
  info.width = o.width;
  info.height = o.height;
  info.cameras = o.cameras;
  info.format = o.format;
  info.png_compression = o.png_compression;
  const auto previous = read_frame_cache_info(out);
  // One size, source and format per cache: KittiSequence reads one image extension per sequence.
  if (previous && (previous->width != o.width || previous->height != o.height || previous->source != info.source ||
                   previous->format != o.format))
    fail(frame_cache_marker(out), ": this cache holds ", previous->width, "x", previous->height, " ", previous->format,
         " frames of ", previous->source, "; write ", o.width, "x", o.height, " ", o.format, " frames of ", info.source,
         " to another folder");
  const std::vector<std::string> names = o.sequences.empty() ? all_sequences(source) : o.sequences;
  if (names.empty()) fail("no sequences in ", (source / "sequences").string());

  // Every sequence opens (times, calib, size) before any frame is written.
  std::vector<std::unique_ptr<KittiSequence>> seqs;
  for (const auto& name : names) {
    seqs.push_back(std::make_unique<KittiSequence>(info.source, name));
    if (seqs.back()->width() == 0) fail("no images in ", seqs.back()->dir());
  }
  std::vector<Job> jobs;
  for (const auto& seq : seqs) {
    const fs::path src(seq->dir()), dir(kitti_sequence_dir(out, seq->name()));
    write_kitti_calib((dir / "calib.txt").string(), resized_calib(seq->calib(), o.width, o.height));
    copy_atomic(src / "times.txt", dir / "times.txt");
    copy_if_present(kitti_pose_path(info.source, seq->name()), kitti_pose_path(out, seq->name()));
    for (const char* suffix : {".txt", "_opposite.txt"})
      copy_if_present(source / "loops" / (seq->name() + suffix), fs::path(out) / "loops" / (seq->name() + suffix));
    for (int cam : o.cameras)
      for (size_t f : seq->available_frames(cam)) jobs.push_back({seq.get(), dir, cam, f});
  }

  // Frames in parallel, one job per image (decoding the large source PNG is most of the cost).
  ProgressBar bar("images", static_cast<long long>(jobs.size()), 0, progress);
  size_t done = 0;
  std::mutex bar_mutex;
  parallel_for(
      jobs.size(),
      [&](size_t k) {
        run_job(jobs[k], o);
        std::lock_guard<std::mutex> lock(bar_mutex);
        bar.update(static_cast<long long>(++done));
      },
      o.threads);
  bar.finish();

  std::set<std::string> all(names.begin(), names.end());
  if (previous) all.insert(previous->sequences.begin(), previous->sequences.end());
  info.sequences.assign(all.begin(), all.end());
  info.images = jobs.size();
  write_marker(out, info);
  return info;
}

void check_frame_cache_size(const std::string& root, int width, int height) {
  const auto info = read_frame_cache_info(root);
  if (info && (info->width != width || info->height != height))
    fail(frame_cache_marker(root), ": frames cached at ", info->width, "x", info->height, " but ", width, "x", height,
         " asked for; prepare a cache at that size (nb_prepare) or read the source ", info->source);
}

}  // namespace nb
