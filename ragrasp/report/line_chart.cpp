#include "ragrasp/report/line_chart.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace ragrasp {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTextScale = 0.45;
const cv::Scalar kInk{40, 40, 40}, kGrid{225, 225, 225};

struct Range {
  double lo, hi;
};

// Widens an empty or one-point range so that it can be drawn.
Range padded(Range r, bool log_axis) {
  if (!(r.lo < r.hi)) {
    const double centre = std::isfinite(r.lo) ? r.lo : (log_axis ? 1.0 : 0.0);
    return log_axis ? Range{centre / 2, centre * 2} : Range{centre - 1, centre + 1};
  }
  return r;
}

// About five ticks at 1, 2 or 5 times a power of ten.
std::vector<double> linear_ticks(Range r) {
  const double raw = (r.hi - r.lo) / 5;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {2.0, 5.0, 10.0})
    if (raw > step) step = m * magnitude;
  std::vector<double> ticks;
  for (double t = std::ceil(r.lo / step) * step; t <= r.hi + step * 1e-9; t += step) ticks.push_back(t);
  return ticks;
}

// Powers of ten, with 2 and 5 in between when the range spans less than three decades.
std::vector<double> log_ticks(Range r) {
  const int first = static_cast<int>(std::floor(std::log10(r.lo))),
            last = static_cast<int>(std::ceil(std::log10(r.hi)));
  std::vector<double> ticks;
  for (int e = first; e <= last; ++e)
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && last - first > 3) continue;
      const double t = m * std::pow(10.0, e);
      if (t >= r.lo * (1 - 1e-9) && t <= r.hi * (1 + 1e-9)) ticks.push_back(t);
    }
  return ticks;
}

std::string tick_text(double v) { return fmt::format("{:.3g}", v); }

void put_text(cv::Mat& image, const std::string& text, cv::Point at, double scale = kTextScale) {
  cv::putText(image, text, at, kFont, scale, kInk, 1, cv::LINE_AA);
}

cv::Size text_size(const std::string& text, double scale = kTextScale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline);
}

}  // namespace

cv::Mat draw_line_chart(const LineChart& chart, cv::Size size) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(255, 255, 255));
  const bool log_y = chart.log_y;
  const auto usable = [log_y](double v) { return std::isfinite(v) && (!log_y || v > 0); };

  const auto x_of = [&chart](const ChartSeries& s) -> const std::vector<double>& {
    return s.x.empty() ? chart.x : s.x;
  };
  Range xr{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (double x : chart.x) xr = {std::min(xr.lo, x), std::max(xr.hi, x)};
  for (const auto& s : chart.series)
    for (double x : s.x) xr = {std::min(xr.lo, x), std::max(xr.hi, x)};
  xr = padded(xr, false);
  Range yr{chart.y_lo, chart.y_hi};
  if (!(yr.lo < yr.hi)) {
    yr = {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (const auto& s : chart.series)
      for (double v : s.y)
        if (usable(v)) yr = {std::min(yr.lo, v), std::max(yr.hi, v)};
    yr = padded(yr, log_y);
    if (log_y) {
      const double factor = std::pow(yr.hi / yr.lo, 0.05);
      yr = {yr.lo / factor, yr.hi * factor};
    } else {
      const double margin = 0.05 * (yr.hi - yr.lo);
      yr = {yr.lo - margin, yr.hi + margin};
    }
  }

  // Plot area inside margins for the title, the tick numbers, the axis labels and, on the right, the legend.
  int legend_width = 0;
  for (const auto& s : chart.series) legend_width = std::max(legend_width, text_size(s.name).width + 45);
  const cv::Rect area(70, 40, size.width - 70 - 15 - legend_width, size.height - 40 - 55);
  const auto to_px = [&](double x, double y) {
    const double fx = (x - xr.lo) / (xr.hi - xr.lo);
    const double fy =
        log_y ? (std::log(y) - std::log(yr.lo)) / (std::log(yr.hi) - std::log(yr.lo)) : (y - yr.lo) / (yr.hi - yr.lo);
    return cv::Point2d(area.x + fx * area.width, area.y + (1 - fy) * area.height);
  };

  // Grid, ticks and numbers.
  for (double t : log_y ? log_ticks(yr) : linear_ticks(yr)) {
    const int py = static_cast<int>(std::lround(to_px(xr.lo, t).y));
    cv::line(image, {area.x, py}, {area.x + area.width, py}, kGrid, 1);
    cv::line(image, {area.x - 5, py}, {area.x, py}, kInk, 1);
    const std::string text = tick_text(t);
    put_text(image, text, {area.x - 8 - text_size(text).width, py + 5});
  }
  std::vector<double> xticks = linear_ticks(xr);
  // Epochs and anchor counts are whole numbers: no ticks between them.
  xticks.erase(
      std::remove_if(xticks.begin(), xticks.end(), [](double t) { return std::fabs(t - std::round(t)) > 1e-9; }),
      xticks.end());
  for (double t : xticks) {
    const int px = static_cast<int>(std::lround(to_px(t, yr.lo).x));
    cv::line(image, {px, area.y}, {px, area.y + area.height}, kGrid, 1);
    cv::line(image, {px, area.y + area.height}, {px, area.y + area.height + 5}, kInk, 1);
    const std::string text = tick_text(t);
    put_text(image, text, {px - text_size(text).width / 2, area.y + area.height + 22});
  }
  cv::rectangle(image, area, kInk, 1);

  // Labels and title.
  put_text(image, chart.x_label, {area.x + (area.width - text_size(chart.x_label).width) / 2, size.height - 12});
  put_text(image, chart.title, {area.x + (area.width - text_size(chart.title, 0.6).width) / 2, 26}, 0.6);
  {
    // The y label reads bottom to top: draw it on its own canvas and turn that.
    const cv::Size ts = text_size(chart.y_label);
    cv::Mat label(ts.height + 8, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    put_text(label, chart.y_label, {2, ts.height + 2});
    cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int top = std::max(0, area.y + (area.height - label.rows) / 2);
    const cv::Rect dst(4, top, label.cols, std::min(label.rows, size.height - top));
    label(cv::Rect(0, 0, dst.width, dst.height)).copyTo(image(dst));
  }

  // The series, then the legend beside the plot.
  for (const auto& s : chart.series) {
    std::vector<cv::Point> points;
    const auto flush = [&] {
      if (points.size() > 1) cv::polylines(image, points, false, s.colour, 2, cv::LINE_AA);
      points.clear();
    };
    const std::vector<double>& xs = x_of(s);
    for (std::size_t i = 0; i < s.y.size() && i < xs.size(); ++i) {
      if (!usable(s.y[i])) {
        flush();
        continue;
      }
      const cv::Point2d p = to_px(xs[i], s.y[i]);
      const cv::Point q(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
      cv::circle(image, q, 3, s.colour, cv::FILLED, cv::LINE_AA);
      points.push_back(q);
    }
    flush();
  }
  int legend_y = area.y + 12;
  for (const auto& s : chart.series) {
    const int x = area.x + area.width + 12;
    cv::line(image, {x, legend_y - 5}, {x + 25, legend_y - 5}, s.colour, 2, cv::LINE_AA);
    put_text(image, s.name, {x + 30, legend_y});
    legend_y += 20;
  }
  return image;
}

}  // namespace ragrasp
