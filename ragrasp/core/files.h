#pragma once
// Reading and writing files. Every file ragrasp writes goes through write_file_atomically: the content goes to a
// temporary file `<name>.tmp.<pid>` in the same folder, which is renamed over the target only when it is
// complete, so that a crash or a full disk never leaves a half-written file where a whole one was. The
// temporary file is removed on any failure, and temporary files of the same target that a dead process left
// behind are removed on the next write. The files of a data set, thousands at a time, are flushed by their
// writer at once instead (Flush::kByCaller).
#include <cstdint>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace ragrasp {

// How write_file_atomically's file reaches the disk.
enum class Flush {
  kEach,      // flushed before its rename, and the target's stale temporary files removed: a lone file
  kByCaller,  // neither: one of the many files of a data set, whose writer removes the stale temporary files
              // of each folder once (remove_stale_temporaries) and flushes them all (flush_filesystem) before
              // the file that marks the set complete: one flush and one listing a folder, not one a file
};

// Writes `content` to a temporary file beside `path` (with Flush::kEach, flushed to the disk), then renames it to
// `path`. On any failure the temporary file is removed and std::runtime_error names `path` and the reason (the
// OS's, e.g. "No space left on device", where there is one).
void write_file_atomically(const std::string& path, const std::string& content, Flush flush = Flush::kEach);

// Encodes `image` in the format of the path's extension (.png, .jpg, .tiff, ...) and writes it atomically.
// Throws std::runtime_error naming the file when the image cannot be encoded in that format.
void write_image(const std::string& path, const cv::Mat& image, Flush flush = Flush::kEach);

// Removes the temporary files `<name>.tmp.<pid>` in `folder` that a process no longer running left behind.
void remove_stale_temporaries(const std::string& folder);
// Whether `file_name` is such a temporary file's name (of a live process or a dead one).
bool is_temporary_file_name(const std::string& file_name);
// Flushes every file written so far on the filesystem that holds `path` to the disk (Linux's syncfs).
// Throws std::runtime_error naming `path` and the OS's reason when it cannot.
void flush_filesystem(const std::string& path);

// OpenCV's decoders refuse images of more pixels than this.
inline constexpr std::uint64_t kDecoderPixelLimit = std::uint64_t{1} << 30;

// An image whose header announces more pixels than the reader allows; read from the header, before decoding.
struct ImageTooLarge : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Decodes an image file (`flags` as cv::imread's: colour BGR by default, cv::IMREAD_UNCHANGED for depth).
// Throws std::runtime_error naming the file when it is missing or does not decode, and ImageTooLarge when (PNG,
// JPEG) it is larger than the decoder's kDecoderPixelLimit, naming its size and the memory it would need.
cv::Mat read_image(const std::string& path, int flags = cv::IMREAD_COLOR);
// The same for an image held in memory (an upload); `name` stands for the file in errors. A PNG or JPEG of more
// than `max_pixels` is refused from its header with ImageTooLarge.
cv::Mat decode_image(const std::string& bytes, const std::string& name, int flags = cv::IMREAD_COLOR,
                     std::uint64_t max_pixels = kDecoderPixelLimit);

// Copies a file over `to` (replacing it), as write_file_atomically writes. Throws std::runtime_error naming the file
// that could not be read or written and the reason.
void copy_file(const std::string& from, const std::string& to, Flush flush = Flush::kEach);

// The whole file. Throws std::runtime_error naming the file and the OS's reason when it cannot be read.
std::string read_text_file(const std::string& path);

}  // namespace ragrasp
