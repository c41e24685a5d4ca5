#pragma once
// A line chart drawn with OpenCV: axes with ticks and numbers, axis labels, a title and a legend. Used
// for a run's training curves and a sweep's accuracy against the number of anchors.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ragrasp {

struct ChartSeries {
  std::string name;
  std::vector<double> y;       // one value per x; non-finite values (and <= 0 on a log axis) are left out
  cv::Scalar colour;           // BGR
  std::vector<double> x = {};  // this series' own x values; empty: the chart's
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<double> x;
  std::vector<ChartSeries> series;
  bool log_y = false;
  // A fixed y range (e.g. 0-100 for accuracies); when lo >= hi the range follows the data.
  double y_lo = 0, y_hi = 0;
};

// Draws the chart onto a white 8-bit BGR image of the given size.
cv::Mat draw_line_chart(const LineChart& chart, cv::Size size);

}  // namespace ragrasp
