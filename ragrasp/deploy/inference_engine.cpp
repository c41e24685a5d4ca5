#include "ragrasp/deploy/inference_engine.h"

#include <fmt/format.h>

#include <stdexcept>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <xmmintrin.h>
#define RAGRASP_HAS_MXCSR 1
#endif

#include <torch/csrc/jit/ir/subgraph_matcher.h>
#include <torch/csrc/jit/passes/constant_propagation.h>
#include <torch/csrc/jit/passes/subgraph_rewrite.h>

#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/fused_attention.h"
#include "ragrasp/deploy/int8_quantization.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/ram/flip_average.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/mixed_precision.h"

namespace ragrasp {

namespace {

// Denormal floats (below 1.2e-38) cost tens of cycles per operation on x86. Attention maps hold many: exp()
// of very negative scores in the softmax, then the product with the values. Flushing them to zero (the
// MXCSR's FTZ and DAZ bits) changes results by less than 1e-37. The bits are per thread: this sets them on
// the calling thread and on every thread of torch's pool for one forward pass and restores them after, so
// that nothing else in the process (training, the eager path) sees the change.
class DenormalsFlushed {
 public:
  explicit DenormalsFlushed(bool active) : active_(active) {
#ifdef RAGRASP_HAS_MXCSR
    if (!active_) return;
    before_ = _mm_getcsr() & kBits;
    on_every_thread([](unsigned csr) { return csr | kBits; });
#endif
  }
  ~DenormalsFlushed() {
#ifdef RAGRASP_HAS_MXCSR
    if (active_) on_every_thread([this](unsigned csr) { return (csr & ~kBits) | before_; });
#endif
  }
  DenormalsFlushed(const DenormalsFlushed&) = delete;
  DenormalsFlushed& operator=(const DenormalsFlushed&) = delete;

 private:
#ifdef RAGRASP_HAS_MXCSR
  template <typename F>
  static void on_every_thread(F change) {
    _mm_setcsr(change(_mm_getcsr()));
    const int64_t n = at::get_num_threads();
    at::parallel_for(0, n, 1, [&](int64_t, int64_t) { _mm_setcsr(change(_mm_getcsr())); });
  }
  static constexpr unsigned kBits = 0x8040u;  // FTZ (bit 15) and DAZ (bit 6)
  unsigned before_ = 0;
#endif
  bool active_;
};

// The transformers' linear layers act on [B, N, d] tokens and trace as matmul(x, W^T) + b: BLAS, outside the
// oneDNN groups, which in LibTorch 1.13 start at convolutions only. oneDNN's inner product is markedly faster
// on these shapes, even with the layout copies on either side (docs/speed.md); with constant weights (a
// frozen graph) this runs them there.
void linear_through_onednn(std::shared_ptr<torch::jit::Graph>& graph) {
  const std::string replacement = R"IR(
graph(%x, %w, %b, %alpha):
  %none : NoneType = prim::Constant()
  %wt = aten::t(%w)
  %xm = aten::to_mkldnn(%x, %none)
  %ym = aten::mkldnn_linear(%xm, %wt, %b)
  %y = aten::to_dense(%ym, %none)
  return (%y))IR";
  torch::jit::SubgraphRewriter rewriter;
  for (const std::string add : {"aten::add_", "aten::add"})
    rewriter.RegisterRewritePattern(R"IR(
graph(%x, %w, %b, %alpha):
  %y = aten::matmul(%x, %w)
  %z = )IR" + add + R"IR((%y, %b, %alpha)
  return (%z))IR",
                                    replacement);
  const auto constant_linear = [](const torch::jit::Match& match,
                                  const std::unordered_map<std::string, torch::jit::Value*>& vmap) {
    const auto constant = [&](const char* name) { return torch::jit::toIValue(match.values_map.at(vmap.at(name))); };
    const auto w = constant("w"), b = constant("b"), alpha = constant("alpha");
    return w && w->isTensor() && w->toTensor().dim() == 2 && w->toTensor().scalar_type() == torch::kFloat &&
           !w->toTensor().is_mkldnn() && b && b->isTensor() && b->toTensor().dim() == 1 &&
           b->toTensor().scalar_type() == torch::kFloat && alpha && alpha->isScalar() &&
           alpha->toScalar().toDouble() == 1.0;
  };
  rewriter.runOnGraph(graph, constant_linear);
  torch::jit::ConstantPropagation(graph);
}

}  // namespace

