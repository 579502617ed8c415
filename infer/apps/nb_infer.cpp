// nb_infer: the paper's inference on one sequence with exported models (nb_export): pose-net windows ->
// windowed pose graph, loop closing (bag of words, temporal and geometric checks; loop edges from the
// crossed windows or PnP on the depth net's depth), global SE(3) optimisation, trajectories and metrics.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "backend/place_recognition/loop_evaluation.h"
#include "backend/place_recognition/vocabulary_io.h"
#include "backend/pose_graph/g2o_io.h"
#include "backend/pose_graph/keyframe_graph.h"
#include "backend/pose_graph/online_backend.h"
#include "backend/pose_graph/optimiser.h"
#include "backend/pose_graph/optimiser_config.h"
#include "infer/crossed_windows.h"
#include "infer/exported_models.h"
#include "infer/frame_descriptors.h"
#include "infer/loop_closing.h"
#include "infer/window_graph.h"
#include "nb/app/app.h"
#include "nb/base/error.h"
#include "nb/base/seconds_since.h"
#include "nb/eval/edge_sigmas.h"
#include "nb/eval/eval_plots.h"
#include "nb/eval/metrics_report.h"
#include "nb/geometry/so3.h"
#include "nb/io/atomic_file.h"
#include "nb/io/path_checks.h"
#include "nb/io/pose_io.h"
#include "nb/refine/keyframe_tracking.h"
#include "nb/refine/pose_refinement.h"
#include "nb/torch/runtime.h"
#include "nb/torch/window_dataset.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string model, data, seq, vocab, loops = "auto", loops_config, out = "out/infer", device = "auto";
  std::string posegraph_config, robust, init, loop_edges = "auto", information = "auto", refine = "auto";
  size_t frames = 0;
  int camera = -1;  // -1: the export's left camera
  bool online = false, keyframe_graph = false, paper = false;
  int keyframe_graph_every = 1;          // --keyframe-graph: every K-th key-frame a node
  std::vector<int> refine_levels;        // non-empty: these levels instead of the export's
  int refine_iterations = 0;             // > 0: instead of the export's
  nb::KeyframeTrackingOptions tracking;  // every 0: the window refinement
  std::string depth_precision = "auto";
  std::string refine_brightness = "auto";
  nb::EdgeNoise local{0.05, 0.005}, loop{0.2, 0.01};
};

// Seconds per stage and in all.
class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - lap_).count();
    lap_ = now;
    return s;
  }
  double total() const { return nb::seconds_since(start_); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), lap_ = start_;
};

// Loop edges against the ground truth: count and median translation (m) / rotation (deg) error.
struct LoopEdgeErrors {
  size_t edges = 0;
  double median_trans_m = 0, median_rot_deg = 0;
};

LoopEdgeErrors loop_edge_errors(const std::vector<nb::AcceptedLoop>& loops, const std::vector<nb::Pose>& gt) {
  std::vector<double> t, r;
  for (const auto& loop : loops)
    for (const auto& e : loop.edges) {
      const nb::Pose truth = gt[static_cast<size_t>(e.from)].inverse() * gt[static_cast<size_t>(e.to)];
      const nb::Pose err = e.T_from_to.inverse() * truth;
      t.push_back(err.translation().norm());
      // The ground truth's rotations are rounded (KITTI text): projected, so that small errors do not read 0.
      r.push_back(nb::so3::angle(nb::so3::project_to_rotation(err.linear())) * 180 / M_PI);
    }
  LoopEdgeErrors out;
  out.edges = t.size();
  if (t.empty()) return out;
  for (auto* v : {&t, &r}) std::nth_element(v->begin(), v->begin() + static_cast<long>(v->size() / 2), v->end());
  out.median_trans_m = t[t.size() / 2];
  out.median_rot_deg = r[r.size() / 2];
  return out;
}

// Odometry and optimised trajectory, without alignment and 7-DoF aligned.
struct Evaluation {
  nb::OdometryMetrics odometry, optimised, odometry_seven_dof, optimised_seven_dof;
};

void write_metrics(const std::string& path, const Evaluation& ev, size_t accepted, size_t rejected,
                   const LoopEdgeErrors& loop_errors, const std::vector<std::pair<std::string, double>>& timing,
                   double frames_per_s, const std::vector<nb::OnlineSolve>& solves, const std::string& refinement,
                   const nlohmann::ordered_json& place) {
  nlohmann::ordered_json json;
  json["pose_refinement"] = refinement;
  for (const auto& [name, none, seven] : {std::tuple{"odometry", &ev.odometry, &ev.odometry_seven_dof},
                                          std::tuple{"optimised", &ev.optimised, &ev.optimised_seven_dof}})
    json[name] = {{"none", nb::metrics_json(*none)}, {"7dof", nb::metrics_json(*seven)}};
  json["loops"] = {{"accepted", accepted},
                   {"rejected", rejected},
                   {"edges", loop_errors.edges},
                   {"edge_median_trans_err_m", loop_errors.median_trans_m},
                   {"edge_median_rot_err_deg", loop_errors.median_rot_deg}};
  if (!place.is_null()) json["place_recognition"] = place;
  json["timing_s"] = nlohmann::ordered_json::object();
  for (const auto& [stage, s] : timing) json["timing_s"][stage] = s;
  json["frames_per_s"] = frames_per_s;
  json["online_solves"] = nlohmann::ordered_json::array();
  for (const nb::OnlineSolve& s : solves)
    json["online_solves"].push_back(nlohmann::ordered_json{{"frame", s.frame},
                                                           {"nodes", s.nodes},
                                                           {"loop_edges", s.loop_edges},
                                                           {"time_s", s.time_s},
                                                           {"start_rotation_deg", s.start_rotation_deg},
                                                           {"warm", s.warm},
                                                           {"iterations", s.iterations},
                                                           {"loops_kept_off", s.loops_kept_off},
                                                           {"loops_off", s.loops_off}});
  nb::write_file_atomic(path, [&](std::ostream& os) { os << json.dump(2) << '\n'; });
}

