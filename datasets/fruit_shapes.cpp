#include "datasets/fruit_shapes.h"

#include <algorithm>
#include <cmath>

namespace ragrasp {

namespace {

using V3 = cv::Vec3f;

float clamp01(float x) { return std::min(1.0f, std::max(0.0f, x)); }
float smoothstep(float e0, float e1, float x) {
  const float t = clamp01((x - e0) / (e1 - e0));
  return t * t * (3 - 2 * t);
}
V3 lerp(const V3& a, const V3& b, float t) { return a + (b - a) * t; }
float fract(float x) { return x - std::floor(x); }

// Normalised radius (largest value about 1) at t in [-1, 1].
double profile(FruitProfile p, double t) {
  const double a = std::fabs(t);
  const double round = std::sqrt(std::max(0.0, 1 - t * t));
  switch (p) {
    case FruitProfile::Sphere: return round;
    case FruitProfile::Lemon: return std::pow(std::max(0.0, 1 - t * t), 0.62);  // pointed ends
    case FruitProfile::Pear: return 1.08 * round * (1 - 0.42 * smoothstep(-0.35f, 0.65f, static_cast<float>(t)));
    case FruitProfile::Capsule: return std::sqrt(std::max(0.0, 1 - std::pow(a, 6)));
    case FruitProfile::Taper: {  // thick rounded end at t = -1, narrowing to a blunt point at t = 1
      const double s = (t + 1) / 2;
      double r = 1 - 0.8 * std::pow(s, 1.2);
      if (t < -0.84) r *= std::sqrt(std::max(0.0, 1 - std::pow((t + 0.84) / 0.16, 2)));
      if (t > 0.9) r *= std::sqrt(std::max(0.0, 1 - std::pow((t - 0.9) / 0.1, 2)));
      return r;
    }
    case FruitProfile::Banana: return t > 0.86 ? 0.26 : std::pow(std::max(0.0, 1 - t * t), 0.45);
    case FruitProfile::Eggplant: {  // stem at t = -1, bulb towards t = 1
      if (t < -0.9) return 0.2;
      return (0.5 + 0.5 * smoothstep(-0.75f, 0.45f, static_cast<float>(t))) *
             std::sqrt(std::max(0.0, 1 - std::pow(a, 4)));
    }
    case FruitProfile::Corn: return (1 - 0.2 * (t + 1) / 2) * std::sqrt(std::max(0.0, 1 - std::pow(a, 5)));
    case FruitProfile::Tuber: return std::pow(std::max(0.0, 1 - t * t), 0.75) * (1 + 0.07 * std::sin(4 * t));
  }
  return round;
}

struct SkinSample {
  V3 albedo;
  float specular = 1;  // multiplies the kind's specular
};

// The colour of the skin at (t, sn) (sn: across the body, -1 to 1) and local (u, v) in pixels.
SkinSample skin(const FruitBody& f, float t, float sn, float u, float v) {
  const FruitKind& k = f.info();
  const uint32_t seed = f.skin_seed;
  const float R = static_cast<float>(f.radius);
  const float n1 = value_noise(u / R * 1.3f, v / R * 1.3f, seed);
  const float n2 = value_noise(u * 0.3f, v * 0.3f, seed + 1);
  const float n3 = value_noise(u * 1.1f, v * 1.1f, seed + 2);
  const float mix = clamp01(0.5f + 0.45f * f.tint + (n1 - 0.5f) * 1.3f);
  V3 c = lerp(k.colour_a, k.colour_b, mix);
  SkinSample out;
  // Polar coordinates around the origin, for things seen end-on from above (stems, calyxes).
  const float rho = std::sqrt(u * u + v * v) / R, phi = std::atan2(v, u);
  switch (k.skin) {
    case FruitSkin::Apple: {
      // Fine streaks running out from the stem, over a blush that varies across the fruit.
      const float streak = value_noise(phi * 14.0f + 40, rho * 3.0f, seed + 3);
      c = lerp(k.colour_a, k.colour_b, clamp01(mix * 0.85f + (streak - 0.5f) * 0.45f));
      if (n3 > 0.86f) c = lerp(c, V3(0.95f, 0.85f, 0.5f), 0.35f);
      if (rho < 0.2f) c *= 0.55f + 2.2f * rho;
      if (rho < 0.06f) c = V3(0.32f, 0.22f, 0.1f);
      break;
    }
    case FruitSkin::Citrus:
      c *= 0.94f + 0.12f * n3;
      if (rho < 0.07f) c = lerp(c, V3(0.35f, 0.4f, 0.1f), 0.7f);
      break;
    case FruitSkin::Peach:
      c = lerp(k.colour_a, k.colour_b, clamp01(mix + 0.35f * (u + v) / (2 * R)));
      c *= 0.95f + 0.1f * n3;
      if (std::fabs(sn) < 0.05f) c *= 0.85f;  // the suture
      out.specular = 0.3f;
      break;
    case FruitSkin::Tomato: {
      const float calyx = 0.3f * (0.55f + 0.45f * std::cos(5 * phi + static_cast<float>(seed % 7)));
      if (rho < calyx) c = V3(0.22f, 0.45f, 0.1f) * (0.8f + 0.3f * n3);
      if (rho < 0.05f) c = V3(0.25f, 0.5f, 0.12f);
      break;
    }
    case FruitSkin::Plum:
      c = lerp(c, V3(0.55f, 0.5f, 0.62f), 0.22f * n2);  // the bloom
      out.specular = 0.5f;
      break;
    case FruitSkin::Kiwi: c *= 0.85f + 0.3f * n3; break;
    case FruitSkin::Pear:
      if (n3 > 0.8f) c = lerp(c, V3(0.5f, 0.35f, 0.15f), 0.5f);
      if (t > 0.94f) c = V3(0.35f, 0.25f, 0.12f);
      break;
    case FruitSkin::Persimmon:
      if (rho < 0.33f * (0.45f + 0.55f * std::fabs(std::cos(2 * phi))))
        c = V3(0.36f, 0.32f, 0.13f) * (0.8f + 0.3f * n3);
      break;
    case FruitSkin::Pomegranate:
      c *= 0.85f + 0.25f * n2;
      if (rho < 0.15f * (0.7f + 0.3f * std::cos(6 * phi))) c = V3(0.45f, 0.15f, 0.1f);
      break;
    case FruitSkin::Mango:
      c = lerp(k.colour_a, k.colour_b, smoothstep(-0.7f, 0.9f, t + (n1 - 0.5f) * 0.8f + 0.3f * f.tint));
      break;
    case FruitSkin::Banana:
      c *= 0.9f + 0.1f * std::cos(sn * 3.14159f * 2.5f);  // the ridges
      if (value_noise(u * 0.5f, v * 0.5f, seed + 9) > 0.86f && n1 > 0.35f) c = lerp(c, V3(0.4f, 0.25f, 0.08f), 0.7f);
      if (t < -0.92f) c = V3(0.25f, 0.18f, 0.08f);
      if (t > 0.86f) c = V3(0.48f, 0.44f, 0.2f);
      break;
    case FruitSkin::Cucumber:
      if (std::sin(sn * 3.14159f * 3 + n2 * 3) > 0.55f) c = lerp(c, k.colour_b, 0.6f);
      if (n3 > 0.84f) c = lerp(c, V3(0.6f, 0.7f, 0.4f), 0.5f);
      break;
    case FruitSkin::Carrot:
      if (value_noise(u * 0.45f, 0.5f, seed + 4) > 0.78f && n2 > 0.35f) c *= 0.78f;
      if (t < -0.9f) c = V3(0.45f, 0.45f, 0.16f);
      break;
    case FruitSkin::Eggplant:
      if (t < -0.68f + 0.07f * std::sin(sn * 9)) {
        c = V3(0.27f, 0.38f, 0.16f) * (0.8f + 0.3f * n3);
        out.specular = 0.2f;
      }
      break;
    case FruitSkin::Corn: {
      const float ku = u / 5.5f, kv = std::asin(std::max(-1.0f, std::min(1.0f, sn))) / 3.14159f * 12;
      const float gu = fract(ku), gv = fract(kv + 0.5f * std::floor(ku));
      const float groove = std::min(std::min(gu, 1 - gu), std::min(gv, 1 - gv));
      const float cell = value_noise(std::floor(ku) * 7.1f, std::floor(kv) * 3.3f, seed + 5);
      c = lerp(k.colour_a, k.colour_b, cell) * (0.7f + 0.3f * smoothstep(0.0f, 0.2f, groove));
      out.specular = 0.6f + 0.4f * smoothstep(0.1f, 0.3f, groove);
      break;
    }
    case FruitSkin::Zucchini:
      if (n3 > 0.68f) c = lerp(c, k.colour_b, 0.5f);
      if (t > 0.95f) c = V3(0.4f, 0.42f, 0.2f);
      if (t < -0.96f) c *= 0.6f;
      break;
    case FruitSkin::SweetPotato:
      c *= 0.8f + 0.35f * n2;
      if (n3 > 0.9f) c *= 0.5f;
      out.specular = 0.3f;
      break;
    case FruitSkin::Chili:
      if (t < -0.88f) c = V3(0.2f, 0.45f, 0.1f);
      break;
  }
  out.albedo = c;
  return out;
}

// Per-kind height bumps (pixels) that make the skin catch the light.
float bump(const FruitBody& f, float u, float v) {
  switch (f.info().skin) {
    case FruitSkin::Citrus: return 0.5f * value_noise(u * 0.9f, v * 0.9f, f.skin_seed + 6);
    case FruitSkin::Cucumber: return 0.9f * value_noise(u * 0.45f, v * 0.45f, f.skin_seed + 7);
    case FruitSkin::SweetPotato: return 0.8f * value_noise(u * 0.2f, v * 0.2f, f.skin_seed + 8);
    default: return 0;
  }
}

}  // namespace

const std::vector<FruitKind>& fruit_kinds() {
  using C = FruitClass;
  using P = FruitProfile;
  using S = FruitSkin;
  static const std::vector<FruitKind> kinds = {
      {"apple",
       C::Round,
       P::Sphere,
       S::Apple,
       28,
       34,
       1.0,
       1.0,
       0,
       {0.72f, 0.08f, 0.07f},
       {0.88f, 0.66f, 0.22f},
       0.45f,
       30,
       0.9f},
      {"orange",
       C::Round,
       P::Sphere,
       S::Citrus,
       28,
       34,
       1.0,
       1.05,
       0,
       {0.96f, 0.5f, 0.06f},
       {0.9f, 0.4f, 0.03f},
       0.3f,
       18,
       1.0f},
      {"peach",
       C::Round,
       P::Sphere,
       S::Peach,
       26,
       32,
       1.0,
       1.08,
       0,
       {0.95f, 0.66f, 0.38f},
       {0.8f, 0.22f, 0.18f},
       0.15f,
       8,
       0.95f},
      {"tomato",
       C::Round,
       P::Sphere,
       S::Tomato,
       22,
       30,
       1.0,
       1.05,
       0,
       {0.86f, 0.11f, 0.05f},
       {0.92f, 0.26f, 0.08f},
       0.6f,
       45,
       0.85f},
      {"plum",
       C::Round,
       P::Sphere,
       S::Plum,
       17,
       22,
       1.05,
       1.15,
       0,
       {0.38f, 0.08f, 0.26f},
       {0.2f, 0.05f, 0.18f},
       0.35f,
       20,
       0.95f},
      {"kiwi",
       C::Round,
       P::Sphere,
       S::Kiwi,
       17,
       21,
       1.2,
       1.35,
       0,
       {0.47f, 0.34f, 0.18f},
       {0.37f, 0.26f, 0.13f},
       0.05f,
       5,
       0.9f},
      {"lemon",
       C::Round,
       P::Lemon,
       S::Citrus,
       20,
       25,
       1.3,
       1.45,
       0,
       {0.98f, 0.86f, 0.16f},
       {0.9f, 0.76f, 0.1f},
       0.3f,
       18,
       0.95f},
      {"lime",
       C::Round,
       P::Sphere,
       S::Citrus,
       17,
       21,
       1.05,
       1.15,
       0,
       {0.34f, 0.62f, 0.12f},
       {0.48f, 0.72f, 0.2f},
       0.3f,
       18,
       0.95f},
      {"mango",
       C::Round,
       P::Sphere,
       S::Mango,
       24,
       30,
       1.3,
       1.5,
       0.12,
       {0.42f, 0.6f, 0.15f},
       {0.95f, 0.52f, 0.14f},
       0.35f,
       22,
       0.8f},
      {"pear",
       C::Round,
       P::Pear,
       S::Pear,
       22,
       27,
       1.4,
       1.6,
       0.06,
       {0.74f, 0.78f, 0.26f},
       {0.86f, 0.7f, 0.3f},
       0.25f,
       15,
       0.95f},
      {"persimmon",
       C::Round,
       P::Sphere,
       S::Persimmon,
       26,
       32,
       1.0,
       1.0,
       0,
       {0.96f, 0.46f, 0.06f},
       {0.88f, 0.33f, 0.05f},
       0.55f,
       40,
       0.75f},
      {"pomegranate",
       C::Round,
       P::Sphere,
       S::Pomegranate,
       30,
       36,
       1.0,
       1.0,
       0,
       {0.7f, 0.1f, 0.12f},
       {0.82f, 0.45f, 0.3f},
       0.35f,
       25,
       0.95f},
      {"banana",
       C::Long,
       P::Banana,
       S::Banana,
       15,
       19,
       5.0,
       6.0,
       0.35,
       {0.96f, 0.83f, 0.2f},
       {0.86f, 0.76f, 0.26f},
       0.2f,
       12,
       0.8f},
      {"cucumber",
       C::Long,
       P::Capsule,
       S::Cucumber,
       16,
       20,
       5.0,
       6.5,
       0.1,
       {0.12f, 0.3f, 0.08f},
       {0.32f, 0.47f, 0.16f},
       0.4f,
       25,
       0.95f},
      {"carrot",
       C::Long,
       P::Taper,
       S::Carrot,
       15,
       19,
       4.0,
       5.0,
       0.08,
       {0.96f, 0.43f, 0.06f},
       {0.88f, 0.34f, 0.05f},
       0.2f,
       12,
       0.95f},
      {"eggplant",
       C::Long,
       P::Eggplant,
       S::Eggplant,
       22,
       28,
       3.0,
       3.6,
       0.15,
       {0.26f, 0.08f, 0.25f},
       {0.15f, 0.05f, 0.15f},
       0.8f,
       60,
       0.9f},
      {"corn",
       C::Long,
       P::Corn,
       S::Corn,
       20,
       25,
       3.6,
       4.4,
       0.04,
       {0.97f, 0.82f, 0.28f},
       {0.9f, 0.68f, 0.14f},
       0.35f,
       20,
       0.95f},
      {"zucchini",
       C::Long,
       P::Capsule,
       S::Zucchini,
       17,
       21,
       4.5,
       5.5,
       0.06,
       {0.2f, 0.38f, 0.1f},
       {0.45f, 0.6f, 0.25f},
       0.35f,
       22,
       0.95f},
      {"sweet potato",
       C::Long,
       P::Tuber,
       S::SweetPotato,
       20,
       26,
       2.2,
       2.8,
       0.15,
       {0.62f, 0.26f, 0.25f},
       {0.48f, 0.2f, 0.22f},
       0.1f,
       8,
       0.85f},
      {"chili",
       C::Long,
       P::Taper,
       S::Chili,
       8,
       11,
       4.5,
       6.0,
       0.3,
       {0.86f, 0.07f, 0.05f},
       {0.7f, 0.05f, 0.05f},
       0.9f,
       70,
       0.95f},
  };
  return kinds;
}

double FruitBody::radius_at(double t) const {
  if (t < -1 || t > 1) return 0;
  return radius * profile(info().profile, t);
}

Point2 FruitBody::spine_point(double t) const {
  const double u = t * half_length, v = bend * t * t;
  const double c = std::cos(theta), s = std::sin(theta);
  return {origin.x + u * c - v * s, origin.y + u * s + v * c};
}

double FruitBody::tangent_at(double t) const { return theta + std::atan2(2 * bend * t, half_length); }

cv::Rect FruitBody::bounds() const {
  double x0 = origin.x, x1 = origin.x, y0 = origin.y, y1 = origin.y;
  for (int i = 0; i <= 40; ++i) {
    const Point2 p = spine_point(-1 + i / 20.0);
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const double pad = radius * 1.1 + 3;
  const int l = static_cast<int>(std::floor(x0 - pad)), t = static_cast<int>(std::floor(y0 - pad));
  return {l, t, static_cast<int>(std::ceil(x1 + pad)) - l, static_cast<int>(std::ceil(y1 + pad)) - t};
}

FruitBody make_fruit(int kind, Point2 origin, double theta, double scale, SynthRng& rng) {
  FruitBody f;
  f.kind = kind;
  const FruitKind& k = f.info();
  f.origin = origin;
  f.theta = theta;
  f.radius = scale * rng.uniform(k.radius_min, k.radius_max);
  f.half_length = f.radius * rng.uniform(k.aspect_min, k.aspect_max);
  f.bend = f.half_length * k.bend_max * rng.uniform(-1, 1);
  f.tint = static_cast<float>(rng.uniform(-1, 1));
  f.skin_seed = static_cast<uint32_t>(rng.next() >> 32);
  return f;
}

Layer render_fruit(const FruitBody& f, const Light& light, float base_height) {
  Layer layer = blank_layer(f.bounds());
  const int W = layer.roi.width, H = layer.roi.height;
  const FruitKind& k = f.info();
  // First pass: coverage, height and the body coordinates of each pixel.
  cv::Mat tmap(H, W, CV_32F), smap(H, W, CV_32F), bare(H, W, CV_32F, cv::Scalar(0));
  const double c = std::cos(f.theta), s = std::sin(f.theta);
  for (int y = 0; y < H; ++y) {
    float* a = layer.alpha.ptr<float>(y);
    float* h = bare.ptr<float>(y);
    float* tt = tmap.ptr<float>(y);
    float* ss = smap.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const double dx = layer.roi.x + x + 0.5 - f.origin.x, dy = layer.roi.y + y + 0.5 - f.origin.y;
      const double u = dx * c + dy * s, v = -dx * s + dy * c;
      const double t = u / f.half_length;
      tt[x] = static_cast<float>(t);
      if (std::fabs(t) > 1) continue;
      const double slope = 2 * f.bend * t / f.half_length;
      const double across = (v - f.bend * t * t) / std::sqrt(1 + slope * slope);
      const double r = f.radius_at(t);
      const double edge = r - std::fabs(across);
      if (edge <= -0.5) continue;
      a[x] = clamp01(static_cast<float>(edge + 0.5));
      ss[x] = r > 0 ? static_cast<float>(across / r) : 0.0f;
      h[x] = static_cast<float>(std::sqrt(std::max(0.0, r * r - across * across)) * k.flatten) +
             (edge > 0 ? bump(f, static_cast<float>(u), static_cast<float>(v)) : 0.0f);
    }
  }
  // Second pass: normals from the height field, then skin colour, diffuse and specular light.
  const float lx = static_cast<float>(light.x), ly = static_cast<float>(light.y), lz = static_cast<float>(light.z);
  const V3 half = cv::normalize(V3(lx, ly, lz + 1));
  for (int y = 0; y < H; ++y) {
    const float* a = layer.alpha.ptr<float>(y);
    const float* h = bare.ptr<float>(y);
    const float* up = bare.ptr<float>(std::max(0, y - 1));
    const float* down = bare.ptr<float>(std::min(H - 1, y + 1));
    V3* col = layer.colour.ptr<V3>(y);
    float* top = layer.height.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      if (a[x] <= 0) continue;
      const float gx = 0.5f * (h[std::min(W - 1, x + 1)] - h[std::max(0, x - 1)]);
      const float gy = 0.5f * (down[x] - up[x]);
      const V3 n = cv::normalize(V3(-gx, -gy, 1));
      const double px = layer.roi.x + x + 0.5 - f.origin.x, py = layer.roi.y + y + 0.5 - f.origin.y;
      const float u = static_cast<float>(px * c + py * s), v = static_cast<float>(-px * s + py * c);
      const SkinSample sk = skin(f, tmap.at<float>(y, x), smap.at<float>(y, x), u, v);
      const float diffuse = std::max(0.0f, n.dot(V3(lx, ly, lz)));
      const float shade = light.ambient + (1 - light.ambient) * diffuse;
      const float spec = k.specular * sk.specular * std::pow(std::max(0.0f, n.dot(half)), k.shininess);
      col[x] = sk.albedo * shade + V3(spec, spec, spec);
      top[x] = base_height + h[x];
    }
  }
  return layer;
}

}  // namespace ragrasp
