#include "ragrasp/io/image_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>
#include <stdexcept>

namespace ragrasp {

namespace fs = std::filesystem;

bool has_image_extension(const std::string& path) {
  static const std::set<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".bmp"};
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return kExtensions.count(ext) > 0;
}

std::vector<std::string> image_files(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(fmt::format("{}: no such folder", dir));
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && has_image_extension(entry.path().string())) out.push_back(entry.path().string());
  if (out.empty()) throw std::runtime_error(fmt::format("{}: no images (.png, .jpg, .jpeg, .bmp)", dir));
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace ragrasp
