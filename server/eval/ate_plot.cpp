#include "eval/ate_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "core/error.hpp"

namespace rmgs::eval {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kAxis(90, 90, 90);
const cv::Scalar kGt(40, 40, 40), kEst(200, 90, 20), kErr(30, 30, 210), kRmse(0, 140, 0);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A round step (1, 2 or 5 times a power of ten) giving about `count` intervals in `range`.
double nice_step(double range, int count) {
  const double raw = std::max(range, 1e-9) / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

std::string label_of(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double size = 0.5,
          const cv::Scalar& colour = kBlack, int thickness = 1) {
  cv::putText(img, s, at, kFont, size, colour, thickness, cv::LINE_AA);
}

cv::Size text_size(const std::string& s, double size = 0.5) {
  int base = 0;
  return cv::getTextSize(s, kFont, size, 1, &base);
}

// Maps world values to pixels in a rectangle: x to the right, y up.
struct Axes {
  cv::Rect area;
  double x0 = 0, y0 = 0;  // world values at the left and bottom edges
  double sx = 1, sy = 1;  // pixels per unit
  cv::Point px(double x, double y) const {
    return {area.x + static_cast<int>(std::lround((x - x0) * sx)),
            area.y + area.height - static_cast<int>(std::lround((y - y0) * sy))};
  }
};

// Grid lines and tick labels every `step` along x and y, the frame, the axis names.
void draw_frame(cv::Mat& img, const Axes& a, double step_x, double step_y,
                const std::string& x_name, const std::string& y_name) {
  const double x1 = a.x0 + a.area.width / a.sx, y1 = a.y0 + a.area.height / a.sy;
  for (double x = std::ceil(a.x0 / step_x) * step_x; x <= x1 + 1e-9 * step_x; x += step_x) {
    const cv::Point p = a.px(x, a.y0);
    cv::line(img, {p.x, a.area.y}, {p.x, a.area.y + a.area.height}, kGrid, 1);
    const std::string s = label_of(x);
    text(img, s, {p.x - text_size(s).width / 2, a.area.y + a.area.height + 20});
  }
  for (double y = std::ceil(a.y0 / step_y) * step_y; y <= y1 + 1e-9 * step_y; y += step_y) {
    const cv::Point p = a.px(a.x0, y);
    cv::line(img, {a.area.x, p.y}, {a.area.x + a.area.width, p.y}, kGrid, 1);
    const std::string s = label_of(y);
    text(img, s, {a.area.x - 8 - text_size(s).width, p.y + 5});
  }
  cv::rectangle(img, a.area, kAxis, 1);
  const cv::Size xs = text_size(x_name, 0.55);
  text(img, x_name, {a.area.x + (a.area.width - xs.width) / 2, a.area.y + a.area.height + 42},
       0.55);
  text(img, y_name, {a.area.x - 80, a.area.y - 10}, 0.55);
}

std::vector<cv::Point> to_pixels(const Axes& a, const std::vector<core::Vec3>& pts) {
  std::vector<cv::Point> out;
  out.reserve(pts.size());
  for (const core::Vec3& p : pts) {
    const cv::Point q = a.px(p.x(), p.y());
    if (out.empty() || q != out.back()) out.push_back(q);
  }
  return out;
}

void draw_top_view(cv::Mat& img, cv::Rect area, const std::vector<core::Vec3>& gt,
                   const std::vector<core::Vec3>& est, const std::string& est_name) {
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (const auto* v : {&gt, &est})
    for (const core::Vec3& p : *v) {
      xmin = std::min(xmin, p.x());
      xmax = std::max(xmax, p.x());
      ymin = std::min(ymin, p.y());
      ymax = std::max(ymax, p.y());
    }
  // Equal axes: one scale for x and y, the data centred, 6% padding.
  const double span = std::max({xmax - xmin, ymax - ymin, 1e-3}) * 1.12;
  Axes a;
  a.area = area;
  a.sx = a.sy = std::min(area.width, area.height) / span;
  a.x0 = 0.5 * (xmin + xmax) - 0.5 * area.width / a.sx;
  a.y0 = 0.5 * (ymin + ymax) - 0.5 * area.height / a.sy;
  const double step = nice_step(span, 8);
  draw_frame(img, a, step, step, "x [m]", "y [m]");

  cv::polylines(img, to_pixels(a, gt), false, kGt, 2, cv::LINE_AA);
  cv::polylines(img, to_pixels(a, est), false, kEst, 2, cv::LINE_AA);
  const cv::Point start = a.px(gt.front().x(), gt.front().y());
  cv::circle(img, start, 6, kRmse, 2, cv::LINE_AA);
  text(img, "start", {start.x + 9, start.y - 6}, 0.45, kRmse);

  // Legend, top left inside the frame.
  const cv::Point l(area.x + 12, area.y + 12);
  cv::rectangle(img, {l.x, l.y, 300, 56}, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(img, {l.x, l.y, 300, 56}, kAxis, 1);
  cv::line(img, {l.x + 10, l.y + 18}, {l.x + 40, l.y + 18}, kGt, 2, cv::LINE_AA);
  text(img, "ground truth", {l.x + 50, l.y + 23});
  cv::line(img, {l.x + 10, l.y + 40}, {l.x + 40, l.y + 40}, kEst, 2, cv::LINE_AA);
  text(img, est_name, {l.x + 50, l.y + 45});

  // Scale bar, bottom right inside the frame: a round length near a fifth of the width.
  const double bar_m = nice_step(area.width / a.sx, 5);
  const int bar_px = static_cast<int>(std::lround(bar_m * a.sx));
  const cv::Point b(area.x + area.width - 20 - bar_px, area.y + area.height - 20);
  cv::rectangle(img, {b.x - 8, b.y - 30, bar_px + 16, 40}, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::line(img, b, {b.x + bar_px, b.y}, kBlack, 3);
  cv::line(img, {b.x, b.y - 6}, {b.x, b.y + 6}, kBlack, 2);
  cv::line(img, {b.x + bar_px, b.y - 6}, {b.x + bar_px, b.y + 6}, kBlack, 2);
  const std::string s = label_of(bar_m) + " m";
  text(img, s, {b.x + (bar_px - text_size(s).width) / 2, b.y - 10});
}

void draw_error_over_time(cv::Mat& img, cv::Rect area, const AteResult& ate) {
  const double t_end = std::max(ate.duration_s(), 1e-6);
  const double e_max = std::max(ate.translation_m.max, 1e-6) * 1.1;
  Axes a;
  a.area = area;
  a.sx = area.width / t_end;
  a.sy = area.height / e_max;
  draw_frame(img, a, nice_step(t_end, 10), nice_step(e_max, 4), "time since first pair [s]",
             "ATE [m]");
  std::vector<cv::Point> line;
  line.reserve(ate.pairs.size());
  for (std::size_t i = 0; i < ate.pairs.size(); ++i)
    line.push_back(a.px(core::to_seconds(ate.pairs[i].stamp - ate.pairs.front().stamp),
                        ate.translation_errors_m[i]));
  cv::polylines(img, line, false, kErr, 2, cv::LINE_AA);
  const int y = a.px(0, ate.translation_m.rmse).y;
  for (int x = area.x; x < area.x + area.width; x += 14)
    cv::line(img, {x, y}, {std::min(x + 7, area.x + area.width), y}, kRmse, 2);
  char buf[64];
  std::snprintf(buf, sizeof buf, "RMSE %.4f m", ate.translation_m.rmse);
  const cv::Size ts = text_size(buf);
  const cv::Point at(area.x + area.width - ts.width - 10, y - 8);
  cv::rectangle(img, {at.x - 4, at.y - ts.height - 4, ts.width + 8, ts.height + 8},
                cv::Scalar(255, 255, 255), cv::FILLED);
  text(img, buf, at, 0.5, kRmse);
}

}  // namespace

void write_ate_plot(const std::string& path, const AteResult& ate, const storage::TumTrajectory& gt,
                    const AtePlotOptions& options) {
  if (ate.pairs.empty()) throw std::invalid_argument("write_ate_plot: no pose pairs");
  if (options.width < 400) throw std::invalid_argument("write_ate_plot: width below 400");
  const int W = options.width;
  const int margin_l = 90, margin_r = 30, top = 80;
  const int map_side = W - margin_l - margin_r;
  const int err_top = top + map_side + 75, err_h = std::max(150, W / 5);
  const int H = err_top + err_h + 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));

  std::vector<core::Vec3> p_gt, p_est;
  const core::TimeNs t0 = ate.pairs.front().stamp, t1 = ate.pairs.back().stamp;
  for (const storage::StampedPose& p : gt)
    if (p.stamp >= t0 && p.stamp <= t1) p_gt.push_back(p.T_world_body.translation());
  if (p_gt.size() < 2) {
    p_gt.clear();
    for (const PosePair& p : ate.pairs)
      p_gt.push_back(p.T_world_gt.translation());
  }
  for (const PosePair& p : ate.pairs)
    p_est.push_back(p.T_world_est.translation());

  const AteOptions& o = ate.options;
  text(img, options.title.empty() ? std::string("ATE") : options.title, {margin_l, 32}, 0.75,
       kBlack, 2);
  char sub[256];
  std::snprintf(sub, sizeof sub,
                "%s alignment, %zu pairs over %.1f s | RMSE %.4f m, mean %.4f, median %.4f, "
                "max %.4f m | rot RMSE %.3f deg",
                to_string(o.alignment).c_str(), ate.pairs.size(), ate.duration_s(),
                ate.translation_m.rmse, ate.translation_m.mean, ate.translation_m.median,
                ate.translation_m.max, ate.rotation_deg.rmse);
  text(img, sub, {margin_l, 58}, 0.5);

  const std::string est_name = o.alignment == AlignmentMode::kNone
                                   ? "estimate"
                                   : "estimate (" + to_string(o.alignment) + " aligned)";
  draw_top_view(img, {margin_l, top, map_side, map_side}, p_gt, p_est, est_name);
  draw_error_over_time(img, {margin_l, err_top, map_side, err_h}, ate);

  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw core::InputError(path + ": cannot write plot: " + e.what());
  }
  if (!ok) throw core::InputError(path + ": cannot write plot");
}

}  // namespace rmgs::eval
