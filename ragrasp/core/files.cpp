#include "ragrasp/core/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

std::runtime_error os_error(const std::string& path, const std::string& what, int error) {
  return std::runtime_error(fmt::format("{}: {} ({})", path, what, std::strerror(error)));
}

// The whole of `content` into the file descriptor, then (Flush::kEach) to the disk.
void write_all(int fd, const std::string& content, const std::string& tmp, Flush flush) {
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw os_error(tmp, "cannot write", errno);
    data += n, left -= static_cast<std::size_t>(n);
  }
  if (flush == Flush::kEach && ::fsync(fd) != 0) throw os_error(tmp, "cannot flush to the disk", errno);
}

constexpr std::string_view kTemporary = ".tmp.";  // <name>.tmp.<pid>

// Temporary files in `folder` that a process no longer running left behind (a crash, a kill -9): removed, so
// that they do not pile up. `target` names the file whose temporaries they are; "": those of any file.
void remove_stale_temps(const fs::path& folder, const std::string& target) {
  const std::string prefix = target.empty() ? "" : target + std::string(kTemporary);
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::size_t start = prefix.size();
    if (prefix.empty()) {
      const std::size_t marker = name.rfind(kTemporary);
      if (marker == std::string::npos) continue;
      start = marker + kTemporary.size();
    } else if (name.rfind(prefix, 0) != 0) {
      continue;
    }
    const std::string_view pid_text = std::string_view(name).substr(start);
    long pid = 0;
    const auto [parsed_to, error] = std::from_chars(pid_text.data(), pid_text.data() + pid_text.size(), pid);
    if (pid_text.empty() || error != std::errc() || parsed_to != pid_text.data() + pid_text.size() || pid <= 0)
      continue;
    if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove(it->path(), ignored);
    }
  }
}

}  // namespace

bool is_temporary_file_name(const std::string& file_name) {
  const std::size_t marker = file_name.rfind(kTemporary);
  if (marker == std::string::npos || marker == 0) return false;
  const std::string_view pid = std::string_view(file_name).substr(marker + kTemporary.size());
  return !pid.empty() && pid.find_first_not_of("0123456789") == std::string_view::npos;
}

void remove_stale_temporaries(const std::string& folder) { remove_stale_temps(folder, ""); }

void flush_filesystem(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw os_error(path, "cannot open to flush it to the disk", errno);
  const int synced = ::syncfs(fd);
  const int error = errno;
  ::close(fd);
  if (synced != 0) throw os_error(path, "cannot flush to the disk", error);
}

namespace {

// write(tmp) writes the new file at tmp, which is then renamed to `path` (files.h's write_file_atomically); with
// Flush::kByCaller, without the listing of the target's folder for stale temporaries.
void replace_atomically(const std::string& path, const std::function<void(const std::string& tmp)>& write,
                        Flush flush) {
  const fs::path target(path);
  if (flush == Flush::kEach)
    remove_stale_temps(target.parent_path().empty() ? fs::path(".") : target.parent_path(), target.filename().string());
  const std::string tmp =
      (target.parent_path() / (target.filename().string() + std::string(kTemporary) + std::to_string(::getpid())))
          .string();
  try {
    write(tmp);
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error(fmt::format("{}: cannot write: {}", path, e.what()));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    std::remove(tmp.c_str());
    throw os_error(path, "cannot move the new file into place", error);
  }
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& content, Flush flush) {
  replace_atomically(
      path,
      [&](const std::string& tmp) {
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd < 0) throw os_error(tmp, "cannot create", errno);
        try {
          write_all(fd, content, tmp, flush);
        } catch (...) {
          ::close(fd);
          throw;
        }
        if (::close(fd) != 0) throw os_error(tmp, "cannot close", errno);
      },
      flush);
}

