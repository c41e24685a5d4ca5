#include "ragrasp/deploy/int8_quantization.h"

#include <ATen/Context.h>
#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <torch/csrc/jit/passes/dead_code_elimination.h>
#include <torch/csrc/jit/passes/freeze_module.h>
#include <torch/csrc/jit/passes/quantization/finalize.h>
#include <torch/csrc/jit/passes/quantization/insert_observers.h>
#include <torch/csrc/jit/passes/quantization/insert_quant_dequant.h>
#include <torch/csrc/jit/passes/subgraph_rewrite.h>

#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/fused_attention.h"
#include "ragrasp/deploy/int8_kernels.h"
#include "ragrasp/deploy/torchscript_export.h"

namespace ragrasp {

namespace tj = torch::jit;

namespace {

// The observers the passes call: modules with forward(x) -> x that record the range they see, and
// calculate_qparams() -> (scale, zero_point). The passes read their dtype, qscheme and ch_axis attributes.
// Activations: uint8 over [min(min, 0), max(max, 0)] of all calibration images (affine, one range per tensor).
// Weights: int8 symmetric per output channel, scale = max |w| / 127.5 (PyTorch's per-channel observer).
tj::Module observer(bool weights) {
  tj::Module m(weights ? "__torch__.ragrasp.WeightObserver" : "__torch__.ragrasp.ActivationObserver");
  m.register_buffer("min_val", torch::empty({0}));
  m.register_buffer("max_val", torch::empty({0}));
  m.register_attribute("dtype", c10::IntType::get(),
                       static_cast<int64_t>(weights ? c10::ScalarType::QInt8 : c10::ScalarType::QUInt8));
  m.register_attribute("qscheme", c10::IntType::get(),
                       static_cast<int64_t>(weights ? c10::kPerChannelSymmetric : c10::kPerTensorAffine));
  m.register_attribute("ch_axis", c10::IntType::get(), int64_t{0});
  m.register_attribute("training", c10::BoolType::get(), true);
  const std::string record = weights ? R"(
def forward(self, x):
    y = x.detach().flatten(1)
    lo = torch.amin(y, 1)
    hi = torch.amax(y, 1)
)"
                                     : R"(
def forward(self, x):
    y = x.detach()
    lo = torch.amin(y)
    hi = torch.amax(y)
)";
  const std::string qparams = weights ? R"(
def calculate_qparams(self):
    scale = (torch.max(-self.min_val, self.max_val) / 127.5).clamp_min(1e-8)
    return scale, torch.zeros_like(scale).long()
)"
                                      : fmt::format(R"(
def calculate_qparams(self):
    lo = torch.clamp_max(self.min_val, 0.0)
    hi = torch.clamp_min(self.max_val, 0.0)
    scale = ((hi - lo) / {0}.0).clamp_min(1e-8)
    zero_point = torch.clamp(0 - torch.round(lo / scale), 0, {0}).long()
    return scale.reshape([1]), zero_point.reshape([1])
)",
                                                    int8_activation_levels() - 1);
  m.define(record + R"(    if self.min_val.numel() == 0:
        self.min_val = lo
        self.max_val = hi
    else:
        self.min_val = torch.min(self.min_val, lo)
        self.max_val = torch.max(self.max_val, hi)
    return x
)" + qparams);
  return m;
}

// dequantize -> silu -> quantize_per_tensor as x * sigmoid(x) on the quantised tensor: two vectorised
// quantised kernels instead of a round trip through float.
void quantised_silu(const std::shared_ptr<tj::Graph>& graph) {
  tj::SubgraphRewriter rewriter;
  rewriter.RegisterRewritePattern(R"IR(
graph(%q, %scale, %zero_point, %dtype):
  %x = aten::dequantize(%q)
  %y = aten::silu(%x)
  %r = aten::quantize_per_tensor(%y, %scale, %zero_point, %dtype)
  return (%r))IR",
                                  R"IR(
graph(%q, %scale, %zero_point, %dtype):
  %s = aten::sigmoid(%q)
  %r = quantized::mul(%q, %s, %scale, %zero_point)
  return (%r))IR");
  auto g = graph;
  rewriter.runOnGraph(g);
  tj::EliminateDeadCode(graph);
}