// Each loop's crossed-window joining edges started from its PnP pose and aligned directly, all loops
// together (each frame's depth once); they are measured as the window edges are and get their information.
std::vector<nb::AcceptedLoop> refined_loops(const std::vector<nb::place::Loop>& loops,
                                            const std::vector<nb::Pose>& odometry, int N,
                                            const std::vector<torch::Tensor>& frames, const nb::DepthFunction& depth,
                                            const Eigen::Matrix3d& K, const nb::DirectAlignmentOptions& options,
                                            const nb::Mat6& information, const c10::Device& device) {
  std::vector<nb::WindowEdge> starts;
  std::vector<size_t> first{0};
  for (const nb::place::Loop& loop : loops) {
    const auto e = nb::crossed_edges_from_loop_pose(loop.earlier, loop.later, loop.T_earlier_later, odometry, N);
    starts.insert(starts.end(), e.begin(), e.end());
    first.push_back(starts.size());
  }
  const std::vector<nb::WindowEdge> refined = nb::refine_window_edges(starts, frames, depth, K, options, device);
  std::vector<nb::AcceptedLoop> out;
  for (size_t k = 0; k < loops.size(); ++k) {
    nb::AcceptedLoop accepted;
    accepted.frame = loops[k].later;
    accepted.edges = nb::crossed_loop_edges(
        {refined.begin() + static_cast<long>(first[k]), refined.begin() + static_cast<long>(first[k + 1])},
        information);
    out.push_back(std::move(accepted));
  }
  return out;
}

// The front-end's edges: the pose net (with Adam's refinement inside `net` when that is the method) over the
// consecutive windows, then, with the direct method, each frame pair aligned once with each frame's depth
// once, or (tracking.on()) each frame aligned to its key-frame, the window edges only its start.
std::vector<nb::WindowEdge> odometry_edges(nb::ExportedModels& models, const nb::PoseFunction& net,
                                           const std::vector<torch::Tensor>& frames, const Eigen::Matrix3d& K,
                                           const nb::PoseRefinementOptions& refine,
                                           const nb::KeyframeTrackingOptions& tracking, const c10::Device& device,
                                           Stopwatch& watch, std::vector<std::pair<std::string, double>>& timing) {
  // Key-frame tracking (on only with the direct method) starts from the net's consecutive steps only: windows
  // every N - 1 frames hold each once.
  const auto windows =
      nb::consecutive_windows(static_cast<int>(frames.size()), models.window, tracking.on() ? models.window - 1 : 1);
  std::vector<nb::WindowEdge> edges = nb::predict_window_edges(net, windows, frames, device);
  timing.emplace_back("pose_net", watch.lap());  // Adam's refinement included
  if (!refine.enabled() || refine.method != "direct") return edges;
  nb::RefinementTiming t;
  edges = tracking.on()
              ? nb::track_keyframes(edges, frames, models.depth_function(), K, refine.direct(), tracking, device, &t)
              : nb::refine_window_edges(edges, frames, models.depth_function(), K, refine.direct(), device, &t);
  timing.emplace_back("refinement_depth_net", t.depth_s);
  timing.emplace_back("refinement_alignment", t.align_s);
  watch.lap();
  std::cout << "front-end: " << t.pairs << " frame pairs aligned, depth net on " << t.depth_frames << " frames ("
            << t.depth_s << " s), alignment " << t.align_s << " s\n";
  return edges;
}

using Timing = std::vector<std::pair<std::string, double>>;

// The models, the sequence and the frames to read, checked against each other.
struct Checked {
  Checked(nb::ExportedModels m, nb::KittiSequence s) : models(std::move(m)), seq(std::move(s)) {}
  nb::ExportedModels models;
  nb::KittiSequence seq;
  int cam = 2, N = 0;
  size_t n = 0;
  std::string sigmas_path;
  std::vector<nb::NamedPath> inputs;  // every file the run reads (outputs must reach none of them)
};

