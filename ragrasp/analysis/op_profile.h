#pragma once
// Where the time of a forward pass goes, by operator, from LibTorch's autograd profiler (CPU events of the
// calling thread; the work of the OpenMP threads it waits for counts in the operator that started it).
#include <functional>
#include <string>
#include <vector>

namespace ragrasp {

struct OperatorTime {
  std::string name;     // e.g. "aten::mkldnn_convolution", "prim::mkldnn_convolution", "aten::softmax"
  double self_ms = 0;   // per call of the profiled function, without the operators it called
  double total_ms = 0;  // per call of the profiled function, with them
  double calls = 0;     // per call of the profiled function
};

// Runs `fn` `repeats` times under the profiler and returns every operator by self time, largest first.
std::vector<OperatorTime> profile_operators(const std::function<void()>& fn, int repeats = 1);

}  // namespace ragrasp
