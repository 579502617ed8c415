#include "nb/eval/eval_plots.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nb/base/error.h"
#include "nb/io/atomic_file.h"

namespace nb {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(200, 200, 200), kGt(40, 40, 40), kEst(30, 30, 220), kRot(200, 90, 20);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A "nice" step (1, 2 or 5 times a power of ten) of about `approx`.
double nice_step(double approx) {
  const double p = std::pow(10.0, std::floor(std::log10(std::max(approx, 1e-12))));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= approx) return m * p;
  return 10 * p;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), std::abs(v) >= 10 || v == std::floor(v) ? "%.0f" : "%.2g", v);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.5, const cv::Scalar& c = kBlack) {
  cv::putText(img, s, p, kFont, scale, c, 1, cv::LINE_AA);
}

void save_png(const std::string& path, const cv::Mat& img) {
  write_path_atomic(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, img)) fail("cannot write PNG ", path);
  });
}

void legend(cv::Mat& img, cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  int width = 0;
  for (const auto& entry : entries) width = std::max(width, cv::getTextSize(entry.first, kFont, 0.5, 1, nullptr).width);
  cv::rectangle(img, at, at + cv::Point(56 + width, 12 + 22 * static_cast<int>(entries.size())), kGrey, 1);
  for (size_t i = 0; i < entries.size(); ++i) {
    const int y = at.y + 18 + 22 * static_cast<int>(i);
    cv::line(img, {at.x + 8, y - 4}, {at.x + 38, y - 4}, entries[i].second, 2, cv::LINE_AA);
    text(img, entries[i].first, {at.x + 46, y});
  }
}

}  // namespace

void plot_top_view(const std::string& png_path, const std::vector<TopViewTrack>& tracks,
                   const std::vector<std::pair<int, int>>& links, const std::string& title,
                   const std::string& caption) {
  const int size = 800, margin = 60;
  const cv::Scalar palette[] = {kGt, kEst, kRot, cv::Scalar(40, 160, 40)};
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  double xmin = 1e300, xmax = -1e300, zmin = 1e300, zmax = -1e300;
  for (const TopViewTrack& t : tracks)
    for (const auto& p : t.positions) {
      xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
      zmin = std::min(zmin, p.z()), zmax = std::max(zmax, p.z());
    }
  if (tracks.empty() || tracks.front().positions.empty()) fail("nothing to plot for ", png_path);
  if (tracks.size() > std::size(palette)) fail("at most ", std::size(palette), " tracks per plot (", png_path, ")");
  const double span = std::max({xmax - xmin, zmax - zmin, 1e-3});
  const double scale = (size - 2 * margin) / span;  // pixels per metre, same on both axes
  const double cx = 0.5 * (xmin + xmax), cz = 0.5 * (zmin + zmax);
  auto to_px = [&](const Eigen::Vector3d& p) {
    return cv::Point(static_cast<int>(std::lround(size / 2 + (p.x() - cx) * scale)),
                     static_cast<int>(std::lround(size / 2 - (p.z() - cz) * scale)));
  };
  const std::vector<Eigen::Vector3d>& last = tracks.back().positions;
  for (const auto& [a, b] : links)
    if (a >= 0 && b >= 0 && static_cast<size_t>(std::max(a, b)) < last.size())
      cv::line(img, to_px(last[static_cast<size_t>(a)]), to_px(last[static_cast<size_t>(b)]), cv::Scalar(40, 160, 40),
               1, cv::LINE_AA);
  std::vector<std::pair<std::string, cv::Scalar>> entries;
  for (size_t k = 0; k < tracks.size(); ++k) {
    const auto& pts = tracks[k].positions;
    for (size_t i = 1; i < pts.size(); ++i) cv::line(img, to_px(pts[i - 1]), to_px(pts[i]), palette[k], 2, cv::LINE_AA);
    entries.emplace_back(tracks[k].label, palette[k]);
  }
  if (!links.empty()) entries.emplace_back("loop edges", cv::Scalar(40, 160, 40));
  cv::circle(img, to_px(tracks.front().positions.front()), 6, kBlack, 2, cv::LINE_AA);
  text(img, "start", to_px(tracks.front().positions.front()) + cv::Point(8, -8));
  legend(img, {margin / 2, margin}, entries);
  // Scale bar: a nice length of about a fifth of the plot.
  const double bar_m = nice_step(span / 5);
  const int bar_px = static_cast<int>(bar_m * scale);
  const cv::Point b0(size - margin - bar_px, size - margin / 2);
  cv::line(img, b0, b0 + cv::Point(bar_px, 0), kBlack, 2);
  cv::line(img, b0 + cv::Point(0, -5), b0 + cv::Point(0, 5), kBlack, 2);
  cv::line(img, b0 + cv::Point(bar_px, -5), b0 + cv::Point(bar_px, 5), kBlack, 2);
  text(img, format_number(bar_m) + " m", b0 + cv::Point(bar_px / 2 - 20, -10));
  text(img, title, {margin / 2, margin / 2}, 0.6);
  text(img, caption, {margin / 2, size - 12}, 0.45);
  text(img, "x (m) right, z (m) up", {size - 230, margin / 2}, 0.45);
  save_png(png_path, img);
}

