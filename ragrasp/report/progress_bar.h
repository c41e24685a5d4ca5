#pragma once
// A progress bar for the batches of an epoch: batch i/n, named values (the loss terms), images/s and the
// time left. On a terminal it redraws one line in place; otherwise (a log file, a pipe) it prints a plain
// line every tenth of the way, so that logs stay readable.
#include <chrono>
#include <cstddef>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

namespace ragrasp {

class ProgressBar {
 public:
  // `interactive`: redraw in place (use stdout_is_terminal() for std::cout).
  ProgressBar(std::ostream& out, std::string label, std::size_t total, bool interactive);

  // `done` steps of `total` finished, `images` processed so far.
  void update(std::size_t done, std::size_t images, const std::vector<std::pair<std::string, double>>& values);
  // Ends the line (a terminal's bar stays on screen with its last values).
  void finish();

 private:
  std::string line(std::size_t done, std::size_t images, const std::vector<std::pair<std::string, double>>& values,
                   double seconds) const;

  std::ostream& out_;
  std::string label_;
  std::size_t total_;
  bool interactive_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  std::size_t last_printed_ = 0;
  bool drawn_ = false;
};

bool stdout_is_terminal();

// "1:02:03", "4:05" or "12s".
std::string format_duration(double seconds);

}  // namespace ragrasp
