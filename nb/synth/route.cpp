#include "nb/synth/route.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <set>

#include <Eigen/Geometry>

#include "nb/base/error.h"
#include "nb/synth/noise.h"

namespace nb::synth {
namespace {

// Headings on the grid: 0 +x, 1 +z, 2 -x, 3 -z. Right of +z is +x (camera x right, y down, z forward).
constexpr int kDi[4] = {1, 0, -1, 0}, kDj[4] = {0, 1, 0, -1};
inline int right_of(int h) { return (h + 3) % 4; }
inline int left_of(int h) { return (h + 1) % 4; }
inline int reverse_of(int h) { return (h + 2) % 4; }

struct Node {
  int i, j;
  bool operator<(const Node& o) const { return i != o.i ? i < o.i : j < o.j; }
  bool operator==(const Node& o) const { return i == o.i && j == o.j; }
};
inline Node step(Node n, int h) { return {n.i + kDi[h], n.j + kDj[h]}; }
inline int heading(Node a, Node b) {
  for (int h = 0; h < 4; ++h)
    if (step(a, h) == b) return h;
  fail("route: nodes are not neighbours");
}

// Walk builder: appends edges, never a U-turn, and remembers every traversed edge.
class Walk {
 public:
  Walk(Node start, int h) : nodes_{start}, headings_{h} {}
  Node node() const { return nodes_.back(); }
  int heading_in() const { return headings_.back(); }  // for the start: the heading we pretend to arrive with
  size_t edges() const { return nodes_.size() - 1; }
  const std::vector<Node>& nodes() const { return nodes_; }
  void go(int h) {
    if (h == reverse_of(heading_in())) fail("route: U-turn");
    const Node a = node(), b = step(a, h);
    used_.insert({std::min(a, b), std::max(a, b)});
    nodes_.push_back(b);
    headings_.push_back(h);
  }
  bool used(Node a, int h) const {
    const Node b = step(a, h);
    return used_.count({std::min(a, b), std::max(a, b)}) > 0;
  }

