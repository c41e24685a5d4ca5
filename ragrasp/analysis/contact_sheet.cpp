#include "ragrasp/analysis/contact_sheet.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace ragrasp {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kInk{40, 40, 40}, kBackdrop{235, 235, 235};

// `text`, shortened with "..." until it fits `width` pixels at `scale`.
std::string fitted(std::string text, int width, double scale) {
  int baseline = 0;
  const auto fits = [&](const std::string& t) { return cv::getTextSize(t, kFont, scale, 1, &baseline).width <= width; };
  if (fits(text)) return text;
  while (!text.empty() && !fits(text + "...")) text.pop_back();
  return text + "...";
}

void put_text(cv::Mat& sheet, const std::string& text, cv::Point at, int width, double scale = 0.42) {
  cv::putText(sheet, fitted(text, width, scale), at, kFont, scale, kInk, 1, cv::LINE_AA);
}

// The tile's image scaled to fit a `tile` square, centred on the backdrop, with its caption below.
void draw_tile(cv::Mat& sheet, const SheetTile& t, cv::Point at, int tile) {
  cv::rectangle(sheet, cv::Rect(at.x, at.y, tile, tile), kBackdrop, cv::FILLED);
  if (!t.image.empty()) {
    const double scale = std::min(static_cast<double>(tile) / t.image.cols, static_cast<double>(tile) / t.image.rows);
    const cv::Size size(std::max(1, static_cast<int>(t.image.cols * scale)),
                        std::max(1, static_cast<int>(t.image.rows * scale)));
    cv::Mat thumb;
    cv::resize(t.image, thumb, size, 0, 0, cv::INTER_AREA);
    thumb.copyTo(
        sheet(cv::Rect(at.x + (tile - size.width) / 2, at.y + (tile - size.height) / 2, size.width, size.height)));
  }
  put_text(sheet, t.name, {at.x, at.y + tile + 14}, tile);
  put_text(sheet, t.note, {at.x, at.y + tile + 29}, tile);
}

}  // namespace

cv::Mat draw_contact_sheet(const std::string& title, const SheetTile& query, const std::vector<SheetTile>& most,
                           const std::vector<SheetTile>& least, int tile) {
  const int columns = 1 + static_cast<int>(std::max(most.size(), least.size()));
  const int row_height = kSheetRowLabel + tile + kSheetCaption;
  cv::Mat sheet(kSheetTitle + 2 * row_height + kSheetMargin, kSheetMargin + columns * (tile + kSheetMargin), CV_8UC3,
                cv::Scalar(255, 255, 255));
  put_text(sheet, title, {kSheetMargin, 21}, sheet.cols - 2 * kSheetMargin, 0.55);
  const auto column_x = [&](int c) { return kSheetMargin + c * (tile + kSheetMargin); };
  for (int row = 0; row < 2; ++row) {
    const int y = kSheetTitle + row * row_height;
    put_text(sheet, row == 0 ? "most similar" : "least similar", {column_x(1), y + 15}, sheet.cols - column_x(1));
    const auto& tiles = row == 0 ? most : least;
    for (std::size_t i = 0; i < tiles.size(); ++i)
      draw_tile(sheet, tiles[i], {column_x(static_cast<int>(i) + 1), y + kSheetRowLabel}, tile);
  }
  put_text(sheet, "query", {column_x(0), kSheetTitle + 15}, tile);
  draw_tile(sheet, query, {column_x(0), kSheetTitle + kSheetRowLabel}, tile);
  return sheet;
}

}  // namespace ragrasp
