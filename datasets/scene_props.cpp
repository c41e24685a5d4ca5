#include "datasets/scene_props.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace ragrasp {

namespace {

using V3 = cv::Vec3f;

float clamp01(float x) { return std::min(1.0f, std::max(0.0f, x)); }

V3 jitter(V3 c, SynthRng& rng, double amount) {
  for (int i = 0; i < 3; ++i) c[i] = clamp01(c[i] * static_cast<float>(1 + rng.uniform(-amount, amount)));
  return c;
}

// ---- Backdrops ----

// Fills the floor seen around the table: tiles with grout, or plain concrete.
void paint_floor(cv::Mat& colour, SynthRng& rng) {
  const V3 base = jitter(rng.chance(0.5) ? V3(0.55f, 0.53f, 0.5f) : V3(0.42f, 0.42f, 0.44f), rng, 0.15);
  thread_local cv::Mat blotch;
  smooth_noise(colour.size(), 90, rng, blotch);
  const bool tiles = rng.chance(0.6);
  const int tile = rng.integer(90, 140), ox = rng.integer(0, tile - 1), oy = rng.integer(0, tile - 1);
  for (int y = 0; y < colour.rows; ++y) {
    V3* c = colour.ptr<V3>(y);
    const float* b = blotch.ptr<float>(y);
    const bool grout_row = tiles && (y + oy) % tile < 3;
    for (int x = 0; x < colour.cols; ++x) {
      float k = 0.88f + 0.24f * b[x];
      if (tiles && (grout_row || (x + ox) % tile < 3)) k *= 0.7f;
      c[x] = base * k;
    }
  }
}

// The round white table of NBMOD over the floor; height is -table_height off the table.
void paint_table(Backdrop& bd, SynthRng& rng, bool mild) {
  const cv::Size size = bd.colour.size();
  paint_floor(bd.colour, rng);
  const double cx = size.width / 2.0 + rng.uniform(-70, 70), cy = size.height / 2.0 + rng.uniform(-60, 60);
  const double radius = rng.uniform(320, 460);
  const float white = static_cast<float>(rng.uniform(0.8, 0.92));
  V3 tint = rng.chance(mild ? 0.2 : 0.1) ? V3(0.82f, 0.9f, 0.97f) : V3(1.0f, 1.0f, 1.0f);
  tint = jitter(tint, rng, 0.03) * white;
  thread_local cv::Mat broad, fine;
  smooth_noise(size, 160, rng, broad);
  smooth_noise(size, 5, rng, fine);
  const float broad_amp = mild ? 0.05f : 0.08f;
  // A seam where two sheets of paper meet, as on some of NBMOD's tables.
  const bool seam = rng.chance(0.35);
  const double sa = rng.uniform(0, kPi), sd = rng.uniform(-150, 150);
  const double sc = std::cos(sa), ss = std::sin(sa);
  const float table_height = -static_cast<float>(rng.uniform(330, 420));
  const double outer2 = (radius + 0.5) * (radius + 0.5), rim2 = (radius - 3.5) * (radius - 3.5), r2 = radius * radius;
  for (int y = 0; y < size.height; ++y) {
    V3* c = bd.colour.ptr<V3>(y);
    float* h = bd.height.ptr<float>(y);
    const float* b = broad.ptr<float>(y);
    const float* f = fine.ptr<float>(y);
    const double dy2 = (y - cy) * (y - cy);
    for (int x = 0; x < size.width; ++x) {
      const double d2 = (x - cx) * (x - cx) + dy2;
      if (d2 >= outer2) {
        h[x] = table_height;
        continue;
      }
      // Exact distances only near the rim, where the edge is antialiased.
      const float inside = d2 > rim2 ? clamp01(static_cast<float>(radius - std::sqrt(d2) + 0.5)) : 1.0f;
      const float e2 = static_cast<float>(d2 / r2);
      float k = (1 - 0.07f * e2 * e2) * (1 + broad_amp * (b[x] - 0.5f)) * (1 + 0.025f * (f[x] - 0.5f));
      if (d2 > rim2) k *= 0.8f;  // the rim
      if (seam && std::fabs((x - cx) * sc + (y - cy) * ss - sd) < 1.2) k *= 0.93f;
      c[x] = c[x] * (1 - inside) + tint * (k * inside);
      h[x] = inside >= 0.5f ? 0 : table_height;
    }
  }
}

void paint_papers(cv::Mat& colour, SynthRng& rng) {
  static const V3 palette[] = {{0.07f, 0.07f, 0.08f}, {0.2f, 0.7f, 0.86f},  {0.95f, 0.58f, 0.38f},
                               {0.44f, 0.52f, 0.5f},  {0.85f, 0.3f, 0.35f}, {0.3f, 0.35f, 0.6f}};
  const int n = rng.integer(1, 3);
  for (int i = 0; i < n; ++i) {
    const V3 c = jitter(palette[rng.integer(0, 5)], rng, 0.1);
    const cv::Scalar s(c[0], c[1], c[2]);
    const cv::Point centre(rng.integer(40, colour.cols - 40), rng.integer(40, colour.rows - 40));
    if (rng.chance(0.65)) {
      cv::circle(colour, centre, rng.integer(55, 130), s, cv::FILLED);
    } else {
      const cv::RotatedRect r(
          centre, cv::Size2f(static_cast<float>(rng.uniform(120, 220)), static_cast<float>(rng.uniform(90, 160))),
          static_cast<float>(rng.uniform(0, 180)));
      cv::Point2f p[4];
      r.points(p);
      std::vector<cv::Point> poly(p, p + 4);
      cv::fillConvexPoly(colour, poly, s);
    }
  }
}

void paint_foam(cv::Mat& colour, SynthRng& rng) {
  static const V3 palette[] = {{0.84f, 0.5f, 0.55f}, {0.42f, 0.58f, 0.78f}, {0.5f, 0.7f, 0.45f}, {0.88f, 0.78f, 0.45f}};
  const int main = rng.integer(0, 3);
  const V3 a = jitter(palette[main], rng, 0.08), b = jitter(palette[(main + rng.integer(1, 3)) % 4], rng, 0.08);
  const double tile = rng.uniform(220, 320), ox = rng.uniform(0, tile), oy = rng.uniform(0, tile);
  const double period = rng.uniform(7, 10);
  thread_local cv::Mat broad;
  smooth_noise(colour.size(), 120, rng, broad);
  // Per-row and per-column terms, so that the loop needs no trigonometry: the embossed diamonds are
  // sin((x + y) k) sin((x - y) k) = (cos(2 y k) - cos(2 x k)) / 2, and the tile borders wiggle in teeth.
  const double k = 2 * kPi / period;
  std::vector<double> emb_x(static_cast<size_t>(colour.cols)), wig_x(emb_x.size());
  for (int x = 0; x < colour.cols; ++x) {
    emb_x[static_cast<size_t>(x)] = std::cos(2 * x * k);
    wig_x[static_cast<size_t>(x)] = 10 * std::sin((x + ox) * 2 * kPi / 40);
  }
  for (int y = 0; y < colour.rows; ++y) {
    V3* c = colour.ptr<V3>(y);
    const float* n = broad.ptr<float>(y);
    const double emb_y = std::cos(2 * y * k), wig_y = 10 * std::sin((y + oy) * 2 * kPi / 40);
    for (int x = 0; x < colour.cols; ++x) {
      const size_t i = static_cast<size_t>(x);
      const int tx = static_cast<int>(std::floor((x + ox + wig_y) / tile)),
                ty = static_cast<int>(std::floor((y + oy + wig_x[i]) / tile));
      const V3 base = ((tx + ty) & 1) ? b : a;
      const double emb = 0.5 * (emb_y - emb_x[i]);
      c[x] = base * (0.92f + 0.06f * static_cast<float>(emb) + 0.1f * (n[x] - 0.5f));
    }
  }
}

void paint_wood(cv::Mat& colour, SynthRng& rng) {
  const V3 base = jitter(V3(0.62f, 0.45f, 0.29f), rng, 0.15);
  const bool vertical = rng.chance(0.5);
  const cv::Size size = colour.size();
  // Grain: fine streaks stretched along the planks, bent a little by a broad warp.
  thread_local cv::Mat streaks, warp, blotch;
  if (vertical)
    smooth_noise(size, 2.5, 90, rng, streaks);
  else
    smooth_noise(size, 90, 2.5, rng, streaks);
  smooth_noise(size, 80, rng, warp);
  smooth_noise(size, 40, rng, blotch);
  const double plank = rng.uniform(110, 170), freq = rng.uniform(0.3, 0.5), offset = rng.uniform(0, plank);
  std::vector<float> plank_tint(static_cast<size_t>(std::max(size.width, size.height) / plank) + 3);
  for (float& t : plank_tint) t = static_cast<float>(rng.uniform(0.88, 1.1));
  for (int y = 0; y < size.height; ++y) {
    V3* c = colour.ptr<V3>(y);
    const float* s = streaks.ptr<float>(y);
    const float* w = warp.ptr<float>(y);
    const float* b = blotch.ptr<float>(y);
    for (int x = 0; x < size.width; ++x) {
      const double across = (vertical ? x : y) + offset;
      const double grain = std::sin((across + 14 * w[x]) * freq);
      float k = plank_tint[static_cast<size_t>(across / plank)] *
                (0.9f + 0.04f * static_cast<float>(grain) + 0.22f * (s[x] - 0.5f) + 0.08f * (b[x] - 0.5f));
      if (std::fmod(across, plank) < 2) k *= 0.55f;
      c[x] = base * k;
    }
  }
}

// ---- Props ----

// A square canvas centred on the prop, drawn axis-aligned in 8 bits (OpenCV antialiases only 8-bit
// images), then turned into place.
struct PropCanvas {
  int side = 0;
  cv::Mat colour, mask;
  cv::Point2d offset;  // where shapes are drawn relative to the canvas centre (the sweep of the sides)