 private:
  std::vector<Node> nodes_;
  std::vector<int> headings_;
  std::set<std::pair<Node, Node>> used_;
};

// Shortest no-U-turn node path from the walk's end to `target`, arriving with a heading that allows
// leaving along `next_heading`; nodes must satisfy `inside`. Appends it to the walk.
template <typename Inside>
void drive_to(Walk& walk, Node target, int next_heading, const Inside& inside) {
  using State = std::pair<Node, int>;
  std::map<State, State> parent;
  std::deque<State> queue{{walk.node(), walk.heading_in()}};
  parent[queue.front()] = queue.front();
  while (!queue.empty()) {
    const State s = queue.front();
    queue.pop_front();
    if (s.first == target && s.second != reverse_of(next_heading)) {
      std::vector<int> moves;
      for (State c = s; !(c == parent[c]); c = parent[c]) moves.push_back(c.second);
      for (auto it = moves.rbegin(); it != moves.rend(); ++it) walk.go(*it);
      return;
    }
    for (int h : {s.second, left_of(s.second), right_of(s.second)}) {
      const State n{step(s.first, h), h};
      if (!inside(n.first) || parent.count(n)) continue;
      parent[n] = s;
      queue.push_back(n);
    }
  }
  fail("route: no path to the revisited street");
}

// Loop route inside a compact district of kSize x kSize crossings: a lap around one block (so the
// start is revisited soon), then alternately new streets and replays of earlier stretches, in the
// opposite or the same direction.
std::vector<Node> loop_walk(uint32_t seed, size_t edges_needed) {
  constexpr int kSize = 6;
  auto inside = [](Node n) { return n.i >= 0 && n.j >= 0 && n.i < kSize && n.j < kSize; };
  int h = static_cast<int>(hash(seed, 1) % 4);
  Walk walk({2, 2}, h);
  const bool right = unit(hash(seed, 2)) < 0.5f;
  for (int k = 0; k < 4; ++k, h = right ? right_of(h) : left_of(h)) walk.go(h);
  walk.go(h);  // the first street again
  for (int round = 0; walk.edges() < edges_needed; ++round) {
    const uint32_t r = hash(seed, 10, round);
    // Explore: prefer streets not driven yet.
    const int explore = 2 + static_cast<int>(hash(r, 1) % 4);
    for (int k = 0; k < explore; ++k) {
      std::vector<int> fresh, any;
      for (int c : {walk.heading_in(), left_of(walk.heading_in()), right_of(walk.heading_in())}) {
        if (!inside(step(walk.node(), c))) continue;
        any.push_back(c);
        if (!walk.used(walk.node(), c)) fresh.push_back(c);
      }
      const std::vector<int>& pick = fresh.empty() ? any : fresh;
      walk.go(pick[hash(r, 2, k) % pick.size()]);
    }
    // Revisit: an earlier stretch of 3-5 edges, reversed on even rounds.
    const std::vector<Node> past = walk.nodes();
    const size_t len = 3 + hash(r, 3) % 3;
    if (past.size() < len + 2) continue;
    const size_t a = hash(r, 4) % (past.size() - len - 1);
    std::vector<Node> stretch(past.begin() + static_cast<long>(a), past.begin() + static_cast<long>(a + len + 1));
    if (round % 2 == 0) std::reverse(stretch.begin(), stretch.end());
    drive_to(walk, stretch[0], heading(stretch[0], stretch[1]), inside);
    for (size_t k = 1; k < stretch.size(); ++k) walk.go(heading(stretch[k - 1], stretch[k]));
  }
  return walk.nodes();
}

// Open route: a staircase towards one diagonal, so no place is ever seen twice.
std::vector<Node> open_walk(uint32_t seed, size_t edges_needed) {
  const int q = static_cast<int>(hash(seed, 1) % 4);
  const int ha = q, hb = left_of(q);  // e.g. +x then +z
  int h = unit(hash(seed, 2)) < 0.5f ? ha : hb;
  Walk walk({0, 0}, h);
  for (int run = 0; walk.edges() < edges_needed; ++run, h = h == ha ? hb : ha) {
    const int n = 2 + static_cast<int>(hash(seed, 3, run) % 4);
    for (int k = 0; k < n; ++k) walk.go(h);
  }
  return walk.nodes();
}

struct PathSample {
  Eigen::Vector2d p;  // x, z
  double yaw;         // forward = (sin yaw, cos yaw)
  double curvature;   // 1/m, 0 on straights
};

// Dense samples (every ds metres) of the lane line through the nodes, corners rounded with radius r.
std::vector<PathSample> lane_path(const StreetGrid& streets, const std::vector<Node>& nodes, double r, double ds) {
  auto pos = [&](Node n) { return Eigen::Vector2d(streets.street_x(n.i), streets.street_z(n.j)); };
  auto dir = [&](size_t k) { return (pos(nodes[k + 1]) - pos(nodes[k])).normalized(); };
  auto right = [](const Eigen::Vector2d& d) { return Eigen::Vector2d(d.y(), -d.x()); };
  const double o = StreetGrid::kLaneOffset;
  std::vector<PathSample> out;
  double carry = 0;  // distance already covered past the last sample
  auto line = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const double len = (b - a).norm();
    const Eigen::Vector2d d = (b - a) / len;
    const double yaw = std::atan2(d.x(), d.y());
    double s = carry;
    for (; s < len; s += ds) out.push_back({a + s * d, yaw, 0});
    carry = s - len;
  };
  auto arc = [&](const Eigen::Vector2d& c, double phi0, double sweep) {
    const double len = std::abs(sweep) * r, sgn = sweep > 0 ? 1 : -1;
    double s = carry;
    for (; s < len; s += ds) {
      const double phi = phi0 + sgn * s / r;
      const Eigen::Vector2d p = c + r * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      const Eigen::Vector2d t = sgn * Eigen::Vector2d(-std::sin(phi), std::cos(phi));
      out.push_back({p, std::atan2(t.x(), t.y()), 1 / r});
    }
    carry = s - len;
  };
  Eigen::Vector2d from = pos(nodes[0]) + o * right(dir(0));
  for (size_t k = 1; k + 1 < nodes.size(); ++k) {
    const Eigen::Vector2d d1 = dir(k - 1), d2 = dir(k);
    if ((d1 - d2).norm() < 1e-9) continue;  // straight on
    const Eigen::Vector2d corner = pos(nodes[k]) + o * right(d1) + o * right(d2);
    const Eigen::Vector2d t1 = corner - r * d1, t2 = corner + r * d2, c = corner - r * d1 + r * d2;
    line(from, t1);
    const double phi0 = std::atan2(t1.y() - c.y(), t1.x() - c.x()), phi1 = std::atan2(t2.y() - c.y(), t2.x() - c.x());
    double sweep = phi1 - phi0;
    while (sweep > M_PI) sweep -= 2 * M_PI;
    while (sweep < -M_PI) sweep += 2 * M_PI;
    arc(c, phi0, sweep);
    from = t2;
  }
  line(from, pos(nodes.back()) + o * right(dir(nodes.size() - 2)));
  return out;
}

double wrap_angle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

std::vector<Pose> make_route(const StreetGrid& streets, const RouteOptions& opt, uint64_t seed64) {
  if (opt.frames <= 0) fail("route: frames must be positive, got ", opt.frames);
  if (!(opt.min_speed > 0 && opt.max_speed >= opt.min_speed))
    fail("route: need 0 < min_speed <= max_speed, got ", opt.min_speed, " and ", opt.max_speed);
  const uint32_t seed = hash(fold_seed(seed64), 0x40);
  const double dt = 1 / opt.rate_hz, ds = 0.25;
  // Enough streets for the whole drive at top speed (edges are >= 39 m; corners cost a little).
  const size_t edges = static_cast<size_t>(opt.frames * dt * opt.max_speed / 35.0) + 3;
  const std::vector<Node> nodes = opt.kind == RouteKind::loop ? loop_walk(seed, edges) : open_walk(seed, edges);
  const std::vector<PathSample> path = lane_path(streets, nodes, opt.turn_radius, ds);

  // Speed limit along the path: a smooth random target, the corner speed in turns, then braking and
  // acceleration limits by a backward and a forward pass.
  const size_t n = path.size();
  const double turn = std::clamp(opt.turn_speed, opt.min_speed, opt.max_speed);
  std::vector<double> v(n);
  for (size_t k = 0; k < n; ++k) {
    const float noise = value_noise(static_cast<float>(k * ds / 180.0), 0.5f, seed + 7);
    const double target = opt.min_speed + (opt.max_speed - opt.min_speed) * std::clamp((noise - 0.1) / 0.6, 0.0, 1.0);
    v[k] = path[k].curvature > 0 ? std::min(target, turn) : target;
  }
  for (size_t k = n - 1; k-- > 0;) v[k] = std::min(v[k], std::sqrt(v[k + 1] * v[k + 1] + 2 * opt.acceleration * ds));
  for (size_t k = 1; k < n; ++k) v[k] = std::min(v[k], std::sqrt(v[k - 1] * v[k - 1] + 2 * opt.acceleration * ds));
  auto speed_at = [&](double s) { return v[std::min(n - 1, static_cast<size_t>(s / ds))]; };

  std::vector<Pose> poses;
  poses.reserve(opt.frames);
  double s = 0;
  for (int f = 0; f < opt.frames; ++f) {
    const size_t k = static_cast<size_t>(s / ds);
    if (k + 1 >= n) fail("route: path too short for ", opt.frames, " frames");
    const double w = s / ds - k;
    const PathSample &a = path[k], &b = path[k + 1];
    const Eigen::Vector2d p = a.p + w * (b.p - a.p);
    const double yaw = a.yaw + w * wrap_angle(b.yaw - a.yaw);
    const double t = f * dt, speed = speed_at(s);
    auto wobble = [&](int channel, double period) {
      return 2.0 * value_noise(static_cast<float>(t / period), 0.5f, seed + 100 + channel) - 1;
    };
    const double lateral = 0.15 * wobble(0, 8);
    const double height = opt.camera_height + 0.01 * wobble(1, 0.7);
    const double pitch = 0.008 * wobble(2, 3) + 0.002 * wobble(3, 0.5);
    const double roll =
        0.005 * wobble(4, 4) - 0.004 * speed * speed * a.curvature * (wrap_angle(b.yaw - a.yaw) > 0 ? 1 : -1);
    const Eigen::Vector2d right(std::cos(yaw), -std::sin(yaw));
    Pose T = Pose::Identity();
    T.linear() =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    T.translation() = Eigen::Vector3d(p.x() + lateral * right.x(), -height, p.y() + lateral * right.y());
    poses.push_back(T);
    // Midpoint step of ds/dt = v(s).
    s += dt * speed_at(s + 0.5 * dt * speed);
  }
  return poses;
}

}  // namespace nb::synth
