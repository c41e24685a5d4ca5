#pragma once
// Loading weights saved by Python into an RA-GraspNet: the authors' whole-model state dicts (RAGT-3),
// strictly by name, and Apple's ImageNet MobileViT-S checkpoint into the backbone of any model.
#include <string>
#include <vector>

#include "models/grasp_net.h"
#include "ragrasp/io/state_dict_reader.h"

namespace ragrasp {

// What a weights file held, as LoadSummary::kind says it.
inline constexpr const char* kAuthorsModel = "the authors' model";
inline constexpr const char* kImageNetBackbone = "an ImageNet backbone";
inline constexpr const char* kRagraspCheckpoint = "a ragrasp checkpoint";

struct LoadSummary {
  std::string kind;                  // kAuthorsModel, kImageNetBackbone or kRagraspCheckpoint
  int loaded = 0;                    // tensors copied
  std::vector<std::string> ignored;  // keys deliberately left out (classifier, a position code of another size)
};

// The authors' layout names backbone keys at the top level (`conv_1.`, `layer_N.`) and head keys beside
// them; ragrasp nests them under `backbone.` and `head.`. Returns "" for keys with no place in a GraspNet
// (ImageNet classifier and final 1x1 expansion).
std::string ragrasp_name_for(const std::string& python_key);

// Strict: every parameter and buffer of `net` must be in the file with its shape, and every key of the file
// must be in `net`. The only exception is `...position_encoding.pe` of another token count (another input
// size), which the model recomputes. Throws std::runtime_error naming the file and listing every problem.
LoadSummary load_authors_state_dict(models::GraspNet& net, const PythonStateDict& dict, const std::string& path);

// The backbone part only; classifier keys are ignored; a missing or mis-shaped backbone key is an error.
LoadSummary load_backbone_state_dict(models::GraspNet& net, const PythonStateDict& dict, const std::string& path);

// `--weights FILE`: a ragrasp checkpoint, an authors' whole-model state dict, or an ImageNet MobileViT-S
// checkpoint (plain, or wrapped under "state_dict"/"model"), told apart by their contents.
LoadSummary load_weights(models::GraspNet& net, const std::string& path, const std::string& expected_model);

}  // namespace ragrasp