InferenceEngine::InferenceEngine(const ModelConfig& config, models::GraspNet net, const AnchorConfig& anchors,
                                 const InferenceOptions& options)
    : options_(options), anchors_(anchors), input_size_(config.input_size) {
  const torch::Device& device = options_.device;
  const PrecisionChoice precision = precision_for(options_.precision, device);
  options_.precision = precision.precision;
  precision_fallback_ = precision.fallback;
  const bool int8 = options_.precision == Precision::kInt8;
  if (int8 && !runs_int8(options_.path))
    throw std::invalid_argument(
        fmt::format("int8 runs on the torchscript path, not {} (--path torchscript)", name_of(options_.path)));
  // Where it pays: on a GPU (cuDNN's NHWC kernels), and on the CPU for the optimised eager copy (ATen's oneDNN
  // convolutions skip their layout reorders). The torchscript path's oneDNN groups use a blocked layout of
  // their own, and the plain eager path stays the baseline.
  channels_last_ = options_.channels_last < 0 ? device.is_cuda() || options_.path == InferencePath::kEagerOptimized ||
                                                    (options_.path == InferencePath::kTorchScript &&
                                                     options_.precision == Precision::kBFloat16)
                                              : options_.channels_last == 1;
  std::string layout = channels_last_ ? ", channels-last" : "";
  if (options_.path != InferencePath::kEager && device.is_cpu()) layout += ", denormals flushed";
  switch (options_.path) {
    case InferencePath::kEager:
      net_ = net;
      net_->to(device);
      net_->eval();
      if (channels_last_) to_channels_last(*net_);
      what_ = "eager: the trained model as it is" + layout;
      break;
    case InferencePath::kEagerOptimized: {
      FoldSummary folded;
      net_ = folded_copy(config, net, &folded);
      net_->to(device);
      if (channels_last_) to_channels_last(*net_);
      what_ = fmt::format("eager-optimized: {} BatchNorms folded into their convolutions{}", folded.folded, layout);
      if (folded.kept) what_ += fmt::format(" ({} kept)", folded.kept);
      break;
    }
    case InferencePath::kTorchScript: {
      if (int8) {
        bool kept = false;
        torch::jit::Module quantised = calibrated_int8(config, net, anchors_, options_.calibration, &kept);
        const Int8Summary summary = summarise_int8(quantised);
        const Int8InProcess fused = optimise_int8_for_this_process(quantised);
        what_ = fmt::format(
            "torchscript int8: {} convolutions and {} linear layers quantised, {}-bit activations, calibrated on {} "
            "({}); in float: {}",
            summary.convolutions, summary.linears, int8_activation_levels() == 256 ? 8 : 7, options_.calibration.source,
            kept ? "kept in " + options_.calibration.cache : "calibrated now", summary.float_list());
        what_ += fmt::format("; {} attentions fused, {} quantize / dequantize / SiLU operators on ragrasp's kernels",
                             fused.attentions, fused.kernels);
        script_ = std::make_unique<torch::jit::Module>(std::move(quantised));
        const auto warm = torch::zeros({1, 3, input_size_.height, input_size_.width});
        for (int i = 0; i < 2; ++i) raw(warm);
        break;
      }
      models::GraspNet model = clone_model(config, net);
      model->to(device);
      // On a GPU the whole model in fp16 / bf16. On the CPU, bf16 as autocast runs it (convolutions and matrix
      // products in bf16, LayerNorm, SiLU and the rest in fp32), its casts recorded into the trace: LibTorch
      // 1.13's CPU kernels of the other operators are slower in bf16 than in fp32, and optimize_for_inference
      // is written for float graphs.
      const bool cpu_bf16 = device.is_cpu() && options_.precision == Precision::kBFloat16;
      const bool float_graph = options_.precision == Precision::kFloat32;
      if (!float_graph && !cpu_bf16) model->to(scalar_type_of(options_.precision));
      if (channels_last_) to_channels_last(*model);
      torch::jit::Module traced;
      {
        const AutocastScope autocast(cpu_bf16 ? Precision::kBFloat16 : Precision::kFloat32, device);
        traced = trace_grasp_net(model, anchors_, /*decode=*/false);
      }
      torch::jit::Module frozen = freeze_grasp_module(traced);
      what_ = "torchscript: traced, frozen (BatchNorm folded)";
      if (cpu_bf16) what_ += ", convolutions and matrix products in bf16 (autocast's casts traced)";
      if (float_graph) frozen = torch::jit::optimize_for_inference(frozen);
      if (device.is_cpu() && float_graph) {
        what_ += ", oneDNN layouts with prepacked weights";
        auto graph = frozen.get_method("forward").graph();
        linear_through_onednn(graph);
        what_ += ", linear layers in oneDNN";
        if (const int fused = fuse_attention(graph)) what_ += fmt::format(", {} attentions fused", fused);
      }
      what_ += layout;
      script_ = std::make_unique<torch::jit::Module>(std::move(frozen));
      // The graph executor profiles the first runs and optimises after: do that here, not in the caller's timing.
      const auto warm = torch::zeros({1, 3, input_size_.height, input_size_.width});
      for (int i = 0; i < 2; ++i) raw(warm);
      break;
    }
  }
}

