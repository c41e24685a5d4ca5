#include "ragrasp/report/progress_bar.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

namespace ragrasp {

namespace {

constexpr int kBarWidth = 24;
constexpr double kRedrawSeconds = 0.2;

}  // namespace

bool stdout_is_terminal() { return isatty(fileno(stdout)) != 0; }

std::string format_duration(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
  if (s >= 60) return fmt::format("{}:{:02}", s / 60, s % 60);
  return fmt::format("{}s", s);
}

ProgressBar::ProgressBar(std::ostream& out, std::string label, std::size_t total, bool interactive)
    : out_(out),
      label_(std::move(label)),
      total_(total),
      interactive_(interactive),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

std::string ProgressBar::line(std::size_t done, std::size_t images,
                              const std::vector<std::pair<std::string, double>>& values, double seconds) const {
  std::string text = fmt::format("{} {}/{}", label_, done, total_);
  if (interactive_) {
    const int filled = total_ ? static_cast<int>(kBarWidth * done / total_) : kBarWidth;
    text = fmt::format("{} [{}{}]", text, std::string(filled, '#'), std::string(kBarWidth - filled, '.'));
  }
  for (const auto& [name, value] : values) text += fmt::format(" {} {:.4g}", name, value);
  if (seconds > 0 && images > 0) text += fmt::format(" | {:.2f} img/s", images / seconds);
  if (done > 0 && done < total_)
    text += " | ETA " + format_duration(seconds / done * (total_ - done));
  else if (done >= total_)
    text += " | " + format_duration(seconds);
  return text;
}

void ProgressBar::update(std::size_t done, std::size_t images,
                         const std::vector<std::pair<std::string, double>>& values) {
  const auto now = std::chrono::steady_clock::now();
  const double seconds = std::chrono::duration<double>(now - start_).count();
  if (interactive_) {
    if (done < total_ && drawn_ && std::chrono::duration<double>(now - last_draw_).count() < kRedrawSeconds) return;
    // \33[K clears what a longer previous line left behind.
    out_ << '\r' << line(done, images, values, seconds) << "\33[K" << std::flush;
    drawn_ = true;
    last_draw_ = now;
    return;
  }
  const std::size_t step = std::max<std::size_t>(1, total_ / 10);
  if (done >= total_ || done >= last_printed_ + step) {
    out_ << line(done, images, values, seconds) << '\n' << std::flush;
    last_printed_ = done;
  }
}

void ProgressBar::finish() {
  if (interactive_ && drawn_) out_ << '\n' << std::flush;
  drawn_ = false;
}

}  // namespace ragrasp