Checked checked_inputs(const Options& o, const c10::Device& device) {
  Checked c(nb::load_exported_models(o.model, device), nb::KittiSequence(o.data, o.seq));
  c.cam = o.camera >= 0 ? o.camera : c.models.left_camera;
  c.N = c.models.window;
  const std::string pose_path = (fs::path(o.model) / "pose_net.pt").string();
  const std::string depth_path = (fs::path(o.model) / "depth_net.pt").string();
  if (c.models.depth.attr("window").toInt() != c.N)
    nb::fail(depth_path, ": window ", c.models.depth.attr("window").toInt(), " differs from ", pose_path, "'s ", c.N,
             " (the two files come from different exports)");
  if (c.models.width <= 0 || c.models.height <= 0 || c.models.width % 32 || c.models.height % 32)
    nb::fail(pose_path, ": input size ", c.models.width, "x", c.models.height,
             " is not a positive multiple of 32 (nb_export)");
  if (o.frames > c.seq.size())
    nb::fail("--frames ", o.frames, ": sequence ", c.seq.dir(), " has only ", c.seq.size(), " frames (times.txt)");
  c.n = o.frames > 0 ? o.frames : c.seq.size();
  if (c.n < static_cast<size_t>(c.N))
    nb::fail(c.seq.dir(), ": ", c.n, " frames are fewer than the model's window of ", c.N);
  if (o.depth_precision == "bfloat16" && !device.is_cpu())
    nb::fail("--depth-precision bfloat16 runs on the CPU only (the device is ", nb::describe_device(device), ")");
  c.models.depth_bfloat16 = device.is_cpu() && (o.depth_precision == "bfloat16" ||
                                                (o.depth_precision == "auto" && nb::cpu_has_native_bfloat16()));
  c.sigmas_path = (fs::path(o.model) / "edge_sigmas.json").string();
  c.inputs = {{"--model", pose_path},
              {"--model", depth_path},
              {"--model", c.sigmas_path},
              {"--vocab", o.vocab},
              {"--loops-config", o.loops_config},
              {"--posegraph-config", o.posegraph_config},
              {"the sequence's times", c.seq.dir() + "/times.txt"},
              {"the sequence's calibration", c.seq.dir() + "/calib.txt"},
              {"the ground truth", nb::kitti_pose_path(o.data, o.seq)}};
  for (size_t t = 0; t < c.n; ++t) {
    const std::string image = c.seq.image_path(c.cam, t);
    if (!fs::is_regular_file(image)) nb::fail(image, ": image not found (frame ", t, " of ", c.n, ")");
    c.inputs.push_back({"an image of the sequence", image});
  }
  return c;
}

// The edges' information: --information's choice (calibrated where the export has its sigmas, under auto).
struct Information {
  nb::Mat6 local, loop;
  std::string name;
};

Information edge_information(const Options& o, const std::string& sigmas_path, const std::string& export_id) {
  Information info{o.local.information(), o.loop.information(), o.information == "identity" ? "identity" : "sigmas"};
  if (o.information == "identity") info.local = info.loop = nb::Mat6::Identity();
  if (o.information == "calibrated" || (o.information == "auto" && fs::exists(sigmas_path))) {
    const nb::EdgeSigmas s = nb::read_edge_sigmas(sigmas_path);
    if (s.export_id != export_id)
      nb::fail(sigmas_path, ": calibrated the nets of export '", s.export_id, "', the folder's nets are of export '",
               export_id,
               "' (left by an earlier export): run nb_export --calibrate again, or give --information sigmas");
    info.local = s.local_information(), info.loop = s.loop_information();
    info.name = "calibrated (" + sigmas_path + ")";
  }
  return info;
}

// The back-end: configs/posegraph.yaml's keys; without a file its defaults with Huber on loops and
// rejection, since loop closing must survive false loops. --robust / --init override either.
nb::posegraph::OptimiserOptions backend_options(const Options& o) {
  nb::posegraph::OptimiserOptions options;
  if (!o.posegraph_config.empty()) {
    options = nb::posegraph::read_optimiser_options(o.posegraph_config);
  } else {
    options.robust = nb::posegraph::RobustKernel::huber;
    options.reject_outlier_loops = true;
  }
  if (!o.robust.empty()) {
    options.robust = nb::posegraph::parse_robust_kernel(o.robust);
    options.reject_outlier_loops = options.robust != nb::posegraph::RobustKernel::none;
  }
  if (!o.init.empty()) options.init = nb::posegraph::parse_initialisation(o.init);
  options.threads = nb::app_threads();
  return options;
}

// The pose net's edges refined against the depth net's depth (the export's training config), or the net alone.
nb::PoseRefinementOptions refinement_options(const Options& o, const nb::ExportedModels& models) {
  nb::PoseRefinementOptions refine = models.refine;
  if (!o.refine_levels.empty()) refine.levels = o.refine_levels;
  if (o.refine_iterations > 0) refine.iterations = o.refine_iterations;
  if (o.refine == "off") refine = nb::PoseRefinementOptions{};
  if (o.refine == "direct" || o.refine == "adam") {
    refine.method = o.refine;
    if (refine.levels.empty())
      nb::fail("--refine ", o.refine, ": ", o.model,
               "'s export refines at no level (its training config's refine.levels "
               "is empty): give --refine-levels, e.g. 2 0");
  }
  if (o.refine_brightness != "auto") refine.brightness = o.refine_brightness == "on";
  return refine;
}

