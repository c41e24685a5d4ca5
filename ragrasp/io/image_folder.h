#pragma once
// The images of a folder, for the verbs that take --folder or --images.
#include <string>
#include <vector>

namespace ragrasp {

// Whether `path` ends in one of the image extensions ragrasp reads and writes: .png, .jpg, .jpeg, .bmp (any case).
bool has_image_extension(const std::string& path);

// The files directly in `dir` with an image extension, sorted by path. Throws std::runtime_error naming the
// folder when it is not one or holds no image.
std::vector<std::string> image_files(const std::string& dir);

}  // namespace ragrasp
