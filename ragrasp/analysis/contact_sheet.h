#pragma once
// A contact sheet of images with captions, for `ragrasp similarity`: a query and its most and least similar
// images.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace ragrasp {

struct SheetTile {
  cv::Mat image;           // 8-bit BGR, any size: shown as a thumbnail with its aspect kept
  std::string name, note;  // the two caption lines (e.g. the file name and the score)
};

inline constexpr int kSheetMargin = 10, kSheetTitle = 30, kSheetRowLabel = 22, kSheetCaption = 34;

// A title line; then the row "most similar": the query in the first column, `most` after it; then the row
// "least similar": `least` under `most`. Each tile is `tile` px square over its caption. The sheet is
// kSheetMargin + (1 + max(|most|, |least|)) * (tile + kSheetMargin) wide and
// kSheetTitle + 2 * (kSheetRowLabel + tile + kSheetCaption) + kSheetMargin high.
cv::Mat draw_contact_sheet(const std::string& title, const SheetTile& query, const std::vector<SheetTile>& most,
                           const std::vector<SheetTile>& least, int tile = 160);

}  // namespace ragrasp