struct LoopClosing {
  nb::LoopSource recogniser = nb::LoopSource::bow;
  nb::LoopDetection found;
  double describe_s = 0;  // the learned descriptors of every frame
  std::vector<nb::AcceptedLoop> accepted;
};

// Detection over all frames (by `recognition`'s source; the learned descriptors computed here), then each
// accepted loop's edges from `source`.
LoopClosing close_loops(Checked& c, nb::PlaceRecognition recognition, const nb::place::LoopDetectorConfig& loop_config,
                        nb::LoopEdgeSource source, const nb::PoseFunction& pose,
                        const std::vector<torch::Tensor>& frames, const std::vector<nb::Pose>& odometry,
                        const Eigen::Matrix3d& K, const nb::PoseRefinementOptions& refine, const Information& info,
                        const c10::Device& device, Stopwatch& watch, Timing& timing) {
  nb::LoopClosingInput in;
  in.camera = c.cam;
  in.net_width = c.models.width;
  in.net_height = c.models.height;
  in.frames = c.n;
  in.device = device;
  in.progress = true;
  const nb::DepthFunction depth = c.models.depth_function();
  LoopClosing out;
  out.recogniser = recognition.source;
  std::vector<std::vector<float>> descriptors;
  if (recognition.source != nb::LoopSource::bow) {
    descriptors = nb::describe_frames(c.models.describe_function(), frames, device);
    recognition.descriptors = &descriptors;
    out.describe_s = watch.lap();
    timing.emplace_back("place_descriptors", out.describe_s);
  }
  out.found =
      nb::detect_loops(c.seq, source == nb::LoopEdgeSource::crossed ? nullptr : &depth, recognition, loop_config, in);
  timing.emplace_back("loop_detection", watch.lap());
  const bool direct = refine.enabled() && refine.method == "direct";
  if (source == nb::LoopEdgeSource::refined)
    out.accepted = refined_loops(out.found.loops, odometry, c.N, frames, depth, K,
                                 direct ? refine.direct() : nb::DirectAlignmentOptions{}, info.local, device);
  else
    for (const nb::place::Loop& loop : out.found.loops) {
      nb::AcceptedLoop accepted;
      accepted.frame = loop.later;
      if (source != nb::LoopEdgeSource::pnp) {
        const auto windows = nb::crossed_windows(loop.earlier, loop.later, c.N);
        accepted.edges = nb::crossed_loop_edges(nb::predict_window_edges(pose, windows, frames, device), info.loop);
      }
      if (source != nb::LoopEdgeSource::crossed) accepted.edges.push_back(nb::pnp_loop_edge(loop, info.loop));
      out.accepted.push_back(std::move(accepted));
    }
  timing.emplace_back("loop_edges", watch.lap());
  return out;
}

// The global SE(3) pose graph, at every accepted loop (online) or once at the end (batch); each solve
// printed as it happens, so that a long online run shows its progress.
nb::OnlineResult back_end(const Options& o, const nb::posegraph::PoseGraph& odometry_graph,
                          const std::vector<nb::AcceptedLoop>& accepted,
                          const nb::posegraph::OptimiserOptions& options) {
  const auto print_solve = [](const nb::OnlineSolve& s) {
    std::cout << "back-end: solve at frame " << s.frame << ": " << s.nodes << " nodes, " << s.loop_edges
              << " loop edges, " << s.start_rotation_deg << " deg off at the start" << (s.warm ? " (warm), " : ", ")
              << s.iterations << " iterations, " << s.time_s << " s" << std::endl;
  };
  if (o.online) return nb::optimise_online(odometry_graph, accepted, options, nb::WarmSolve::light, print_solve);
  nb::AcceptedLoop all;
  all.frame = odometry_graph.nodes.rbegin()->first;
  for (const auto& a : accepted) all.edges.insert(all.edges.end(), a.edges.begin(), a.edges.end());
  return nb::optimise_online(odometry_graph, {all}, options, nb::WarmSolve::light, print_solve);
}

struct Solved {
  nb::OnlineResult result;
  std::vector<nb::Pose> optimised;      // every frame
  std::vector<nb::AcceptedLoop> loops;  // as the back-end saw them (on the key-frames with --keyframe-graph)
};

// The back-end on the whole odometry graph, or (--keyframe-graph) on its key-frames, every other frame placed
// from its key-frame after the solves.
Solved solve_graph(const Options& o, const nb::posegraph::PoseGraph& odometry_graph,
                   const std::vector<nb::AcceptedLoop>& accepted, const nb::posegraph::OptimiserOptions& options) {
  if (!o.keyframe_graph) {
    nb::OnlineResult r = back_end(o, odometry_graph, accepted, options);
    std::vector<nb::Pose> optimised = nb::posegraph::poses_in_id_order(r.graph);
    return {std::move(r), std::move(optimised), accepted};
  }
  const nb::KeyframeGraph kg = nb::keyframe_graph(odometry_graph, o.keyframe_graph_every);
  std::vector<nb::AcceptedLoop> loops = nb::loops_on_keyframes(kg, accepted);
  std::cout << "back-end: key-frame graph of " << kg.graph.nodes.size() << " nodes and " << kg.graph.edges.size()
            << " edges (of " << odometry_graph.nodes.size() << " and " << odometry_graph.edges.size() << "), "
            << loops.size() << " loops at key-frames\n";
  nb::OnlineResult r = back_end(o, kg.graph, loops, options);
  std::vector<nb::Pose> optimised = nb::poses_of_all_frames(kg, r.graph.nodes);
  return {std::move(r), std::move(optimised), std::move(loops)};
}

