#pragma once
// The synthetic scenes rendered straight into a prepared set, with no raw tree between: the files that
// generate_synthetic_nbmod followed by prepare_dataset would write (the same letterboxed pixels, depth, labels,
// split and anchors; dataset.json's source says "synthetic ..."), without encoding the 640x480 images as PNG and
// decoding them twice (once to check them, once to letterbox them). `ragrasp synth` still writes the raw tree,
// for other tools and sizes.
#include <string>

#include "datasets/prepare.h"
#include "datasets/synth_scenes.h"

namespace ragrasp {

// Renders the images of `synth` (its seed, counts and threads; the subsets that options.subsets lists) and
// prepares them into out_root by options (input size, split, drawings; format, policy and depth_pattern do
// not apply).
// Throws std::runtime_error when a file cannot be written, or when a scene's labels have a problem that a raw
// tree's scan would report (grasp_problems: a bug of the generator, which keeps its labels inside the image);
// dataset.json is written last.
PrepareResult prepare_synthetic(const SynthOptions& synth, const std::string& out_root, const PrepareOptions& options);

// What dataset.json records as the source of such a set: "synthetic (seed 42: 1300 SSS, 3900 NSS, 0 MOS)".
std::string synthetic_source(const SynthOptions& synth);

}  // namespace ragrasp