void write_image(const std::string& path, const cv::Mat& image, Flush flush) {
  const std::string extension = fs::path(path).extension().string();
  std::vector<uchar> bytes;
  bool encoded = false;
  try {
    encoded = !extension.empty() && cv::imencode(extension, image, bytes);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot encode the image as {} ({})", path, extension, e.what()));
  }
  if (!encoded) throw std::runtime_error(fmt::format("{}: cannot encode the image as '{}'", path, extension));
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()), flush);
}

namespace {

// A PNG's or JPEG's width and height from the first bytes of the file (64 KiB hold any JPEG's frame header in
// practice), without decoding it; nullopt for other formats or a header that does not parse (the decoder then
// says what is wrong).
std::optional<std::pair<std::uint64_t, std::uint64_t>> header_size(std::string_view head) {
  const auto byte = [&](std::size_t i) -> std::uint64_t { return static_cast<unsigned char>(head[i]); };
  const auto be = [&](std::size_t i, int n) {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v = v << 8 | byte(i + k);
    return v;
  };
  if (head.size() >= 24 && head.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && head.compare(12, 4, "IHDR") == 0)
    return std::make_pair(be(16, 4), be(20, 4));
  if (head.size() < 4 || byte(0) != 0xFF || byte(1) != 0xD8) return std::nullopt;
  // JPEG: walk the segments to the frame header (SOF0..SOF15 but DHT C4, JPG C8, DAC CC).
  for (std::size_t i = 2; i + 9 < head.size() && byte(i) == 0xFF;) {
    const std::uint64_t marker = byte(i + 1);
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
      return std::make_pair(be(i + 7, 2), be(i + 5, 2));
    i += 2 + be(i + 2, 2);
  }
  return std::nullopt;
}

constexpr std::size_t kHeaderBytes = 64 * 1024;

// OpenCV's decoders refuse more than 2^30 pixels (CV_IO_MAX_IMAGE_PIXELS) with a bare libpng/assertion
// message; say what the image is and what it would need instead.
void check_pixel_limit(std::string_view head, const std::string& name, std::uint64_t max_pixels) {
  if (const auto size = header_size(head); size && size->first * size->second > max_pixels)
    throw ImageTooLarge(fmt::format(
        "{}: {} x {} pixels, over the limit of {}{}; decoded as 8-bit BGR it would need {:.1f} GiB", name, size->first,
        size->second, max_pixels, max_pixels == kDecoderPixelLimit ? " (the decoder's, 2^30)" : "",
        3.0 * size->first * size->second / (1 << 30)));
}

// Runs an OpenCV decoder, turning its exceptions and empty results into errors that name the image.
template <typename Decode>
cv::Mat decoded_or_error(const std::string& name, Decode decode) {
  cv::Mat image;
  try {
    image = decode();
  } catch (const cv::Exception& e) {
    throw std::runtime_error(fmt::format("{}: not a readable image ({})", name, e.what()));
  }
  if (image.empty())
    throw std::runtime_error(fmt::format("{}: not a readable image (corrupt or unsupported format)", name));
  return image;
}

}  // namespace

cv::Mat read_image(const std::string& path, int flags) {
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: no such image", path));
  std::ifstream in(path, std::ios::binary);
  std::string head(kHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  check_pixel_limit(head, path, kDecoderPixelLimit);
  return decoded_or_error(path, [&] { return cv::imread(path, flags); });
}

cv::Mat decode_image(const std::string& bytes, const std::string& name, int flags, std::uint64_t max_pixels) {
  if (bytes.empty()) throw std::runtime_error(fmt::format("{}: empty, not an image", name));
  check_pixel_limit(std::string_view(bytes).substr(0, kHeaderBytes), name, std::min(max_pixels, kDecoderPixelLimit));
  return decoded_or_error(name, [&] {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
    return cv::imdecode(buffer, flags);
  });
}

void copy_file(const std::string& from, const std::string& to, Flush flush) {
  write_file_atomically(to, read_text_file(from), flush);
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw os_error(path, "cannot open file", errno);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw os_error(path, "cannot read file", errno);
  return text.str();
}

}  // namespace ragrasp