// A loop counts as rejected when the back-end switched off all of its edges.
size_t rejected_loops(const nb::OnlineResult& result, const std::vector<nb::AcceptedLoop>& accepted) {
  std::set<std::pair<int, int>> off;
  for (const auto& r : result.last.rejected_loops) off.insert({r.from, r.to});
  size_t rejected = 0;
  for (const auto& a : accepted)
    rejected += !a.edges.empty() && std::all_of(a.edges.begin(), a.edges.end(), [&](const nb::posegraph::Edge& e) {
      return off.count({e.from, e.to}) > 0;
    });
  return rejected;
}

// Against the sequence's ground truth: the metrics table, metrics.json and top_view.png.
void evaluate(const Checked& c, const fs::path& out, const std::vector<nb::Pose>& odometry,
              const std::vector<nb::Pose>& optimised, const std::vector<nb::AcceptedLoop>& accepted, size_t rejected,
              const nb::OnlineResult& result, const Timing& timing, double fps, const std::string& refinement,
              const nlohmann::ordered_json& place) {
  const std::vector<nb::Pose> gt =
      nb::se3::relative_to_first({c.seq.poses().begin(), c.seq.poses().begin() + static_cast<long>(c.n)});
  nb::MetricOptions seven;
  seven.align = nb::Alignment::seven_dof;
  const Evaluation ev{nb::evaluate_odometry(gt, odometry), nb::evaluate_odometry(gt, optimised),
                      nb::evaluate_odometry(gt, odometry, seven), nb::evaluate_odometry(gt, optimised, seven)};
  const LoopEdgeErrors loop_errors = loop_edge_errors(accepted, gt);
  std::cout << "loop edges: " << loop_errors.edges << ", median error " << loop_errors.median_trans_m << " m, "
            << loop_errors.median_rot_deg << " deg against the ground truth\n";
  write_metrics((out / "metrics.json").string(), ev, accepted.size(), rejected, loop_errors, timing, fps, result.solves,
                refinement, place);
  nb::print_metrics_table(std::cout, {{"odometry", ev.odometry},
                                      {"optimised", ev.optimised},
                                      {"odometry+7dof", ev.odometry_seven_dof},
                                      {"optimised+7dof", ev.optimised_seven_dof}});
  std::vector<std::pair<int, int>> links;
  for (const auto& a : accepted)
    for (const auto& e : a.edges) links.emplace_back(e.from, e.to);
  const auto positions = [](const std::vector<nb::Pose>& traj) {
    std::vector<Eigen::Vector3d> p;
    for (const nb::Pose& T : traj) p.push_back(T.translation());
    return p;
  };
  char caption[160];
  std::snprintf(caption, sizeof(caption), "t_err %.2f %% -> %.2f %%, ATE %.2f m -> %.2f m (no alignment)",
                ev.odometry.t_err_pct, ev.optimised.t_err_pct, ev.odometry.ate_m, ev.optimised.ate_m);
  nb::plot_top_view(
      (out / "top_view.png").string(),
      {{"ground truth", positions(gt)}, {"odometry", positions(odometry)}, {"optimised", positions(optimised)}}, links,
      "sequence " + c.seq.name() + ": " + std::to_string(accepted.size()) + " loops", caption);
}

// The place recognition's cost per frame and, where the dataset has loop truth (nb_synth's loops/), the
// precision and recall of the accepted loops (printed too).
nlohmann::ordered_json place_recognition_report(const Checked& c, const std::string& data, const LoopClosing& loops) {
  const double ms = 1000.0 / static_cast<double>(c.n);
  nlohmann::ordered_json j{{"recogniser", nb::loop_source_name(loops.recogniser)},
                           {"bow_loops", loops.found.bow_loops},
                           {"learned_loops", loops.found.learned_loops},
                           {"ms_per_frame",
                            {{"read_images", loops.found.read_s * ms},
                             {"orb_features", loops.found.features_s * ms},
                             {"bow_queries_and_checks", loops.found.bow_s * ms},
                             {"learned_descriptors", loops.describe_s * ms},
                             {"learned_queries_and_checks", loops.found.learned_s * ms},
                             {"depth_net_for_checks", loops.found.check_depth_s * ms}}}};
  const std::string truth = (fs::path(data) / "loops" / c.seq.name()).string();
  if (!fs::is_regular_file(truth + ".txt")) return j;
  const auto within = [&](std::vector<nb::LoopPair> pairs) {  // a --frames run: the pairs it reaches
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [&](const nb::LoopPair& p) { return p.j >= c.n; }),
                pairs.end());
    return pairs;
  };
  const nb::place::LoopScores s = nb::place::evaluate_loops(
      loops.found.loops, c.seq.poses(), within(nb::read_loop_pairs(truth + ".txt")),
      within(nb::read_loop_pairs(truth + "_opposite.txt", true)), nb::LoopCriteria::same_place());
  j["precision"] = s.precision();
  j["recall"] = s.recall();
  j["opposite_recall"] = s.opposite_recall();
  j["revisits"] = {s.revisits_found, s.revisits};
  j["opposite_revisits"] = {s.opposite_revisits_found, s.opposite_revisits};
  std::cout << "place recognition (" << nb::loop_source_name(loops.recogniser) << "): precision " << s.precision()
            << " (" << s.true_positives << " of " << s.accepted << "), recall " << s.recall() << " ("
            << s.revisits_found << " of " << s.revisits << " revisit frames), opposite-direction "
            << s.opposite_revisits_found << " of " << s.opposite_revisits << "\n";
  return j;
}