  explicit PropCanvas(int s) : side(s), colour(s, s, CV_8UC3, cv::Scalar::all(0)), mask(s, s, CV_8U, cv::Scalar(0)) {}

  static constexpr int kShift = 4;
  cv::Point at(double x, double y) const {
    return {static_cast<int>(std::lround((side / 2.0 + offset.x + x) * (1 << kShift))),
            static_cast<int>(std::lround((side / 2.0 + offset.y + y) * (1 << kShift)))};
  }
  int len(double r) const { return static_cast<int>(std::lround(r * (1 << kShift))); }
  static cv::Scalar s(const V3& c) { return cv::Scalar(c[0] * 255, c[1] * 255, c[2] * 255); }

  void poly(const std::vector<cv::Point>& pts, const V3& c, bool solid = true) {
    cv::fillPoly(colour, std::vector<std::vector<cv::Point>>{pts}, s(c), cv::LINE_AA, kShift);
    if (solid) cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_AA, kShift);
  }
  // A rectangle centred at (x, y) with corners rounded by r.
  void rect(double x, double y, double w, double h, double r, const V3& c, bool solid = true) {
    r = std::min({r, w / 2, h / 2});
    std::vector<cv::Point> pts;
    const double cxs[4] = {x + w / 2 - r, x - w / 2 + r, x - w / 2 + r, x + w / 2 - r};
    const double cys[4] = {y - h / 2 + r, y - h / 2 + r, y + h / 2 - r, y + h / 2 - r};
    for (int corner = 0; corner < 4; ++corner)
      for (int i = 0; i <= 4; ++i) {
        const double a = -kPi / 2 * corner - kPi / 8 * i;
        pts.push_back(at(cxs[corner] + r * std::cos(a), cys[corner] - r * std::sin(a)));
      }
    poly(pts, c, solid);
  }
  void circle(double x, double y, double r, const V3& c, bool solid = true) {
    cv::circle(colour, at(x, y), len(r), s(c), cv::FILLED, cv::LINE_AA, kShift);
    if (solid) cv::circle(mask, at(x, y), len(r), cv::Scalar(255), cv::FILLED, cv::LINE_AA, kShift);
  }
  void line(double x0, double y0, double x1, double y1, double thick, const V3& c, bool solid = true) {
    const int t = std::max(1, static_cast<int>(std::lround(thick)));
    cv::line(colour, at(x0, y0), at(x1, y1), s(c), t, cv::LINE_AA, kShift);
    if (solid) cv::line(mask, at(x0, y0), at(x1, y1), cv::Scalar(255), t, cv::LINE_AA, kShift);
  }
  void text(const std::string& str, double x, double y, double scale, const V3& c) {
    const cv::Point p = at(x, y);
    cv::putText(colour, str, cv::Point(p.x >> kShift, p.y >> kShift), cv::FONT_HERSHEY_SIMPLEX, scale, s(c), 1,
                cv::LINE_AA);
  }
};