void plot_top_view(const std::string& png_path, const OdometryMetrics& m, const std::string& title) {
  char stats[128];
  std::snprintf(stats, sizeof(stats), "t_err %.2f %%  r_err %.2f deg/100m  ATE %.2f m  (align %s)", m.t_err_pct,
                m.r_err_deg_per_100m, m.ate_m, alignment_name(m.align).c_str());
  plot_top_view(png_path, {{"ground truth", m.gt_positions}, {"estimate", m.est_positions}}, {}, title, stats);
}

void plot_points(const std::string& png_path, const std::vector<PlotSeries>& series, const std::string& x_label,
                 const std::string& y_label, const std::string& title) {
  if (series.size() > 4) fail("plot_points: at most 4 series, got ", series.size());
  const int w = 900, h = 480, ml = 70, mr = 20, mt = 50, mb = 50;
  const std::array<cv::Scalar, 4> colours = {kEst, kRot, cv::Scalar(40, 160, 40), kGt};
  double x_max = 1e-9, y_max = 1e-9;
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size())
      fail("plot_points: series '", s.label, "' has ", s.x.size(), " x and ", s.y.size(), " y");
    for (size_t i = 0; i < s.x.size(); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
        x_max = std::max(x_max, s.x[i]), y_max = std::max(y_max, s.y[i]);
  }
  const double x_step = nice_step(x_max / 6), y_step = nice_step(y_max / 4);
  const double x_top = x_step * std::ceil(x_max / x_step), y_top = y_step * std::ceil(y_max / y_step);
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const int x_left = ml, x_right = w - mr, y_upper = mt, y_bottom = h - mb;
  auto px = [&](double x) { return x_left + static_cast<int>(x / x_top * (x_right - x_left)); };
  auto py = [&](double y) { return y_bottom - static_cast<int>(y / y_top * (y_bottom - y_upper)); };
  for (double y = 0; y <= y_top + 1e-9 * y_top; y += y_step) {
    cv::line(img, {x_left, py(y)}, {x_right, py(y)}, kGrey, 1);
    text(img, format_number(y), {10, py(y) + 5}, 0.4);
  }
  for (double x = 0; x <= x_top + 1e-9 * x_top; x += x_step)
    text(img, format_number(x), {px(x) - 12, y_bottom + 18}, 0.4);
  cv::rectangle(img, {x_left, y_upper}, {x_right, y_bottom}, kBlack, 1);
  std::vector<std::pair<std::string, cv::Scalar>> entries;
  for (size_t k = 0; k < series.size(); ++k) {
    for (size_t i = 0; i < series[k].x.size(); ++i)
      if (std::isfinite(series[k].x[i]) && std::isfinite(series[k].y[i]))
        cv::circle(img, {px(series[k].x[i]), py(series[k].y[i])}, 3, colours[k], cv::FILLED, cv::LINE_AA);
    entries.emplace_back(series[k].label, colours[k]);
  }
  legend(img, {x_left + 15, y_upper + 20}, entries);
  text(img, x_label, {(x_left + x_right) / 2 - 40, h - 12}, 0.45);
  text(img, y_label, {x_left, y_upper - 10}, 0.5);
  text(img, title, {10, 20}, 0.55);
  save_png(png_path, img);
}

void plot_segment_errors(const std::string& png_path, const OdometryMetrics& m, const std::string& title) {
  const int pw = 460, ph = 380, ml = 70, mt = 50, mb = 50;
  cv::Mat img(ph, 2 * pw, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::vector<double> lengths = {100, 200, 300, 400, 500, 600, 700, 800};
  auto panel = [&](int x0, const std::vector<double>& values, const std::string& ylabel, const cv::Scalar& colour) {
    double vmax = 0;
    for (double v : values)
      if (std::isfinite(v)) vmax = std::max(vmax, v);
    const double step = nice_step(std::max(vmax, 1e-6) / 4);
    const double top = step * std::ceil(std::max(vmax, 1e-6) / step);
    const int x_left = x0 + ml, x_right = x0 + pw - 20, y_top = mt, y_bottom = ph - mb;
    auto px = [&](double len) { return x_left + static_cast<int>((len - 50) / 800.0 * (x_right - x_left)); };
    auto py = [&](double v) { return y_bottom - static_cast<int>(v / top * (y_bottom - y_top)); };
    for (double v = 0; v <= top + 1e-9; v += step) {
      cv::line(img, {x_left, py(v)}, {x_right, py(v)}, kGrey, 1);
      text(img, format_number(v), {x0 + 10, py(v) + 5}, 0.4);
    }
    cv::rectangle(img, {x_left, y_top}, {x_right, y_bottom}, kBlack, 1);
    cv::Point prev(-1, -1);
    for (size_t i = 0; i < lengths.size() && i < values.size(); ++i) {
      text(img, format_number(lengths[i]), {px(lengths[i]) - 12, y_bottom + 18}, 0.4);
      if (!std::isfinite(values[i])) continue;
      const cv::Point p(px(lengths[i]), py(values[i]));
      if (prev.x >= 0) cv::line(img, prev, p, colour, 2, cv::LINE_AA);
      cv::circle(img, p, 4, colour, cv::FILLED, cv::LINE_AA);
      prev = p;
    }
    text(img, "segment length (m)", {x_left + 110, ph - 12}, 0.45);
    text(img, ylabel, {x_left, y_top - 10}, 0.5);
  };
  panel(0, m.t_err_by_length_pct, "translation error (%)", kEst);
  panel(pw, m.r_err_by_length_deg, "rotation error (deg/100 m)", kRot);
  text(img, title, {10, 20}, 0.55);
  save_png(png_path, img);
}

}  // namespace nb
