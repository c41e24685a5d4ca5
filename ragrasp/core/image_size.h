#pragma once
// The size of an image or of a model input, in pixels.
#include <ostream>
#include <string>

namespace ragrasp {

struct ImageSize {
  int width = 0, height = 0;

  bool square() const { return width == height; }
  friend bool operator==(ImageSize a, ImageSize b) { return a.width == b.width && a.height == b.height; }
  friend bool operator!=(ImageSize a, ImageSize b) { return !(a == b); }
};

// "640x480" (width x height).
inline std::string to_string(ImageSize size) { return std::to_string(size.width) + "x" + std::to_string(size.height); }
inline std::ostream& operator<<(std::ostream& out, ImageSize size) { return out << to_string(size); }

}  // namespace ragrasp