std::string random_word(SynthRng& rng, int n) {
  std::string w;
  for (int i = 0; i < n; ++i) w += static_cast<char>('A' + rng.integer(0, 25));
  return w;
}

V3 random_cover(SynthRng& rng) {
  static const V3 palette[] = {{0.15f, 0.35f, 0.65f}, {0.85f, 0.85f, 0.82f}, {0.6f, 0.12f, 0.12f},
                               {0.1f, 0.1f, 0.12f},   {0.25f, 0.55f, 0.45f}, {0.9f, 0.75f, 0.2f},
                               {0.35f, 0.25f, 0.45f}, {0.75f, 0.4f, 0.2f}};
  return jitter(palette[rng.integer(0, 7)], rng, 0.1);
}

// The outer shape of a prop (drawn swept for its sides) and its top with details.
void draw_prop(PropCanvas& pc, const Prop& p, bool top, SynthRng& rng, const V3& side) {
  const double L = p.length, W = p.width;
  auto fill = [&](const V3& c) { return top ? c : side; };
  switch (p.kind) {
    case PropKind::Book: {
      const V3 cover = random_cover(rng);
      pc.rect(0, 0, L, W, 2, fill(cover));
      if (!top) return;
      pc.rect(-L / 2 + L * 0.04, 0, L * 0.08, W, 1, cover * 0.7f);  // spine
      const V3 ink = cover[0] + cover[1] + cover[2] > 1.5f ? V3(0.1f, 0.1f, 0.15f) : V3(0.95f, 0.95f, 0.92f);
      pc.rect(L * 0.05, -W * 0.25, L * 0.6, W * 0.22, 1, random_cover(rng));
      for (int i = 0; i < 4; ++i)
        pc.text(random_word(rng, rng.integer(4, 9)), -L * 0.3, -W * 0.02 + i * W * 0.12, 0.3 + 0.1 * (i == 0), ink);
      pc.circle(L * 0.25, W * 0.28, W * 0.12, random_cover(rng));
      return;
    }
    case PropKind::Box: {
      const V3 card = jitter(V3(0.62f, 0.46f, 0.3f), rng, 0.12);
      pc.rect(0, 0, L, W, 1.5, fill(card));
      if (!top) return;
      pc.line(-L / 2, 0, L / 2, 0, W * 0.12, V3(0.72f, 0.62f, 0.45f));  // packing tape
      pc.line(-L / 2, -W / 2 + 1, L / 2, -W / 2 + 1, 1.5, card * 0.75f);
      if (rng.chance(0.7)) {
        pc.rect(L * 0.22, W * 0.25, L * 0.28, W * 0.25, 1, V3(0.93f, 0.93f, 0.9f));
        pc.line(L * 0.12, W * 0.22, L * 0.32, W * 0.22, 1, V3(0.2f, 0.2f, 0.2f));
        pc.line(L * 0.12, W * 0.29, L * 0.28, W * 0.29, 1, V3(0.2f, 0.2f, 0.2f));
      }
      return;
    }
    case PropKind::Tape: {
      const double R = L / 2;
      const V3 tape = jitter(rng.chance(0.6) ? V3(0.82f, 0.78f, 0.62f) : V3(0.75f, 0.78f, 0.8f), rng, 0.08);
      pc.circle(0, 0, R, fill(tape));
      if (top) {
        pc.circle(0, 0, R * 0.82, tape * 0.9f);
        pc.circle(-R * 0.2, -R * 0.2, R * 0.5, tape * 1.08f);
        pc.circle(0, 0, R * 0.62, V3(0.68f, 0.55f, 0.4f));
      }
      // The hole: clear both colour and coverage, so the table shows through.
      cv::circle(pc.colour, pc.at(0, 0), pc.len(R * 0.55), cv::Scalar::all(0), cv::FILLED, cv::LINE_AA,
                 PropCanvas::kShift);
      cv::circle(pc.mask, pc.at(0, 0), pc.len(R * 0.55), cv::Scalar(0), cv::FILLED, cv::LINE_AA, PropCanvas::kShift);
      return;
    }
    case PropKind::Remote: {
      const V3 body = jitter(rng.chance(0.5) ? V3(0.9f, 0.9f, 0.88f) : V3(0.15f, 0.15f, 0.17f), rng, 0.05);
      pc.rect(0, 0, L, W, W * 0.35, fill(body));
      if (!top) return;
      const V3 key = body[0] > 0.5f ? V3(0.55f, 0.58f, 0.62f) : V3(0.45f, 0.45f, 0.48f);
      pc.circle(-L * 0.4, 0, W * 0.12, V3(0.8f, 0.15f, 0.1f));
      for (int r = 0; r < 6; ++r)
        for (int c = -1; c <= 1; ++c) pc.circle(-L * 0.25 + r * L * 0.1, c * W * 0.27, W * 0.09, key);
      return;
    }
    case PropKind::Calculator: {
      const V3 body = jitter(V3(0.2f, 0.21f, 0.23f), rng, 0.2);
      pc.rect(0, 0, L, W, 5, fill(body));
      if (!top) return;
      pc.rect(-L * 0.3, 0, L * 0.22, W * 0.8, 2, V3(0.62f, 0.66f, 0.6f));
      for (int r = 0; r < 5; ++r)
        for (int c = 0; c < 4; ++c)
          pc.rect(-L * 0.08 + r * L * 0.12, -W * 0.33 + c * W * 0.22, L * 0.08, W * 0.15, 2,
                  (r == 4 && c == 3) ? V3(0.9f, 0.5f, 0.15f) : V3(0.5f, 0.52f, 0.55f));
      return;
    }
    case PropKind::Pliers: {
      const V3 grip = rng.chance(0.6) ? V3(0.8f, 0.12f, 0.1f) : V3(0.12f, 0.25f, 0.7f), metal(0.55f, 0.56f, 0.58f);
      const double spread = W * 0.35;
      pc.line(-L / 2, -spread, L * 0.05, -W * 0.06, W * 0.25, fill(grip));
      pc.line(-L / 2, spread, L * 0.05, W * 0.06, W * 0.25, fill(grip * 0.85f));
      pc.line(L * 0.05, -W * 0.08, L / 2, -W * 0.02, W * 0.16, fill(metal));
      pc.line(L * 0.05, W * 0.08, L / 2, W * 0.02, W * 0.16, fill(metal * 0.85f));
      pc.circle(L * 0.08, 0, W * 0.14, fill(metal * 1.15f));
      return;
    }
    case PropKind::Wrench: {
      const V3 metal = jitter(V3(0.62f, 0.63f, 0.66f), rng, 0.08);
      pc.line(-L * 0.38, 0, L * 0.38, 0, W * 0.45, fill(metal));
      pc.circle(L * 0.4, 0, W * 0.55, fill(metal));
      pc.circle(-L * 0.4, 0, W * 0.5, fill(metal));
      if (top) {
        pc.line(-L * 0.2, 0, L * 0.2, 0, W * 0.2, metal * 1.15f);
        pc.circle(-L * 0.4, 0, W * 0.28, V3(0, 0, 0), false);
      }
      // The open jaw: a notch through the head.
      cv::rectangle(pc.colour, pc.at(L * 0.42, -W * 0.2), pc.at(L * 0.5 + W, W * 0.2), cv::Scalar::all(0), cv::FILLED,
                    cv::LINE_AA, PropCanvas::kShift);
      cv::rectangle(pc.mask, pc.at(L * 0.42, -W * 0.2), pc.at(L * 0.5 + W, W * 0.2), cv::Scalar(0), cv::FILLED,
                    cv::LINE_AA, PropCanvas::kShift);
      if (top)
        cv::circle(pc.mask, pc.at(-L * 0.4, 0), pc.len(W * 0.28), cv::Scalar(0), cv::FILLED, cv::LINE_AA,
                   PropCanvas::kShift);
      return;
    }
    case PropKind::Can: {
      const V3 label = random_cover(rng);
      pc.rect(0, 0, L, W, 4, fill(V3(0.7f, 0.72f, 0.75f)));
      if (!top) return;
      // A lying cylinder: the label band, with brightness rising to a highlight across the width.
      for (int i = 0; i < 9; ++i) {
        const double y = -W / 2 + W * (i + 0.5) / 9;
        const float k = 0.6f + 0.5f * static_cast<float>(std::cos((i - 3.0) / 9 * kPi));
        pc.line(-L * 0.36, y, L * 0.36, y, W / 9 + 1, label * k);
      }
      pc.text(random_word(rng, 4), -L * 0.2, W * 0.1, 0.45, V3(0.95f, 0.95f, 0.95f));
      return;
    }
    case PropKind::Marker: {
      const V3 body = rng.chance(0.5) ? V3(0.92f, 0.92f, 0.9f) : V3(0.12f, 0.12f, 0.12f);
      pc.rect(0, 0, L, W, W / 2, fill(body));
      if (top) pc.rect(L * 0.33, 0, L * 0.34, W, W / 2, random_cover(rng));
      return;
    }
    case PropKind::Multimeter: {
      const V3 frame = jitter(rng.chance(0.6) ? V3(0.92f, 0.5f, 0.12f) : V3(0.9f, 0.78f, 0.15f), rng, 0.08);
      pc.rect(0, 0, L, W, 8, fill(frame));
      if (!top) return;
      pc.rect(0, 0, L * 0.88, W * 0.82, 5, V3(0.15f, 0.15f, 0.16f));
      pc.rect(-L * 0.25, 0, L * 0.25, W * 0.6, 2, V3(0.55f, 0.6f, 0.55f));
      pc.circle(L * 0.12, 0, W * 0.22, V3(0.3f, 0.3f, 0.32f));
      pc.line(L * 0.12, 0, L * 0.12 + W * 0.2, -W * 0.05, 2, V3(0.8f, 0.8f, 0.8f));
      for (int i = 0; i < 3; ++i)
        pc.circle(L * 0.36, (i - 1) * W * 0.25, W * 0.06, i == 0 ? V3(0.8f, 0.1f, 0.1f) : V3(0.05f, 0.05f, 0.05f));
      return;
    }
  }
}

}  // namespace

