#pragma once
// Layers and compositing for the synthetic scenes: each object is rendered on its own rectangle with a
// coverage and a height, so that masks, shadows and depth come from the same pixels as the colour.
#include <opencv2/core.hpp>

#include "datasets/synth_random.h"

namespace ragrasp {

// The key light. (x, y, z) is the unit vector towards it: x right, y down, z towards the camera.
struct Light {
  double x = 0, y = 0, z = 1;
  float ambient = 0.35f;
};

// One rendered object over roi (image pixels, may reach past the image border).
struct Layer {
  cv::Rect roi;
  cv::Mat colour;  // CV_32FC3, RGB in [0, 1]
  cv::Mat alpha;   // CV_32F coverage in [0, 1]
  cv::Mat height;  // CV_32F top surface above the table, pixels
};

// A layer of the given rectangle with everything zero.
Layer blank_layer(cv::Rect roi);

// Blends the layer over canvas (CV_32FC3) and, where it covers at least half a pixel, sets its height in
// height_map (CV_32F); both are whole images.
void composite(const Layer& layer, cv::Mat& canvas, cv::Mat& height_map);
// Sets mask (CV_8U, whole image) to value where the layer covers at least half a pixel.
void stamp_mask(const Layer& layer, cv::Mat& mask, uchar value = 255);
// Adds the layer's cast shadow to shadow (CV_32F darkness, whole image): its coverage shifted away from
// the light by its height, so that tall objects throw longer shadows.
void cast_shadow(const Layer& layer, const Light& light, float strength, cv::Mat& shadow);

// Low-frequency noise in [0, 1] over an image of the given size, with features about cell pixels wide.
// Writes into out, reusing its buffer, so that a caller that keeps `out` allocates no image per call.
void smooth_noise(cv::Size size, double cell, SynthRng& rng, cv::Mat& out);
// The same with features cell_x wide and cell_y high (streaks, grain).
void smooth_noise(cv::Size size, double cell_x, double cell_y, SynthRng& rng, cv::Mat& out);

}  // namespace ragrasp