// LibTorch's quantised transposed convolutions take one weight scale per tensor only: each transposed
// convolution (RARA's upsampling) moves into a submodule of its own, float_layer_<i>, which the passes leave in
// float (its qconfig is none). Returns the submodules' names.
std::vector<std::string> transposed_convolutions_in_float(tj::Module& traced) {
  const std::shared_ptr<tj::Graph> graph = traced.get_method("forward").graph();
  std::vector<tj::Node*> found;
  for (tj::Node* n : graph->nodes())
    if (n->kind() == tj::aten::conv_transpose2d ||
        (n->kind() == tj::aten::_convolution && tj::toIValue(n->input(6)) && tj::toIValue(n->input(6))->toBool()))
      found.push_back(n);
  std::vector<std::string> names;
  for (tj::Node* n : found) {
    const bool plain = n->kind() == tj::aten::conv_transpose2d;
    // conv_transpose2d(input, weight, bias, stride, padding, output_padding, groups, dilation);
    // _convolution(input, weight, bias, stride, padding, dilation, transposed, output_padding, groups, ...).
    // A traced int list is a constant or a ListConstruct of constants.
    const auto list = [&](int i) {
      tj::Value* v = n->input(i);
      std::vector<int64_t> ints;
      if (const auto c = tj::toIValue(v)) {
        ints = c->toIntVector();
      } else {
        TORCH_CHECK(v->node()->kind() == tj::prim::ListConstruct, "transposed convolution: a traced list expected");
        for (tj::Value* item : v->node()->inputs()) ints.push_back(tj::toIValue(item).value().toInt());
      }
      std::string text;
      for (const int64_t k : ints) text += (text.empty() ? "" : ", ") + std::to_string(k);
      return "[" + text + "]";
    };
    const std::string stride = list(3), padding = list(4), output_padding = list(plain ? 5 : 7),
                      dilation = list(plain ? 7 : 5);
    const int64_t groups = tj::toIValue(n->input(plain ? 6 : 8))->toInt();
    const std::string name = "float_layer_" + std::to_string(names.size());
    tj::Module layer("__torch__.ragrasp.FloatLayer");
    layer.register_attribute("training", c10::BoolType::get(), false);
    layer.define(fmt::format(R"(
def forward(self, x, weight, bias: Optional[Tensor]):
    return torch.conv_transpose2d(x, weight, bias, {}, {}, {}, {}, {})
)",
                             stride, padding, output_padding, groups, dilation));
    traced.register_module(name, layer);
    tj::WithInsertPoint here(n);
    tj::Value* module = graph->insertGetAttr(graph->inputs()[0], name);
    tj::Node* call =
        graph->insertNode(graph->create(tj::prim::CallMethod, {module, n->input(0), n->input(1), n->input(2)}));
    call->s_(tj::attr::name, "forward");
    call->output()->setType(n->output()->type());
    n->output()->replaceAllUsesWith(call->output());
    n->destroy();
    names.push_back(name);
  }
  return names;
}

// LibTorch 1.13's quantised upsampling misreads an input whose strides are a transposed view's (the token map
// that a transformer reshapes back into a feature map, as in RAST's blocks): each upsampling takes a
// contiguous input.
void contiguous_before_upsampling(const std::shared_ptr<tj::Graph>& graph) {
  for (tj::Node* n : graph->nodes()) {
    if (n->kind() != tj::aten::upsample_bilinear2d && n->kind() != tj::aten::upsample_nearest2d) continue;
    tj::WithInsertPoint here(n);
    tj::Value* format = graph->insertConstant(static_cast<int64_t>(c10::MemoryFormat::Contiguous));
    tj::Node* contiguous = graph->insertNode(graph->create(tj::aten::contiguous, {n->input(0), format}));
    contiguous->output()->setType(n->input(0)->type());
    n->replaceInput(0, contiguous->output());
  }
}

// forward(images) = cat of net(image) over the batch (the header says why).
tj::Module image_by_image(const tj::Module& net) {
  tj::Module m("__torch__.ragrasp.Int8GraspNet");
  m.register_module("net", net);
  m.register_attribute("training", c10::BoolType::get(), false);
  m.define(R"(
def forward(self, images):
    outs = [self.net.forward(images[0:1])]
    for i in range(1, images.size(0)):
        outs.append(self.net.forward(images[i:i + 1]))
    return torch.cat(outs)
)");
  m.eval();
  return m;
}

}  // namespace

int int8_activation_levels() {
#if defined(__x86_64__) && defined(__GNUC__)
  if (!__builtin_cpu_supports("avx512vnni") && !__builtin_cpu_supports("avxvnni")) return 128;
#endif
  return 256;
}

bool select_int8_engine(std::string* why) {
  const auto supported = at::globalContext().supportedQEngines();
  for (const at::QEngine e : {at::QEngine::X86, at::QEngine::FBGEMM, at::QEngine::ONEDNN})
    if (std::find(supported.begin(), supported.end(), e) != supported.end()) {
      at::globalContext().setQEngine(e);
      return true;
    }
  if (why) *why = "this LibTorch has no quantised CPU kernels for x86 (FBGEMM or oneDNN): int8 cannot run";
  return false;
}

std::string Int8Summary::float_list() const {
  std::string out;
  for (const auto& [kind, n] : in_float) out += fmt::format("{}{} x{}", out.empty() ? "" : ", ", kind, n);
  return out.empty() ? "none" : out;
}