// --paper: the paper's inference, each choice one of the flags it excludes.
Options paper_inference(Options o) {
  if (!o.paper) return o;
  o.online = true;             // a solve at every accepted loop
  o.information = "identity";  // no information matrices
  o.robust = "none";           // plain Levenberg-Marquardt, no rejection
  o.init = "odometry";         // from the chained odometry
  o.loop_edges = "crossed";    // the two crossed windows
  o.refine = "off";            // the pose net's edges
  return o;
}

// --loops against --vocab and the export: the place recognition to run, none without either.
std::optional<nb::LoopSource> loop_recogniser(const Options& o, nb::ExportedModels& models) {
  if (o.loops == "auto") return o.vocab.empty() ? std::nullopt : std::optional(nb::LoopSource::bow);
  const nb::LoopSource source = nb::parse_loop_source(o.loops);
  if (source != nb::LoopSource::learned && o.vocab.empty())
    nb::fail("--loops ", o.loops, " needs an ORB vocabulary (--vocab)");
  if (source != nb::LoopSource::bow) models.describe_function();  // an export without a descriptor fails here
  return source;
}

int run(const Options& options) {
  const Options o = paper_inference(options);
  // Everything that can be wrong with the inputs is checked before any work starts.
  const c10::Device device = nb::select_device(o.device, "--device");
  Checked c = checked_inputs(o, device);
  const fs::path out(o.out);
  std::vector<nb::NamedPath> outputs;
  for (const char* file : {"odometry.txt", "optimised.txt", "loops.txt", "graph.g2o", "metrics.json", "top_view.png"})
    outputs.push_back({"--out", (out / file).string()});
  const Information info = edge_information(o, c.sigmas_path, c.models.export_id);
  const nb::posegraph::OptimiserOptions backend = backend_options(o);
  nb::place::LoopDetectorConfig loop_config;
  if (!o.loops_config.empty()) loop_config = nb::place::load_loop_detector_config(o.loops_config);
  const std::optional<nb::LoopSource> recogniser = loop_recogniser(o, c.models);
  std::optional<nb::place::Vocabulary> vocabulary;
  if (!o.vocab.empty()) vocabulary = nb::place::load_vocabulary(o.vocab);
  nb::create_output_dir(o.out);
  nb::refuse_linked_outputs(outputs);
  nb::check_outputs(c.inputs, outputs);
  const nb::PoseRefinementOptions refine = refinement_options(o, c.models);
  const bool direct = refine.enabled() && refine.method == "direct";
  // Loop edges as good as the odometry where the direct refinement runs; the paper's crossed windows otherwise.
  const std::string loop_edges = o.loop_edges != "auto" ? o.loop_edges : direct ? "refined" : "crossed";
  const nb::LoopEdgeSource source = nb::parse_loop_edge_source(loop_edges);
  const nb::KeyframeTrackingOptions tracking = direct ? o.tracking : nb::KeyframeTrackingOptions{0, 0, 0};
  if (o.keyframe_graph && !tracking.on())
    nb::fail("--keyframe-graph needs key-frame tracking: the direct refinement (", refine.describe(),
             " here) and --keyframes > 0 or a key-frame motion rule");
  const std::string refinement =
      refine.describe() + (tracking.on() ? ", key-frame tracking " + tracking.describe() + ", " +
                                               std::to_string(tracking.pixels) + " pixels"
                                         : "");
  std::cout << "nb_infer: sequence " << c.seq.dir() << ", " << c.n << " frames, model " << o.model << " (window " << c.N
            << ", input " << c.models.width << "x" << c.models.height << "), " << nb::describe_device(device)
            << ", edge information " << info.name << ", pose refinement " << refinement << ", depth net in "
            << (c.models.depth_bfloat16 ? "bfloat16" : "float32") << "\n";
  std::cout << "nb_infer: nets warmed up in "
            << c.models.warm_up(refine.enabled(), recogniser && *recogniser != nb::LoopSource::bow, device) << " s\n";

  Stopwatch watch;
  Timing timing;
  // Every frame at the net's size once: the windows overlap by N - 1 frames, crossed windows reuse them.
  const std::vector<torch::Tensor> frames =
      nb::sequence_tensors(c.seq, c.cam, c.n, c.models.width, c.models.height, true);
  timing.emplace_back("load_frames", watch.lap());
  // Direct alignment refines the consecutive windows' edges pair by pair (each frame's depth once); the
  // crossed loop windows, and Adam, window by window through the refined pose function.
  const Eigen::Matrix3d K = c.seq.camera(c.cam, c.models.width, c.models.height).K();
  const nb::PoseFunction pose = nb::refined_pose_function(c.models.pose_function(), c.models.depth_function(),
                                                          nb::intrinsics_tensor(K), c.models.photometric, refine);
  const std::vector<nb::WindowEdge> edges = odometry_edges(c.models, direct ? c.models.pose_function() : pose, frames,
                                                           K, refine, tracking, device, watch, timing);
  const nb::posegraph::PoseGraph odometry_graph =
      tracking.on() ? nb::build_tracking_graph(edges, info.local) : nb::build_window_graph(edges, c.N, info.local);
  const std::vector<nb::Pose> odometry = nb::posegraph::poses_in_id_order(odometry_graph);
  std::cout << "front-end: " << edges.size() << " window edges\n";

  LoopClosing loops;
  if (recogniser) {
    loops = close_loops(c, {*recogniser, vocabulary ? &*vocabulary : nullptr, nullptr}, loop_config, source, pose,
                        frames, odometry, K, refine, info, device, watch, timing);
    std::cout << "loop closing (" << nb::loop_source_name(*recogniser) << "): " << loops.found.loops.size()
              << " loops (" << loop_edges << " edges; depth net on " << loops.found.depth_frames << " frames; "
              << loops.found.non_metric << " without metric pose left out)\n";
  }
  const Solved solved = solve_graph(o, odometry_graph, loops.accepted, backend);
  const nb::OnlineResult& result = solved.result;
  const std::vector<nb::Pose>& optimised = solved.optimised;
  timing.emplace_back("back_end", watch.lap());
  const size_t rejected = rejected_loops(result, solved.loops);
  std::cout << "back-end: chi2 " << result.last.initial_chi2 << " -> " << result.last.final_chi2 << " ("
            << result.last.termination << "), " << rejected << " of " << loops.accepted.size() << " loops rejected\n";

  nb::write_kitti_poses((out / "odometry.txt").string(), odometry);
  nb::write_kitti_poses((out / "optimised.txt").string(), optimised);
  nb::place::write_loops((out / "loops.txt").string(), loops.found.loops);
  nb::posegraph::write_g2o((out / "graph.g2o").string(), result.graph);
  timing.emplace_back("outputs", watch.lap());
  const double total_s = watch.total();
  timing.emplace_back("total", total_s);
  const double fps = static_cast<double>(c.n) / total_s;
  std::cout << "nb_infer: " << c.n << " frames in " << total_s << " s (" << fps << " frames/s; model load and input "
            << "checks and the nets' warm-up before that)\n";
  if (c.seq.has_poses())
    evaluate(c, out, odometry, optimised, loops.accepted, rejected, result, timing, fps, refinement,
             recogniser ? place_recognition_report(c, o.data, loops) : nlohmann::ordered_json());
  std::cout << "wrote odometry.txt, optimised.txt, loops.txt, graph.g2o"
            << (c.seq.has_poses() ? ", metrics.json, top_view.png" : "") << " to " << o.out << "\n";
  return 0;
}

