#include "ragrasp/io/image_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <stdexcept>

namespace ragrasp {

namespace fs = std::filesystem;

std::vector<std::string> image_files(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(fmt::format("{}: no such folder", dir));
  static const std::set<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".bmp"};
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (entry.is_regular_file() && kExtensions.count(ext)) out.push_back(entry.path().string());
  }
  if (out.empty()) throw std::runtime_error(fmt::format("{}: no images (.png, .jpg, .jpeg, .bmp)", dir));
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace ragrasp
