#include "ragrasp/analysis/op_profile.h"

#include <algorithm>
#include <map>

#include <torch/csrc/autograd/profiler_legacy.h>

namespace ragrasp {

std::vector<OperatorTime> profile_operators(const std::function<void()>& fn, int repeats) {
  namespace profiler = torch::autograd::profiler;
  repeats = std::max(repeats, 1);
  profiler::enableProfilerLegacy(profiler::ProfilerConfig(profiler::ProfilerState::CPU));
  try {
    for (int i = 0; i < repeats; ++i) fn();
  } catch (...) {
    profiler::disableProfilerLegacy();
    throw;
  }
  const profiler::thread_event_lists lists = profiler::disableProfilerLegacy();

  std::map<std::string, OperatorTime> by_name;
  for (const auto& events : lists) {
    // Ranges nest on one thread: a pop closes the latest push, and its time is taken from its parent's self time.
    struct Open {
      const profiler::LegacyEvent* push;
      double children_us;
    };
    std::vector<Open> stack;
    for (const auto& e : events) {
      if (e.kind() == profiler::EventKind::PushRange) {
        stack.push_back({&e, 0.0});
      } else if (e.kind() == profiler::EventKind::PopRange && !stack.empty()) {
        const Open open = stack.back();
        stack.pop_back();
        const double us = open.push->cpuElapsedUs(e);
        OperatorTime& t = by_name[open.push->name()];
        t.name = open.push->name();
        t.total_ms += us / 1000.0;
        t.self_ms += (us - open.children_us) / 1000.0;
        t.calls += 1;
        if (!stack.empty()) stack.back().children_us += us;
      }
    }
  }
  std::vector<OperatorTime> out;
  for (auto& [name, t] : by_name) {
    // Ranges the profiler adds around whole methods are not operators.
    if (name.rfind("profiler::", 0) == 0) continue;
    t.self_ms /= repeats, t.total_ms /= repeats, t.calls /= repeats;
    out.push_back(t);
  }
  std::sort(out.begin(), out.end(), [](const OperatorTime& a, const OperatorTime& b) { return a.self_ms > b.self_ms; });
  return out;
}

}  // namespace ragrasp
