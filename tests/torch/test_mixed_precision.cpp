// Mixed precision for training: a whole network's forward and backward pass under CPU bf16 autocast
// (LibTorch 1.13 needs layer_norm kept in fp32 there), close to fp32, and the scope leaves no trace.
#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdlib>
#include <map>
#include <optional>
#include <string>

#include "ragrasp/core/config.h"
#include "ragrasp/core/cpu_features.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/mixed_precision.h"

namespace ragrasp {
namespace {

TEST(MixedPrecision, NamesRoundTripAndUnknownOnesAreRefused) {
  for (auto p : {Precision::kFloat32, Precision::kFloat16, Precision::kBFloat16})
    EXPECT_EQ(parse_choice<Precision>(name_of(p), "precision"), p);
  try {
    parse_choice<Precision>("fp64", "precision");
    FAIL() << "fp64 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown precision 'fp64' (allowed: fp32, fp16, bf16 or int8)"),
              std::string::npos)
        << e.what();
  }
}

// One rule for every CPU: bf16 where it runs in hardware, else fp32 and the reason; fp16 never.
TEST(MixedPrecision, PrecisionForTheDevice) {
  const torch::Device cpu(torch::kCPU);
  const std::string slow = "this CPU has no bf16 instructions (AVX512-BF16 or AMX)";
  for (const std::string& bf16_slow : {std::string(), slow}) {
    EXPECT_EQ(precision_for(Precision::kFloat32, cpu, bf16_slow).precision, Precision::kFloat32);
    EXPECT_EQ(precision_for(Precision::kFloat32, cpu, bf16_slow).fallback, "");
    EXPECT_THROW(precision_for(Precision::kFloat16, cpu, bf16_slow), std::invalid_argument);
  }
  EXPECT_EQ(precision_for(Precision::kBFloat16, cpu, "").precision, Precision::kBFloat16);
  EXPECT_EQ(precision_for(Precision::kBFloat16, cpu, "").fallback, "");
  const PrecisionChoice fallback = precision_for(Precision::kBFloat16, cpu, slow);
  EXPECT_EQ(fallback.precision, Precision::kFloat32);
  EXPECT_EQ(fallback.fallback,
            "bf16 was asked for, but " + slow + ", where it would run slower than fp32: fp32 instead");
  // The default asks this CPU.
  EXPECT_EQ(precision_for(Precision::kBFloat16, cpu).precision,
            cpu_has_fast_bf16() ? Precision::kBFloat16 : Precision::kFloat32);
}

// oneDNN's instruction-set cap decides as much as the CPU: capped below AVX512_CORE_BF16, bf16 is emulated.
TEST(MixedPrecision, OneDnnCapBelowBf16MakesItSlow) {
  for (const char* below : {"SSE41", "AVX", "AVX2", "AVX2_VNNI", "AVX512_MIC", "AVX512_CORE", "AVX512_CORE_VNNI"})
    EXPECT_TRUE(cap_is_below_bf16(below)) << below;
  for (const char* from : {"AVX512_CORE_BF16", "AVX512_CORE_FP16", "AVX512_CORE_AMX", "ALL", ""})
    EXPECT_FALSE(cap_is_below_bf16(from)) << from;
  EXPECT_TRUE(cap_is_below_avx512("AVX2_VNNI"));
  EXPECT_FALSE(cap_is_below_avx512("AVX512_CORE"));

  // The variables as this test found them, put back at the end.
  std::map<std::string, std::optional<std::string>> kept;
  for (const char* name : {"ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA"}) {
    const char* value = std::getenv(name);
    kept[name] = value ? std::optional<std::string>(value) : std::nullopt;
    unsetenv(name);
  }
  const bool hardware = cpu_has_fast_bf16();
  EXPECT_EQ(hardware, cpu_has_bf16());
  setenv("ONEDNN_MAX_CPU_ISA", "avx2", 1);
  EXPECT_EQ(onednn_cap().variable, "ONEDNN_MAX_CPU_ISA");
  EXPECT_EQ(onednn_cap().value, "AVX2");
  EXPECT_FALSE(cpu_has_fast_bf16());
  if (hardware) {
    EXPECT_EQ(why_bf16_is_slow(), "ONEDNN_MAX_CPU_ISA=AVX2 keeps oneDNN from this CPU's bf16 instructions");
    setenv("DNNL_MAX_CPU_ISA", "AVX2", 1);
    setenv("ONEDNN_MAX_CPU_ISA", "ALL", 1);  // oneDNN reads ONEDNN_ before DNNL_
    EXPECT_TRUE(cpu_has_fast_bf16());
  } else {
    EXPECT_EQ(why_bf16_is_slow(), "this CPU has no bf16 instructions (AVX512-BF16 or AMX)");
  }
  for (const auto& [name, value] : kept) {
    if (value)
      setenv(name.c_str(), value->c_str(), 1);
    else
      unsetenv(name.c_str());
  }
}

TEST(MixedPrecision, Bf16TrainingStepOnTheCpu) {
  torch::set_num_threads(2);
  for (Architecture arch : {Architecture::kRagt3, Architecture::kRast}) {
    ModelConfig m;
    m.name = name_of(arch);
    m.architecture = arch;
    m.input_size = square_input(64);
    m.dropout = 0;  // the same function in both passes
    m.head = head_defaults(arch);
    torch::manual_seed(2);
    auto net = build_model(m);
    const torch::Tensor x = torch::rand({2, 3, 64, 64});
    auto forward = [&](Precision p) {
      AutocastScope scope(p, torch::kCPU);
      EXPECT_EQ(at::autocast::is_cpu_enabled(), p != Precision::kFloat32);
      return net->forward(x);
    };
    // In eval mode (BatchNorm's batch statistics over two 2x2 maps would magnify any rounding): bf16 keeps 8
    // bits of mantissa, and the outputs agree to a few per cent of their spread.
    net->eval();
    const torch::Tensor reference = forward(Precision::kFloat32).detach();
    const torch::Tensor eval_mixed = forward(Precision::kBFloat16).detach();
    EXPECT_FALSE(at::autocast::is_cpu_enabled());
    EXPECT_EQ(eval_mixed.scalar_type(), torch::kBFloat16) << m.name;
    const double spread = reference.std().item<double>();
    const double error = (eval_mixed.to(torch::kFloat) - reference).abs().mean().item<double>();
    EXPECT_LT(error, 0.05 * spread) << m.name << ": mean error " << error << ", spread " << spread;
    // A training step: gradients reach the fp32 weights.
    net->train();
    const torch::Tensor mixed = forward(Precision::kBFloat16);
    EXPECT_EQ(mixed.scalar_type(), torch::kBFloat16) << m.name;
    mixed.to(torch::kFloat).square().mean().backward();
    int with_grad = 0;
    for (const auto& p : net->parameters()) {
      if (!p.grad().defined()) continue;  // the encoder's unused template layer (docs/method.md §6)
      EXPECT_EQ(p.grad().scalar_type(), torch::kFloat);
      EXPECT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
      with_grad += p.grad().abs().sum().item<double>() > 0;
    }
    EXPECT_GT(with_grad, static_cast<int>(net->parameters().size()) / 2) << m.name;
  }
}

TEST(MixedPrecision, Fp32ScopeChangesNothing) {
  AutocastScope scope(Precision::kFloat32, torch::kCPU);
  EXPECT_FALSE(at::autocast::is_cpu_enabled());
  EXPECT_EQ(torch::mm(torch::ones({2, 2}), torch::ones({2, 2})).scalar_type(), torch::kFloat);
}

}  // namespace
}  // namespace ragrasp