Int8Summary summarise_int8(const tj::Module& quantised) {
  Int8Summary s;
  const tj::Module net = quantised.hasattr("net") ? quantised.attr("net").toModule() : quantised;
  // A value is quantised when a quantised kernel or quantize_per_tensor made it, or an operator applied to a
  // quantised value (sigmoid, reshape, ...), until a dequantize.
  std::set<const tj::Value*> quantised_values;
  static const std::set<std::string> kFloatMath = {"aten::silu",
                                                   "aten::matmul",
                                                   "aten::softmax",
                                                   "aten::conv2d",
                                                   "aten::linear",
                                                   "aten::mul",
                                                   "aten::add",
                                                   "aten::layer_norm",
                                                   "aten::conv_transpose2d",
                                                   "aten::sigmoid",
                                                   "ragrasp_inference::attention"};
  for (const tj::Node* n : net.get_method("forward").graph()->nodes()) {
    const std::string kind = n->kind().toQualString();
    bool quantised_out = kind.rfind("quantized::", 0) == 0 || n->kind() == tj::aten::quantize_per_tensor;
    if (n->kind() != tj::aten::dequantize)
      for (const tj::Value* in : n->inputs()) quantised_out = quantised_out || quantised_values.count(in) > 0;
    if (quantised_out) {
      for (const tj::Value* out : n->outputs()) quantised_values.insert(out);
    } else if (kFloatMath.count(kind)) {
      ++s.in_float[kind];
    }
    if (kind == "quantized::conv2d" || kind == "quantized::conv2d_relu") ++s.convolutions;
    if (kind == "quantized::linear" || kind == "quantized::linear_relu") ++s.linears;
  }
  return s;
}

torch::jit::Module quantise_int8(const ModelConfig& config, models::GraspNet& net, const AnchorConfig& anchors,
                                 const std::vector<torch::Tensor>& calibration) {
  std::string why;
  if (!select_int8_engine(&why)) throw std::invalid_argument(why);
  if (calibration.empty()) throw std::invalid_argument("int8 calibration needs at least one image");
  torch::NoGradGuard no_grad;
  // BatchNorm folded first: the passes' own folding looks for a module call per layer, and the traced graph
  // reads the weights as attributes of one module instead.
  models::GraspNet folded = folded_copy(config, net);
  folded->to(torch::kCPU);
  tj::Module traced = trace_grasp_net(folded, anchors, /*decode=*/false);
  tj::QConfigDict qconfig{{"", std::make_tuple(observer(false), observer(true))}};
  for (const std::string& name : transposed_convolutions_in_float(traced)) qconfig[name] = c10::nullopt;
  tj::Module observed = tj::InsertObservers(traced, "forward", qconfig, /*inplace=*/false);
  for (const torch::Tensor& images : calibration)
    for (int64_t i = 0; i < images.size(0); ++i) observed.forward({images.slice(0, i, i + 1).to(torch::kCPU)});
  tj::Module quantised = tj::InsertQuantDeQuant(observed, "forward", /*inplace=*/false, /*debug=*/false);
  quantised = tj::Finalize(quantised);
  quantised.eval();
  quantised = tj::freeze(quantised);
  const std::shared_ptr<tj::Graph> graph = quantised.get_method("forward").graph();
  contiguous_before_upsampling(graph);
  quantised_silu(graph);
  return image_by_image(quantised);
}

Int8InProcess optimise_int8_for_this_process(torch::jit::Module& quantised) {
  tj::Module net = quantised.hasattr("net") ? quantised.attr("net").toModule() : quantised;
  const std::shared_ptr<tj::Graph> graph = net.get_method("forward").graph();
  Int8InProcess done;
  done.attentions = fuse_attention(graph);
  done.kernels = use_int8_kernels(graph);
  return done;
}

std::string int8_key(models::GraspNet& net, const std::vector<std::string>& calibration_files) {
  // FNV-1a, 64 bits, over every tensor's bytes in state-dict order, then over each file's name, size and last
  // write time (a set prepared again under the same names is other images).
  std::uint64_t h = 1469598103934665603ull;
  const auto add = [&h](const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  torch::NoGradGuard no_grad;
  const auto tensors = [&](const torch::OrderedDict<std::string, torch::Tensor>& dict) {
    for (const auto& item : dict) {
      const torch::Tensor t = item.value().detach().to(torch::kCPU).contiguous();
      add(item.key().data(), item.key().size());
      add(t.data_ptr(), t.numel() * t.element_size());
    }
  };
  tensors(net->named_parameters());
  tensors(net->named_buffers());
  for (const std::string& f : calibration_files) {
    add(f.data(), f.size() + 1);
    // A file that cannot be read adds the error values; reading it for the calibration names the problem.
    std::error_code error;
    const std::uintmax_t size = std::filesystem::file_size(f, error);
    const auto written = std::filesystem::last_write_time(f, error).time_since_epoch().count();
    add(&size, sizeof size);
    add(&written, sizeof written);
  }
  const int levels = int8_activation_levels();  // a calibration made for 7-bit activations is another one
  add(&levels, sizeof levels);
  return fmt::format("{:016x}", h);
}

}  // namespace ragrasp
