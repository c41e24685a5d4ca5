#pragma once
// What the test suites share: where the test data and the configs are, fresh temporary folders (removed again
// when the program's tests pass), a file's bytes, sweep results built from counts, and grasps moved and turned.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "ragrasp/core/metric.h"

namespace ragrasp::test {

inline const std::string kTestData = RAGRASP_TEST_DATA;
inline const std::string kConfigs = std::filesystem::absolute(kTestData + "/../../configs").lexically_normal().string();

// The paths temp_path() named in this process, and the mutex that guards them.
struct NamedTempPaths {
  std::mutex mutex;
  std::vector<std::string> paths;
};
inline NamedTempPaths& named_temp_paths() {
  static NamedTempPaths named;
  return named;
}

// At the end of a test program whose tests all passed, removes every path that temp_path() named; a failed
// program keeps them to look at. Registered once per test program by the inline variable below.
class RemoveNamedTempPaths : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Passed()) return;
    NamedTempPaths& named = named_temp_paths();
    const std::lock_guard<std::mutex> lock(named.mutex);
    std::error_code ignored;
    for (const std::string& path : named.paths) std::filesystem::remove_all(path, ignored);
  }
};
inline const bool kNamedTempPathsRemoved = (::testing::AddGlobalTestEnvironment(new RemoveNamedTempPaths), true);

// <tmp>/ragrasp_<suite>_<pid>_<name>, not created: each test process gets paths of its own.
inline std::string temp_path(const std::string& suite, const std::string& name) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("ragrasp_" + suite + "_" + std::to_string(::getpid()) + "_" + name))
          .string();
  NamedTempPaths& named = named_temp_paths();
  const std::lock_guard<std::mutex> lock(named.mutex);
  named.paths.push_back(path);
  return path;
}

// temp_path(suite, name), emptied and created.
inline std::string fresh_temp_dir(const std::string& suite, const std::string& name) {
  const std::string dir = temp_path(suite, name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The whole file as bytes (empty when it cannot be read).
inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A sweep result of `images` images with these counts of correct ones at each threshold.
inline SweepResult sweep_counts(int images, std::array<int, 5> angle, std::array<int, 5> iou) {
  SweepResult r;
  r.images = images;
  r.angle_correct = angle;
  r.iou_correct = iou;
  for (int i = 0; i < 5; ++i) {
    r.angle_accuracy[i] = static_cast<double>(angle[i]) / images;
    r.iou_accuracy[i] = static_cast<double>(iou[i]) / images;
  }
  return r;
}

inline double rad(double degrees) { return degrees * kPi / 180.0; }

// `g` shifted by (dx, dy) pixels.
inline Grasp moved(Grasp g, double dx, double dy) {
  g.cx += dx, g.cy += dy;
  return g;
}

// `g` turned by `degrees` about its centre.
inline Grasp turned(Grasp g, double degrees) {
  g.theta = wrap_pi(g.theta + rad(degrees));
  return g;
}

}  // namespace ragrasp::test