// The refinement's and key-frame tracking's flags beyond --refine.
void add_refinement_options(CLI::App& cli, Options& o) {
  cli.add_option("--refine-levels", o.refine_levels,
                 "Refine at these levels (images 2^level smaller) instead of the export's, e.g. 2 1 0")
      ->check(CLI::Range(0, 5));
  cli.add_option("--refine-iterations", o.refine_iterations, "Refinement steps per level instead of the export's")
      ->check(CLI::PositiveNumber);
  cli.add_option("--refine-brightness", o.refine_brightness,
                 "Direct refinement's affine brightness per frame pair: auto (the export's) | on | off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  cli.add_option("--keyframes", o.tracking.every,
                 "Direct refinement by key-frame tracking: the depth net on every K-th frame only, each frame aligned "
                 "once to its key-frame (0: every frame pair of the windows aligned, each frame's depth)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  cli.add_option("--keyframe-distance", o.tracking.distance_m,
                 "Key-frame tracking by motion: a new key-frame where the pose net's motion since the last one "
                 "passes this many metres (or --keyframe-angle; either replaces --keyframes)")
      ->check(CLI::Range(0.0, 1000.0));
  cli.add_option(
         "--keyframe-angle", o.tracking.angle_deg,
         "Key-frame tracking by motion: a new key-frame where the pose net's rotation since the last one passes "
         "this many degrees (or --keyframe-distance)")
      ->check(CLI::Range(0.0, 180.0));
  cli.add_option("--keyframe-pixels", o.tracking.pixels, "Key-frame tracking: alignment pixels per level")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  cli.add_option(
         "--depth-precision", o.depth_precision,
         "The depth net's convolutions: auto (bfloat16 on a CPU with native bfloat16, else float32) | float32 | "
         "bfloat16 (CPU only)")
      ->check(CLI::IsMember({"auto", "float32", "bfloat16"}));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"Odometry + loop closing on one sequence with exported models (the paper's inference)", "nb_infer"};
  Options o;
  cli.add_option("--model", o.model, "Exported model folder (nb_export: pose_net.pt, depth_net.pt)")->required();
  cli.add_option("--data", o.data, "Dataset root (sequences/, poses/)")->required();
  cli.add_option("--seq", o.seq, "Sequence name, e.g. 09")->required();
  cli.add_option("--vocab", o.vocab,
                 "ORB vocabulary (nb_vocab binary or DBoW2 text); without it no loop closing, unless --loops learned");
  cli.add_option("--loops", o.loops,
                 "Place recognition: bow (ORB bag of words, the paper) | learned (the depth net's global descriptor, "
                 "nearest neighbours) | both | auto (bow with --vocab, none without)")
      ->check(CLI::IsMember({"auto", "bow", "learned", "both"}));
  cli.add_option("--loops-config", o.loops_config, "Loop detector YAML (configs/loops.yaml)");
  auto* loop_edges =
      cli.add_option(
             "--loop-edges", o.loop_edges,
             "Loop edges: crossed (the paper's crossed windows) | pnp | both | refined (the crossed windows aligned "
             "directly from the PnP pose) | auto (refined with the direct refinement on, else crossed)")
          ->check(CLI::IsMember({"auto", "crossed", "pnp", "both", "refined"}));
  auto* online =
      cli.add_flag("--online", o.online, "Optimise the graph of the frames so far at every accepted loop (the paper)");
  auto* keyframe_graph = cli.add_flag(
      "--keyframe-graph", o.keyframe_graph,
      "Optimise the key-frames only (with key-frame tracking): loop edges moved onto them, the other frames "
      "placed from their key-frame");
  cli.add_option("--keyframe-graph-every", o.keyframe_graph_every,
                 "With --keyframe-graph: only every K-th key-frame a node, the edges between them the tracking "
                 "edges composed with their covariance")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000))
      ->needs(keyframe_graph);
  cli.add_option("--out", o.out, "Output folder");
  cli.add_option("--frames", o.frames, "Use only the first N frames (0 = all)");
  cli.add_option("--camera", o.camera, "The camera whose images are read (default: the training's data.left_camera)")
      ->check(CLI::Range(0, 3));
  cli.add_option("--device", o.device, "cpu | cuda | auto")->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  cli.add_option("--posegraph-config", o.posegraph_config,
                 "Back-end YAML (configs/posegraph.yaml); default: its defaults with robust huber and loop rejection");
  auto* robust =
      cli.add_option("--robust", o.robust, "Robust kernel on loop edges: none | huber | cauchy (rejection unless none)")
          ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  auto* init =
      cli.add_option("--init", o.init,
                     "Pose graph initialisation: auto | odometry | chordal (default: the --posegraph-config's)")
          ->check(CLI::IsMember({"auto", "odometry", "chordal"}));
  auto* information =
      cli.add_option("--information", o.information,
                     "Edge information: calibrated (MODEL/edge_sigmas.json from nb_export --calibrate) | sigmas "
                     "(diagonal from the --*-sigma-* options) | identity (the paper) | auto (calibrated when the file "
                     "exists, else sigmas)")
          ->check(CLI::IsMember({"auto", "calibrated", "sigmas", "identity"}));
  auto* refine =
      cli.add_option(
             "--refine", o.refine,
             "Pose refinement: auto (the export's training config, its refine section) | off (the pose net alone) | "
             "direct | adam (that method at the export's levels)")
          ->check(CLI::IsMember({"auto", "off", "direct", "adam"}));
  add_refinement_options(cli, o);
  cli.add_option("--local-sigma-t", o.local.trans_sigma_m, "Window edge translation sigma (m)")
      ->check(CLI::PositiveNumber);
  cli.add_option("--local-sigma-r", o.local.rot_sigma_rad, "Window edge rotation sigma (rad)")
      ->check(CLI::PositiveNumber);
  cli.add_option("--loop-sigma-t", o.loop.trans_sigma_m, "Loop edge translation sigma (m)")->check(CLI::PositiveNumber);
  cli.add_option("--loop-sigma-r", o.loop.rot_sigma_rad, "Loop edge rotation sigma (rad)")->check(CLI::PositiveNumber);
  cli.add_flag("--paper", o.paper,
               "The paper's inference: --online, --information identity, --robust none (plain Levenberg-Marquardt, no "
               "rejection), --init odometry, --loop-edges crossed, --refine off")
      ->excludes(online)
      ->excludes(loop_edges)
      ->excludes(robust)
      ->excludes(init)
      ->excludes(information)
      ->excludes(refine);
  return nb::run_app(
      cli, argc, argv, [&] { return run(o); }, nb::set_torch_threads);
}
