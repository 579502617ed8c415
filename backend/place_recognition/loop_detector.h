// Loop detection over an image stream (Galvez-Lopez & Tardos 2012): ORB bag of words or a learned global
// descriptor, query excluding the recent past, islands, temporal consistency, geometric check; its YAML config.
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "backend/place_recognition/database.h"
#include "backend/place_recognition/descriptor_index.h"
#include "backend/place_recognition/geometric_check.h"
#include "backend/place_recognition/loop_islands.h"
#include "backend/place_recognition/orb_extractor.h"
#include "nb/config/config_reader.h"

namespace nb::place {

struct LoopDetectorConfig {
  OrbConfig orb;
  int direct_index_levels = 4;        // direct index this many levels above the words (guided matching)
  int max_results = 50;               // database results per query
  int exclude_recent_frames = 50;     // frames closer than this in index (and ...
  double exclude_recent_seconds = 0;  // ... closer than this in time) are never candidates
  double min_previous_score = 0.005;  // below it s(v_t, v_t-1) cannot normalise: the frame is skipped
  double min_normalised_score = 0.3;  // alpha: eta = s(v_t, v_j) / s(v_t, v_t-1)
  int island_gap = 3;                 // candidates at most this many frames apart form one island
  int min_island_size = 1;
  int max_island_distance = 3;  // frames between the islands of consecutive queries that still agree
  int max_query_gap = 2;        // frames between queries that still count as consecutive
  // Consistent queries that must precede a query before its candidate is verified (the paper: 6; 0 = no
  // temporal check).
  int min_consecutive = 6;
  // After an accepted loop the count starts over, so one revisit gives a loop every min_consecutive + 1
  // frames instead of one per frame (strongly correlated constraints that a pose graph would count as
  // independent). Off: every consistent query is checked (recall over revisit frames).
  bool restart_after_loop = true;
  // The island that continues the run of consistent queries, where one does, rather than the best-scoring
  // one (DBoW2's rule, false): a single query whose best island lies elsewhere (a look down a side street)
  // no longer breaks a revisit's run; the geometric check still decides (docs/results/place_recognition.md).
  bool prefer_agreeing_island = true;
  bool geometric_check = true;
  GeometricCheckConfig geometry;
  // Learned place recognition (a detector built without a vocabulary): candidates are the stored frames
  // whose global descriptor has at least this cosine similarity with the query's (max_results of them);
  // islands, the temporal and the geometric checks as for the bag of words, matching over all feature pairs.
  double min_similarity = 0.8;
};
// Reads a loop detector config mapping (configs/loops.yaml): unknown keys and bad ranges are errors.
LoopDetectorConfig read_loop_detector_config(ConfigReader reader);
LoopDetectorConfig load_loop_detector_config(const std::string& yaml_path,
                                             const std::vector<std::string>& overrides = {});

struct Loop {
  int earlier = 0, later = 0;  // frame indices as passed to process()
  double score = 0;            // the verified candidate's: normalised bag-of-words score, or the learned similarity
  int inliers = 0;
  Pose T_earlier_later = Pose::Identity();
  bool metric = false;  // translation in metres (PnP with depth) or a unit direction (essential matrix)
};

// What happened to one frame (for diagnostics and evaluation).
struct FrameDecision {
  enum class Status {
    first_frame,
    low_previous_score,
    no_candidates,
    no_island,
    not_consistent,
    geometry_failed,
    accepted
  };
  Status status = Status::first_frame;
  int candidate = -1;  // best entry of the chosen island (frame index)
  double score = 0;    // its score (as Loop::score)
  int consecutive = 0;
  int inliers = 0;
  std::optional<Loop> loop;
};
const char* status_name(FrameDecision::Status s);

// Depth at `points` of a CV_32F depth map, from the pixel each point falls in (clamped to the map).
std::vector<float> sample_depth(const cv::Mat& depth, const std::vector<cv::Point2f>& points);

// Writes accepted loops atomically, "earlier later score inliers" a line (nb_loops, nb_infer).
void write_loops(const std::string& path, const std::vector<Loop>& loops);

class LoopDetector {
 public:
  // `camera`: intrinsics of the images given to process(). The vocabulary must outlive the detector.
  LoopDetector(const Vocabulary& vocabulary, const LoopDetectorConfig& config, const PinholeCamera& camera);
  // Learned place recognition: each frame comes with a global descriptor of `descriptor_size` values.
  LoopDetector(int descriptor_size, const LoopDetectorConfig& config, const PinholeCamera& camera);

  // Adds a frame and tells whether it closes a loop. `frame` indices must increase; `time` in seconds.
  // `depth` (optional, CV_32F metres, the image size): the geometric check uses PnP against this frame
  // when it is later the earlier side of a loop.
  FrameDecision process(int frame, double time, const cv::Mat& image, const cv::Mat& depth = cv::Mat());
  // The same with features extracted already (and optional depth per keypoint); `descriptor`: the frame's
  // global descriptor, required by (and only by) a learned detector.
  FrameDecision process(int frame, double time, const OrbFeatures& features, const std::vector<float>& depth = {},
                        const std::vector<float>& descriptor = {});

  // Depth in metres at `points` of a stored frame, asked for only when that frame is the earlier side of a
  // candidate under the geometric check and process() was given no depth for it (so a depth net runs
  // only on the frames that need it). Without depth the check is the essential matrix (non-metric).
  using DepthSource = std::function<std::vector<float>(int frame, const std::vector<cv::Point2f>& points)>;
  void set_depth_source(DepthSource source) { depth_source_ = std::move(source); }

  bool learned() const { return vocabulary_ == nullptr; }
  // The run of consistent queries starts over (restart_after_loop when another detector accepted the loop).
  void restart_run() { consistency_.reset(); }
  const OrbExtractor& extractor() const { return extractor_; }

 private:
  struct Stored {
    int frame;
    double time;
    std::vector<cv::Point2f> points;
    std::vector<Descriptor> descriptors;
    std::vector<float> depth;
  };
  int64_t newest_candidate(int frame, double time) const;
  uint32_t entry_of(int frame) const;  // database entry of a stored frame
  // Candidates of a query by the bag of words or the descriptor; the status when there are none to group.
  FrameDecision::Status candidates(const BowVector& bow, const std::vector<float>& descriptor, int64_t newest,
                                   std::vector<Candidate>& out) const;
  // Geometric check of the island's best frame against the current one; fills d.inliers and d.loop.
  FrameDecision::Status verify(int frame, const Island& island, const OrbFeatures& features,
                               const FeatureVector& direct, FrameDecision& d) const;

  const Vocabulary* vocabulary_;  // null: learned
  LoopDetectorConfig config_;
  PinholeCamera camera_;
  OrbExtractor extractor_;
  std::optional<Database> database_;      // the bag of words'
  std::optional<DescriptorIndex> index_;  // learned
  std::vector<Stored> frames_;            // per database (or descriptor index) entry
  BowVector previous_;
  bool has_previous_ = false;
  TemporalConsistency consistency_;
  DepthSource depth_source_;
};

}  // namespace nb::place