void render_backdrop(BackdropStyle style, cv::Size size, SynthRng& rng, Backdrop& out) {
  out.colour.create(size, CV_32FC3);
  out.height.create(size, CV_32F);
  out.colour.setTo(cv::Scalar::all(0));
  out.height.setTo(cv::Scalar(0));
  switch (style) {
    case BackdropStyle::PlainTable: paint_table(out, rng, true); break;
    case BackdropStyle::PaperTable:
      paint_table(out, rng, false);
      paint_papers(out.colour, rng);
      break;
    case BackdropStyle::FoamMat: paint_foam(out.colour, rng); break;
    case BackdropStyle::WoodTable: paint_wood(out.colour, rng); break;
  }
}

bool prop_blocks(PropKind kind) { return kind != PropKind::Book; }

double Prop::reach() const { return 0.5 * std::hypot(length, width) + 2; }

Prop make_prop(PropKind kind, Point2 centre, double theta, double scale, SynthRng& rng) {
  // Length, width (pixels at scale 1) and height (pixels) ranges.
  struct Size {
    double l0, l1, w0, w1, h0, h1;
  };
  static const Size sizes[kPropKinds] = {
      {150, 220, 105, 150, 8, 16},  // book
      {100, 170, 70, 120, 25, 60},  // box
      {70, 100, 0, 0, 15, 25},      // tape (width = length)
      {110, 150, 34, 44, 8, 12},    // remote
      {120, 160, 78, 98, 8, 12},    // calculator
      {120, 160, 30, 44, 6, 10},    // pliers
      {120, 170, 22, 32, 4, 6},     // wrench
      {100, 130, 52, 64, 28, 34},   // can
      {70, 100, 13, 17, 6, 8},      // marker
      {140, 170, 80, 95, 15, 25},   // multimeter
  };
  const Size& s = sizes[static_cast<int>(kind)];
  Prop p;
  p.kind = kind;
  p.centre = centre;
  p.theta = theta;
  p.length = scale * rng.uniform(s.l0, s.l1);
  p.width = kind == PropKind::Tape ? p.length : scale * rng.uniform(s.w0, s.w1);
  p.height = static_cast<float>(scale * rng.uniform(s.h0, s.h1));
  p.seed = rng.next();
  return p;
}

