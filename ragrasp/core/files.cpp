#include "ragrasp/core/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

std::runtime_error os_error(const std::string& path, const std::string& what, int error) {
  return std::runtime_error(fmt::format("{}: {} ({})", path, what, std::strerror(error)));
}

// The whole of `content` into the file descriptor, then to the disk.
void write_all(int fd, const std::string& content, const std::string& tmp) {
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw os_error(tmp, "cannot write", errno);
    data += n, left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) throw os_error(tmp, "cannot flush to the disk", errno);
}

// Temporary files `<name>.tmp.<pid>` beside `target` that a process no longer running left behind (a crash, a
// kill -9): removed, so that they do not pile up.
void remove_stale_temps(const fs::path& target) {
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string prefix = target.filename().string() + ".tmp.";
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid_text = name.substr(prefix.size());
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(pid_text);
    if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      fs::remove(it->path(), ignored);
    }
  }
}

}  // namespace

void write_atomically(const std::string& path, const std::function<void(const std::string& tmp)>& write) {
  const fs::path target(path);
  remove_stale_temps(target);
  const std::string tmp =
      (target.parent_path() / (target.filename().string() + ".tmp." + std::to_string(::getpid()))).string();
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

void write_file_atomically(const std::string& path, const std::string& content) {
  write_atomically(path, [&](const std::string& tmp) {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw os_error(tmp, "cannot create", errno);
    try {
      write_all(fd, content, tmp);
    } catch (...) {
      ::close(fd);
      throw;
    }
    if (::close(fd) != 0) throw os_error(tmp, "cannot close", errno);
  });
}

void write_image(const std::string& path, const cv::Mat& image) {
  const std::string extension = fs::path(path).extension().string();
  std::vector<uchar> bytes;
  bool encoded = false;
  try {
    encoded = !extension.empty() && cv::imencode(extension, image, bytes);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(fmt::format("{}: cannot encode the image as {} ({})", path, extension, e.what()));
  }
  if (!encoded) throw std::runtime_error(fmt::format("{}: cannot encode the image as '{}'", path, extension));
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

cv::Mat read_image(const std::string& path, int flags) {
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: no such image", path));
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(fmt::format("{}: not a readable image ({})", path, e.what()));
  }
  if (image.empty())
    throw std::runtime_error(fmt::format("{}: not a readable image (corrupt or unsupported format)", path));
  return image;
}

void copy_file(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot copy {} to {}: {}", from, to, ec.message()));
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
