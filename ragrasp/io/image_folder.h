#pragma once
// The images of a folder, for the verbs that take --folder or --images.
#include <string>
#include <vector>

namespace ragrasp {

// The .png, .jpg, .jpeg and .bmp files directly in `dir` (any case), sorted by path. Throws
// std::runtime_error naming the folder when it is not one or holds no image.
std::vector<std::string> image_files(const std::string& dir);

}  // namespace ragrasp