Layer render_prop(const Prop& p, Point2 view) {
  // A point at height h seen from a camera d pixels above the table shifts outwards by r h / (d - h):
  // the top face moves away from the view point and the sides facing it come into sight. In table
  // pixels the camera height is the focal length (about 390 for a D455 at 640x480).
  constexpr double kCameraHeight = 390;
  const double k = p.height / (kCameraHeight - p.height);
  const Point2 shift{-view.x * k, -view.y * k};
  const int side = static_cast<int>(std::ceil(2 * p.reach() + 2 * std::hypot(shift.x, shift.y) + 6));
  PropCanvas pc(side);
  const double c = std::cos(p.theta), s = std::sin(p.theta);
  const cv::Point2d local_shift(shift.x * c + shift.y * s, -shift.x * s + shift.y * c);
  const int sweeps = static_cast<int>(std::ceil(std::hypot(local_shift.x, local_shift.y)));
  // The sides: the outline swept from the base to the top, in a darker shade of the top's mean colour
  // (books show their white pages).
  V3 side_colour(0.92f, 0.9f, 0.85f);
  if (p.kind != PropKind::Book) {
    PropCanvas flat(side);
    SynthRng r(p.seed);
    draw_prop(flat, p, true, r, V3(0, 0, 0));
    const cv::Scalar mean = cv::mean(flat.colour, flat.mask);
    side_colour =
        V3(static_cast<float>(mean[0]), static_cast<float>(mean[1]), static_cast<float>(mean[2])) * (0.6f / 255);
  }
  for (int i = 0; i < sweeps; ++i) {
    const double f = static_cast<double>(i) / std::max(1, sweeps);
    pc.offset = local_shift * f;
    SynthRng r(p.seed);
    draw_prop(pc, p, false, r, side_colour);
  }
  pc.offset = local_shift;
  SynthRng r(p.seed);
  draw_prop(pc, p, true, r, side_colour);

  // Turn the canvas into place: image = R (canvas - centre) + prop centre.
  const int x0 = static_cast<int>(std::floor(p.centre.x - side / 2.0)),
            y0 = static_cast<int>(std::floor(p.centre.y - side / 2.0));
  const double tx = p.centre.x - x0, ty = p.centre.y - y0, h = side / 2.0;
  const cv::Matx23d m(c, -s, tx - (c * h - s * h), s, c, ty - (s * h + c * h));
  cv::Mat colour8, mask8;
  cv::warpAffine(pc.colour, colour8, m, pc.colour.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::warpAffine(pc.mask, mask8, m, pc.mask.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  // Keep only the rectangle the prop covers: the square canvas is mostly empty once turned.
  const cv::Rect used = cv::boundingRect(mask8) | cv::Rect(side / 2, side / 2, 1, 1);
  Layer layer;
  layer.roi = used + cv::Point(x0, y0);
  mask8(used).convertTo(layer.alpha, CV_32F, 1.0 / 255);
  colour8(used).convertTo(layer.colour, CV_32FC3, 1.0 / 255);
  // Colours were drawn over black: un-premultiply where the coverage is partial.
  for (int y = 0; y < used.height; ++y) {
    V3* col = layer.colour.ptr<V3>(y);
    const float* a = layer.alpha.ptr<float>(y);
    for (int x = 0; x < used.width; ++x)
      if (a[x] > 0.02f && a[x] < 1) col[x] = col[x] * (1 / a[x]);
  }
  layer.height = cv::Mat(used.size(), CV_32F, cv::Scalar(p.height));
  return layer;
}

}  // namespace ragrasp
