#include "ragrasp/runtime/device.h"

#include <fmt/format.h>
#include <torch/cuda.h>
#include <torch/utils.h>

#include <algorithm>
#include <stdexcept>
#include <thread>

namespace ragrasp {

int hardware_threads() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

namespace {

int recorded_default_threads = 0;  // LibTorch's count before configure_torch_threads first changed it

}  // namespace

torch::Device default_device() {
  return torch::cuda::is_available() ? torch::Device(torch::kCUDA) : torch::Device(torch::kCPU);
}

torch::Device parse_device(const std::string& name) {
  if (name == "auto") return default_device();
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(name);
  } catch (const c10::Error&) {
    throw std::invalid_argument(fmt::format("unknown device '{}' (allowed: {})", name, kDeviceHelp));
  }
  if (!device.is_cpu() && !device.is_cuda())
    throw std::invalid_argument(fmt::format("device '{}': only cpu and cuda are supported", name));
  if (device.is_cuda() && !torch::cuda::is_available())
    throw std::invalid_argument(fmt::format(
        "device '{}': this LibTorch has no CUDA or no GPU is present (build against a CUDA LibTorch: docs/gpu.md)",
        name));
  if (device.is_cuda() && device.has_index() && device.index() >= static_cast<int>(torch::cuda::device_count()))
    throw std::invalid_argument(fmt::format("device '{}': there are {} GPUs (cuda:0 to cuda:{})", name,
                                            torch::cuda::device_count(), torch::cuda::device_count() - 1));
  return device;
}

int max_torch_threads() { return 4 * hardware_threads(); }

int libtorch_default_threads() {
  return recorded_default_threads > 0 ? recorded_default_threads : torch::get_num_threads();
}

int configure_torch_threads(int threads) {
  if (threads < 0 || threads > max_torch_threads())
    throw std::invalid_argument(
        fmt::format("{} threads: allowed are 1 to {} (4 per hardware thread), or 0 for one "
                    "per hardware thread",
                    threads, max_torch_threads()));
  if (recorded_default_threads == 0) recorded_default_threads = torch::get_num_threads();
  const int n = threads > 0 ? threads : hardware_threads();
  if (torch::get_num_threads() != n) torch::set_num_threads(n);
  return torch::get_num_threads();
}

void to_channels_last(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) {
    if (p.dim() != 4) continue;
    // Not p.contiguous(ChannelsLast): a depthwise weight [C, 1, k, k] counts as channels-last already and keeps
    // its strides, while its gradients come with the channels-last ones, which c10d's Reducer takes for a
    // layout mismatch (a warning, and a copy per step).
    torch::Tensor strided = torch::empty(p.sizes(), p.options().memory_format(torch::MemoryFormat::ChannelsLast));
    p.set_data(strided.copy_(p));
  }
}

}  // namespace ragrasp