InferenceEngine::~InferenceEngine() = default;

std::string InferenceEngine::description() const {
  std::string precision = name_of(options_.precision);
  if (!precision_fallback_.empty()) precision += " (" + precision_fallback_ + ")";
  return fmt::format("{}{}; {}; {}; {} threads", what_,
                     options_.flip_average ? "; each image averaged with its three flips" : "", precision,
                     options_.device.str(), torch::get_num_threads());
}

torch::Tensor InferenceEngine::prepare_input(const torch::Tensor& images) const {
  TORCH_CHECK(images.dim() == 4 && images.size(1) == 3, "expected images [N, 3, H, W], got ", images.sizes());
  if (script_ && (images.size(2) != input_size_.height || images.size(3) != input_size_.width))
    throw std::invalid_argument(fmt::format("the torchscript path was traced at {}; got {}x{} images",
                                            to_string(input_size_), images.size(3), images.size(2)));
  auto x = images.to(options_.device);
  // The GPU's fp16 / bf16 graphs take their own type (the CPU's bf16 graph casts where autocast would).
  if (script_ && options_.device.is_cuda() && options_.precision != Precision::kFloat32)
    x = x.to(scalar_type_of(options_.precision));
  if (channels_last_) x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  return x;
}

torch::Tensor InferenceEngine::raw(const torch::Tensor& images) {
  torch::InferenceMode guard;
  const DenormalsFlushed flushed(options_.path != InferencePath::kEager && options_.device.is_cpu());
  if (!options_.flip_average) return single_pass(images);
  return flip_averaged_raw([this](const torch::Tensor& x) { return single_pass(x); }, images.to(options_.device),
                           anchors_.anchors);
}

torch::Tensor InferenceEngine::single_pass(const torch::Tensor& images) {
  const torch::Tensor x = prepare_input(images);
  torch::Tensor out;
  if (script_) {
    out = script_->forward({x}).toTensor();
  } else {
    AutocastScope autocast(options_.precision, options_.device);
    out = net_->forward(x);
  }
  return out.to(torch::kFloat).contiguous();
}

torch::Tensor InferenceEngine::decoded(const torch::Tensor& images) {
  const torch::Tensor r = raw(images);
  torch::InferenceMode guard;
  return decode(r, anchors_);
}

}  // namespace ragrasp
