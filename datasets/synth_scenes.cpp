#include "datasets/synth_scenes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <fmt/format.h>
#include <omp.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/label_io.h"
#include "datasets/scene_props.h"
#include "ragrasp/core/files.h"

namespace ragrasp {

namespace {

using V3 = cv::Vec3f;

// How far the labelled opening reaches past the fruit on average, and the finger width (raw pixels):
// chosen so that the label means match NBMOD's (85.72 x 19.15 at 416, i.e. 131.9 x 29.5 raw).
constexpr double kMargin = 84.0;
constexpr double kFingerMin = 26.0, kFingerMax = 33.0;
constexpr int kMinGrasps = 2;
// Depth camera: focal length in pixels (RealSense D455 at 640x480).
constexpr double kFocal = 390.0;

// The camera of every scene: its optical axis through the middle of the image, depth in millimetres.
Camera synth_camera() {
  Camera camera;
  camera.fx = camera.fy = kFocal;
  camera.cx = kSynthWidth / 2.0, camera.cy = kSynthHeight / 2.0;
  camera.depth_scale = 0.001;
  return camera;
}

// One annotator pass: every grasp of the image shares its margin and finger width, up to hand jitter.
struct GraspStyle {
  double margin = 0, finger = 0;
};

// How far the fruit reaches from p in the direction phi, from its own coverage.
double reach_along(const Layer& layer, Point2 p, double phi) {
  const double dx = std::cos(phi), dy = std::sin(phi);
  double d = 0;
  for (;; d += 0.5) {
    const int ix = static_cast<int>(std::floor(p.x + d * dx)) - layer.roi.x;
    const int iy = static_cast<int>(std::floor(p.y + d * dy)) - layer.roi.y;
    if (ix < 0 || iy < 0 || ix >= layer.roi.width || iy >= layer.roi.height) break;
    if (layer.alpha.at<float>(iy, ix) < 0.5f) break;
  }
  return d;
}

// The length of the fruit's chord through p at angle phi.
double chord(const Layer& layer, Point2 p, double phi) {
  return reach_along(layer, p, phi) + reach_along(layer, p, phi + kPi);
}

// NBMOD's rules: a round fruit gets a star of grasps through its centre; a long one parallel grasps
// across the body, perpendicular to the spine, wherever the body is thick enough to hold.
std::vector<Grasp> candidate_grasps(const FruitBody& f, const Layer& layer, const GraspStyle& style, SynthRng& rng) {
  std::vector<Grasp> out;
  auto add = [&](Point2 c, double phi) {
    Grasp g{c.x, c.y, chord(layer, c, phi) + style.margin + rng.normal(0, 3), style.finger + rng.normal(0, 0.8), phi};
    out.push_back(canonical(g));
  };
  if (f.info().cls == FruitClass::Round) {
    const int n = rng.integer(6, 12);
    const double start = rng.uniform(0, kPi / n);
    for (int i = 0; i < n; ++i)
      add({f.origin.x + rng.normal(0, 0.6), f.origin.y + rng.normal(0, 0.6)}, start + i * kPi / n);
    return out;
  }
  double t0 = 1, t1 = -1;
  for (int i = 0; i <= 200; ++i) {
    const double t = -1 + i / 100.0;
    if (f.radius_at(t) >= 0.55 * f.radius) t0 = std::min(t0, t), t1 = std::max(t1, t);
  }
  const double span = (t1 - t0) * f.half_length, step = style.finger * rng.uniform(0.45, 0.8);
  const int n = static_cast<int>(span / step) + 1;
  const double first = t0 + 0.5 * (span - (n - 1) * step) / f.half_length;
  for (int j = 0; j < n; ++j) {
    const double t = first + j * step / f.half_length;
    add(f.spine_point(t), f.tangent_at(t) + kPi / 2);
  }
  return out;
}

// A grasp cannot be used when its rectangle leaves the image or meets an obstacle (obstacles may be
// empty: none) or another fruit than `self` in owner: the fingers sweep the whole rectangle while they close.
bool blocked(const Grasp& g, const cv::Mat& obstacles, const cv::Mat& owner, uchar self) {
  const auto cs = corners(g);
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const Point2& p : cs) {
    if (p.x < 0 || p.y < 0 || p.x > owner.cols || p.y > owner.rows) return true;
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const double c = std::cos(g.theta), s = std::sin(g.theta);
  for (int y = std::max(0, static_cast<int>(y0)); y < std::min(owner.rows, static_cast<int>(y1) + 1); ++y) {
    const uchar* ob = obstacles.empty() ? nullptr : obstacles.ptr<uchar>(y);
    const uchar* ow = owner.ptr<uchar>(y);
    for (int x = std::max(0, static_cast<int>(x0)); x < std::min(owner.cols, static_cast<int>(x1) + 1); ++x) {
      if (!(ob && ob[x]) && (ow[x] == 0 || ow[x] == self)) continue;
      const double dx = x + 0.5 - g.cx, dy = y + 0.5 - g.cy;
      if (std::fabs(dx * c + dy * s) <= g.w / 2 && std::fabs(-dx * s + dy * c) <= g.h / 2) return true;
    }
  }
  return false;
}

// Pixels of the layer (coverage at least one half) over which mask is set.
int covered(const Layer& layer, const cv::Mat& mask) {
  const cv::Rect box = layer.roi & cv::Rect(0, 0, mask.cols, mask.rows);
  int n = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* a = layer.alpha.ptr<float>(y - layer.roi.y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = box.x; x < box.x + box.width; ++x) n += a[x - layer.roi.x] >= 0.5f && m[x];
  }
  return n;
}

int area(const Layer& layer) { return cv::countNonZero(layer.alpha >= 0.5f); }

// Pixels of the layer (coverage at least one half) inside an image of the given size.
int inside(const Layer& layer, cv::Size size) {
  const cv::Rect box = layer.roi & cv::Rect(0, 0, size.width, size.height);
  if (box.empty()) return 0;
  return cv::countNonZero(layer.alpha(box - layer.roi.tl()) >= 0.5f);
}

struct PlacedFruit {
  FruitBody body;
  Layer layer;
  std::vector<Grasp> candidates;
};

// Roughly standard normal samples from the Irwin-Hall sum of four 16-bit uniforms: one draw per value, which keeps
// the per-pixel sensor noise cheap.
float fast_normal(SynthRng& rng) {
  const uint64_t r = rng.next();
  const float sum = static_cast<float>((r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48));
  return (sum / 65536.0f - 2.0f) * 1.7320508f;
}

// Whole-image buffers kept per thread between scenes, so that a scene refills them instead of allocating its own.
struct Workspace {
  Backdrop backdrop;
  cv::Mat taken, shadow, contact, small, field, lit;
};

class SceneBuilder {
 public:
  SceneBuilder(SynthSubset subset, SynthRng& rng, Workspace& ws)
      : subset_(subset), rng_(rng), ws_(ws), size_(kSynthWidth, kSynthHeight), backdrop_(ws.backdrop) {}

  SynthScene build() {
    choose_conditions();
    place_fruits();
    const int attempts = subset_ == SynthSubset::SingleSimple ? 1 : 10;
    for (int attempt = 0; attempt < attempts; ++attempt) {
      // Later attempts give up the occluder, and the last one every obstacle, so that each fruit keeps grasps.
      place_props(attempt < 6, attempt < attempts - 1);
      if (label() || attempt == attempts - 1) break;
    }
    return compose();
  }

 private:
  void choose_conditions() {
    scale_ = rng_.uniform(0.85, 1.15);
    const double az = rng_.uniform(0, 2 * kPi), el = rng_.uniform(0.6, 1.2);
    light_.x = std::cos(el) * std::cos(az);
    light_.y = std::cos(el) * std::sin(az);
    light_.z = std::sin(el);
    light_.ambient = static_cast<float>(rng_.uniform(0.3, 0.45));
    style_.margin = std::max(50.0, rng_.normal(kMargin, 7));
    style_.finger = rng_.uniform(kFingerMin, kFingerMax);
    BackdropStyle b = BackdropStyle::PlainTable;
    if (subset_ != SynthSubset::SingleSimple) {
      const double u = rng_.uniform();
      b = u < 0.25   ? BackdropStyle::PlainTable
          : u < 0.65 ? BackdropStyle::PaperTable
          : u < 0.82 ? BackdropStyle::WoodTable
                     : BackdropStyle::FoamMat;
    }
    render_backdrop(b, size_, rng_, backdrop_);
  }

  bool on_table(const cv::Rect& r) const {
    for (const cv::Point p :
         {r.tl(), r.br() - cv::Point(1, 1), cv::Point(r.x + r.width - 1, r.y), cv::Point(r.x, r.y + r.height - 1)})
      if (backdrop_.height.at<float>(p) < 0) return false;
    return true;
  }

  void place_fruits() {
    const int count = subset_ == SynthSubset::MultiObject ? rng_.integer(2, 4) : 1;
    const int n_kinds = static_cast<int>(fruit_kinds().size());
    const int pad = static_cast<int>(style_.margin / 2 + 14);  // room for the grasps around the fruit
    const cv::Rect image(0, 0, size_.width, size_.height);
    std::vector<int> used;
    owner_ = cv::Mat::zeros(size_, CV_8U);
    // A crowded multi-object scene may give up on a fruit and draw another kind instead.
    for (int tries = 0; static_cast<int>(fruits_.size()) < count && tries < 3 * count; ++tries) {
      int kind = rng_.integer(0, n_kinds - 1);
      while (std::find(used.begin(), used.end(), kind) != used.end()) kind = (kind + 1) % n_kinds;
      FruitBody body = make_fruit(kind, {0, 0}, 0, scale_, rng_);
      bool placed = false;
      for (int attempt = 0; attempt < 100 && !placed; ++attempt) {
        body.theta = rng_.uniform(0, kPi);
        body.origin = {rng_.uniform(0, size_.width), rng_.uniform(0, size_.height)};
        const cv::Rect b = body.bounds();
        const cv::Rect padded(b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad);
        if ((padded & image) != padded || (attempt < 60 && !on_table(b))) continue;
        const bool apart = std::all_of(fruits_.begin(), fruits_.end(), [&](const PlacedFruit& o) {
          return (o.body.bounds() & b).area() == 0 ||
                 std::hypot(o.body.origin.x - body.origin.x, o.body.origin.y - body.origin.y) >
                     reach(o.body) + reach(body) + 4;
        });
        placed = apart && add_fruit(body, !fruits_.empty());
      }
      if (!placed && fruits_.empty()) {
        // Lengthwise through the middle, the longest fruit fits with room for its grasps.
        body.theta = 0;
        body.origin = {size_.width / 2.0, size_.height / 2.0};
        placed = add_fruit(body, false);
      }
      if (placed) used.push_back(kind);
    }
  }

  // Renders and labels a fruit; with `check`, takes it back unless it and every fruit before it keep
  // enough grasps that the others do not block.
  bool add_fruit(const FruitBody& body, bool check) {
    const uchar id = static_cast<uchar>(fruits_.size() + 1);
    PlacedFruit f{body, render_fruit(body, light_, 0), {}};
    f.candidates = candidate_grasps(body, f.layer, style_, rng_);
    stamp_mask(f.layer, owner_, id);
    fruits_.push_back(std::move(f));
    if (!check) return true;
    for (size_t i = 0; i < fruits_.size(); ++i) {
      const auto& c = fruits_[i].candidates;
      const auto free = std::count_if(c.begin(), c.end(), [&](const Grasp& g) {
        return !blocked(g, cv::Mat(), owner_, static_cast<uchar>(i + 1));
      });
      if (free < kMinGrasps) {
        owner_.setTo(0, owner_ == id);
        fruits_.pop_back();
        return false;
      }
    }
    return true;
  }

  static double reach(const FruitBody& f) { return std::max(f.half_length, f.radius) + std::fabs(f.bend) + 2; }

  Point2 view(Point2 at) const { return {size_.width / 2.0 - at.x, size_.height / 2.0 - at.y}; }

  Prop random_prop(PropKind kind, Point2 centre) { return make_prop(kind, centre, rng_.uniform(0, kPi), scale_, rng_); }

  Layer render(const Prop& p) { return render_prop(p, view(p.centre)); }

  void place_props(bool occluder, bool obstacles) {
    books_.clear();
    obstacles_.clear();
    if (subset_ == SynthSubset::SingleSimple) return;
    const bool nss = subset_ == SynthSubset::SingleComplex;
    cv::Mat& taken = ws_.taken;  // fruit and obstacles so far
    owner_.copyTo(taken);
    // Books: the first may lie under a fruit; the others keep clear of the fruit.
    const int n_books = nss ? rng_.integer(1, 3) : rng_.integer(0, 2);
    for (int i = 0; i < n_books; ++i) {
      if (i == 0 && rng_.chance(0.4)) {
        const FruitBody& f = fruits_[static_cast<size_t>(rng_.integer(0, static_cast<int>(fruits_.size()) - 1))].body;
        books_.push_back(render(
            random_prop(PropKind::Book, {f.origin.x + rng_.uniform(-40, 40), f.origin.y + rng_.uniform(-30, 30)})));
        continue;
      }
      for (int attempt = 0; attempt < 15; ++attempt) {
        Layer b = render(random_prop(PropKind::Book, {rng_.uniform(0, size_.width), rng_.uniform(0, size_.height)}));
        if (covered(b, owner_) == 0) {
          books_.push_back(std::move(b));
          break;
        }
      }
    }
    if (!obstacles) return;
    const int n_obstacles = nss ? rng_.integer(3, 6) : rng_.integer(1, 4);
    // Different kinds, as on NBMOD's tables: a shuffle of the standing ones.
    std::vector<PropKind> kinds;
    for (int k = 0; k < kPropKinds; ++k)
      if (prop_blocks(static_cast<PropKind>(k))) kinds.push_back(static_cast<PropKind>(k));
    for (size_t k = kinds.size() - 1; k > 0; --k)
      std::swap(kinds[k], kinds[static_cast<size_t>(rng_.integer(0, static_cast<int>(k)))]);
    for (int i = 0; i < n_obstacles; ++i) {
      const PropKind kind = kinds[static_cast<size_t>(i) % kinds.size()];
      if (i == 0 && occluder && rng_.chance(nss ? 0.6 : 0.3)) {
        const PlacedFruit& f = fruits_[static_cast<size_t>(rng_.integer(0, static_cast<int>(fruits_.size()) - 1))];
        Prop p;
        if (f.body.info().cls == FruitClass::Round) {
          // Every grasp of a round fruit crosses its centre, so anything wide over its rim blocks them all:
          // a slim prop pointing at the centre, its end over the rim, hides part of it and blocks a few.
          static const PropKind slim[] = {PropKind::Marker, PropKind::Pliers, PropKind::Wrench, PropKind::Remote};
          const double at = rng_.uniform(0, 2 * kPi);
          p = random_prop(slim[rng_.integer(0, 3)], f.body.origin);
          const double rim = reach_along(f.layer, f.body.origin, at), over = rim * rng_.uniform(0.2, 0.5);
          p.theta = at + rng_.normal(0, 0.15);
          p.centre.x += (rim - over + p.length / 2) * std::cos(at);
          p.centre.y += (rim - over + p.length / 2) * std::sin(at);
        } else {
          // Against the side of a long fruit, covering part of it.
          const double t = rng_.uniform(-0.7, 0.7), side = rng_.chance(0.5) ? 1 : -1;
          const double normal = f.body.tangent_at(t) + kPi / 2;
          p = random_prop(kind, f.body.spine_point(t));
          const double out = side * (f.body.radius_at(t) + 0.5 * p.width * rng_.uniform(0.15, 0.7));
          p.centre.x += out * std::cos(normal);
          p.centre.y += out * std::sin(normal);
        }
        Layer o = render(p);
        if (covered(o, owner_) <= 0.45 * area(f.layer) && covered(o, taken) == covered(o, owner_)) {
          stamp_mask(o, taken);
          obstacles_.push_back(std::move(o));
        }
        continue;
      }
      for (int attempt = 0; attempt < 15; ++attempt) {
        Layer o =
            render(random_prop(kind, {rng_.uniform(-20, size_.width + 20), rng_.uniform(-20, size_.height + 20)}));
        if (covered(o, taken) == 0 && inside(o, size_) > area(o) / 2) {
          stamp_mask(o, taken);
          obstacles_.push_back(std::move(o));
          break;
        }
      }
    }
  }

  // Keeps the candidates that no obstacle blocks; true when every fruit keeps enough of them.
  bool label() {
    obstacle_mask_.create(size_, CV_8U);
    obstacle_mask_.setTo(0);
    for (const Layer& o : obstacles_) stamp_mask(o, obstacle_mask_);
    bool enough = true;
    kept_.assign(fruits_.size(), {});
    for (size_t i = 0; i < fruits_.size(); ++i) {
      for (const Grasp& g : fruits_[i].candidates)
        if (!blocked(g, obstacle_mask_, owner_, static_cast<uchar>(i + 1))) kept_[i].push_back(g);
      enough = enough && static_cast<int>(kept_[i].size()) >= kMinGrasps;
    }
    return enough;
  }

  SynthScene compose() {
    SynthScene scene;
    cv::Mat& canvas = backdrop_.colour;
    cv::Mat& height = backdrop_.height;
    scene.distractor_mask = cv::Mat::zeros(size_, CV_8U);
    scene.fruit_ids = cv::Mat::zeros(size_, CV_8U);
    for (const Layer& b : books_) {
      composite(b, canvas, height);
      stamp_mask(b, scene.distractor_mask);
    }
    // A fruit resting on a book sits on its cover.
    for (PlacedFruit& f : fruits_) {
      const cv::Point at(static_cast<int>(f.body.origin.x), static_cast<int>(f.body.origin.y));
      f.layer.height += std::max(0.0f, height.at<float>(at));
    }
    cast_shadows(canvas);
    for (size_t i = 0; i < fruits_.size(); ++i) {
      composite(fruits_[i].layer, canvas, height);
      stamp_mask(fruits_[i].layer, scene.fruit_ids, static_cast<uchar>(i + 1));
      stamp_mask(fruits_[i].layer, scene.distractor_mask, 0);
    }
    for (const Layer& o : obstacles_) {
      composite(o, canvas, height);
      stamp_mask(o, scene.distractor_mask);
      stamp_mask(o, scene.fruit_ids, 0);
    }
    scene.obstacle_mask = obstacle_mask_;
    scene.rgb = expose(canvas);
    scene.depth = depth_image(height, canvas, scene.surface);
    scene.camera = synth_camera();
    for (size_t i = 0; i < fruits_.size(); ++i) {
      const FruitBody& b = fruits_[i].body;
      SynthFruit f;
      f.kind = b.kind;
      f.cls = b.info().cls;
      f.centre = b.origin;
      f.axis = wrap_pi(b.theta);
      f.half_length = b.half_length;
      for (int k = 0; k <= 40; ++k) f.spine.push_back(b.spine_point(-1 + k / 20.0));
      f.grasps = kept_[i];
      f.candidates = static_cast<int>(fruits_[i].candidates.size());
      scene.fruits.push_back(std::move(f));
    }
    return scene;
  }

  // Soft cast shadows of the fruit and the standing props, plus a tight contact shadow under each. Both
  // are blurred at half resolution: they are smooth, and full-size blurs would dominate the render time.
  void cast_shadows(cv::Mat& canvas) {
    ws_.shadow.create(size_, CV_32F);
    ws_.contact.create(size_, CV_32F);
    ws_.shadow.setTo(0);
    ws_.contact.setTo(0);
    const float strength = 0.75f * (1 - light_.ambient);
    auto add = [&](const Layer& l) {
      cast_shadow(l, light_, strength, ws_.shadow);
      Layer flat = l;
      // A new buffer: assigning Mat::zeros would write zeros into the height that flat shares with l.
      flat.height = cv::Mat(l.roi.size(), CV_32F, cv::Scalar(0));
      cast_shadow(flat, light_, 0.35f, ws_.contact);
    };
    for (const PlacedFruit& f : fruits_) add(f.layer);
    for (const Layer& o : obstacles_) add(o);
    const cv::Size half(size_.width / 2, size_.height / 2);
    const double sigma = rng_.uniform(2, 4);
    cv::resize(ws_.shadow, ws_.small, half, 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(ws_.small, ws_.small, cv::Size(0, 0), sigma);
    cv::resize(ws_.contact, ws_.field, half, 0, 0, cv::INTER_AREA);
    cv::GaussianBlur(ws_.field, ws_.field, cv::Size(0, 0), 1.25);
    // The light that reaches the table: one minus each darkness.
    ws_.small = (1 - ws_.small).mul(1 - ws_.field);
    cv::resize(ws_.small, ws_.shadow, size_, 0, 0, cv::INTER_LINEAR);
    for (int y = 0; y < size_.height; ++y) {
      V3* c = canvas.ptr<V3>(y);
      const float* s = ws_.shadow.ptr<float>(y);
      for (int x = 0; x < size_.width; ++x) c[x] *= s[x];
    }
  }

  // Lighting over the whole view (brightness, colour temperature, a soft gradient, vignetting, now and
  // then a large soft shadow), lens softness and sensor noise; 8-bit RGB out.
  cv::Mat expose(cv::Mat& canvas) {
    const float gain = static_cast<float>(rng_.uniform(0.8, 1.15));
    const float temp = static_cast<float>(rng_.uniform(-1, 1));
    const V3 tone(gain * (1 + 0.07f * temp), gain * (1 + 0.01f * temp), gain * (1 - 0.08f * temp));
    const double slope = rng_.uniform(0, 0.22), dir = rng_.uniform(0, 2 * kPi), vignette = rng_.uniform(0, 0.15);
    const bool blob = rng_.chance(0.35);
    const double bx = rng_.uniform(0, size_.width), by = rng_.uniform(0, size_.height);
    const double ba = rng_.uniform(80, 250), bb = rng_.uniform(40, 120), bdark = rng_.uniform(0.1, 0.25),
                 brot = rng_.uniform(0, kPi);
    constexpr int kCell = 8;  // the field is smooth: work at 1/8 resolution
    cv::Mat& field = ws_.field;
    field.create(size_.height / kCell, size_.width / kCell, CV_32F);
    for (int y = 0; y < field.rows; ++y)
      for (int x = 0; x < field.cols; ++x) {
        const double X = (x + 0.5) * kCell - size_.width / 2.0, Y = (y + 0.5) * kCell - size_.height / 2.0;
        double g =
            (1 + slope * (X * std::cos(dir) + Y * std::sin(dir)) / 400) * (1 - vignette * (X * X + Y * Y) / 160000);
        if (blob) {
          const double dx = X + size_.width / 2.0 - bx, dy = Y + size_.height / 2.0 - by;
          const double u = dx * std::cos(brot) + dy * std::sin(brot), v = -dx * std::sin(brot) + dy * std::cos(brot);
          g *= 1 - bdark * std::exp(-(u * u / (ba * ba) + v * v / (bb * bb)));
        }
        field.at<float>(y, x) = static_cast<float>(g);
      }
    cv::resize(field, ws_.shadow, size_, 0, 0, cv::INTER_LINEAR);
    for (int y = 0; y < size_.height; ++y) {
      V3* c = canvas.ptr<V3>(y);
      const float* f = ws_.shadow.ptr<float>(y);
      for (int x = 0; x < size_.width; ++x) c[x] = c[x].mul(tone) * f[x];
    }
    cv::Mat& lit = ws_.lit;
    cv::GaussianBlur(canvas, lit, cv::Size(3, 3), 0.6);
    const float sigma = static_cast<float>(rng_.uniform(1.5, 3.5) / 255);
    cv::Mat out(size_, CV_8UC3);
    for (int y = 0; y < size_.height; ++y) {
      const V3* c = lit.ptr<V3>(y);
      cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < size_.width; ++x) {
        const float luma_noise = sigma * fast_normal(rng_);
        for (int k = 0; k < 3; ++k) o[x][k] = cv::saturate_cast<uchar>((c[x][k] + luma_noise) * 255.0f);
      }
    }
    return out;
  }

  // Millimetres from the camera: a slightly tilted table plane minus the heights, with sensor noise,
  // the invalid band left of near edges that a stereo camera leaves, and dropouts on very dark surfaces.
  // `surface` gets the plane minus the heights alone (CV_32F).
  cv::Mat depth_image(const cv::Mat& height, const cv::Mat& canvas, cv::Mat& surface) {
    const double table = rng_.uniform(680, 820), mm_per_px = table / kFocal;
    const double ax = rng_.uniform(-0.04, 0.04), ay = rng_.uniform(-0.04, 0.04);
    cv::Mat out(size_, CV_16U);
    surface.create(size_, CV_32F);
    for (int y = 0; y < size_.height; ++y) {
      const float* h = height.ptr<float>(y);
      const V3* c = canvas.ptr<V3>(y);
      uint16_t* o = out.ptr<uint16_t>(y);
      float* sf = surface.ptr<float>(y);
      for (int x = 0; x < size_.width; ++x) {
        const double z = table + ax * (x - size_.width / 2.0) + ay * (y - size_.height / 2.0) - h[x] * mm_per_px;
        sf[x] = static_cast<float>(z);
        const double noisy = z + (0.8 + 0.002 * z) * fast_normal(rng_);
        const bool dark = c[x][0] + c[x][1] + c[x][2] < 0.25f && rng_.chance(0.5);
        o[x] = dark ? 0 : cv::saturate_cast<uint16_t>(noisy);
      }
      for (int x = 1; x < size_.width; ++x) {
        const double step = (h[x] - h[x - 1]) * mm_per_px;  // how much nearer the surface gets
        if (step < 20) continue;
        const int band = std::min(8, static_cast<int>(step / 12));
        for (int k = std::max(0, x - band); k < x; ++k) o[k] = 0;
      }
    }
    return out;
  }

  SynthSubset subset_;
  SynthRng& rng_;
  Workspace& ws_;
  cv::Size size_;
  double scale_ = 1;
  Light light_;
  GraspStyle style_;
  Backdrop& backdrop_;
  std::vector<PlacedFruit> fruits_;
  std::vector<Layer> books_, obstacles_;
  cv::Mat owner_, obstacle_mask_;
  std::vector<std::vector<Grasp>> kept_;
};

std::string stem_for(int number) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06dr", number);
  return buf;
}

}  // namespace

const char* synth_subset_folder(SynthSubset subset) {
  switch (subset) {
    case SynthSubset::SingleSimple: return kSingleSimpleFolder;
    case SynthSubset::SingleComplex: return kSingleComplexFolder;
    case SynthSubset::MultiObject: return kMultiObjectFolder;
  }
  return "";
}

std::vector<Grasp> SynthScene::grasps() const {
  std::vector<Grasp> all;
  for (const SynthFruit& f : fruits) all.insert(all.end(), f.grasps.begin(), f.grasps.end());
  return all;
}

std::vector<double> SynthScene::centre_offsets() const {
  std::vector<double> all;
  for (const SynthFruit& f : fruits) {
    const double ux = std::cos(f.axis), uy = std::sin(f.axis);
    for (const Grasp& g : f.grasps) {
      const double along = std::fabs((g.cx - f.centre.x) * ux + (g.cy - f.centre.y) * uy);
      all.push_back(f.cls == FruitClass::Round || f.half_length <= 0 ? 0.0 : std::min(1.0, along / f.half_length));
    }
  }
  return all;
}

SynthScene render_scene(SynthSubset subset, int index, uint64_t seed) {
  SynthRng rng(mix64(mix64(seed, static_cast<uint64_t>(subset) + 1), static_cast<uint64_t>(index)));
  thread_local Workspace workspace;
  return SceneBuilder(subset, rng, workspace).build();
}

std::vector<SynthImage> synth_images(const SynthOptions& options) {
  std::vector<SynthImage> images;
  const std::pair<SynthSubset, int> counts[] = {{SynthSubset::SingleSimple, options.sss},
                                                {SynthSubset::SingleComplex, options.nss},
                                                {SynthSubset::MultiObject, options.mos}};
  for (const auto& [subset, n] : counts) {
    if (n < 0) throw std::invalid_argument("synth: negative image count");
    for (int i = 0; i < n; ++i) images.push_back({subset, i, stem_for(static_cast<int>(images.size()))});
  }
  return images;
}

XmlLabels synth_labels(const SynthScene& scene, const std::string& stem) {
  XmlLabels labels;
  labels.filename = stem;
  labels.size = {kSynthWidth, kSynthHeight};
  labels.grasps = scene.grasps();
  labels.centre_offsets = scene.centre_offsets();
  for (size_t f = 0; f < scene.fruits.size(); ++f)  // each label's fruit, in the order of scene.grasps()
    labels.object_ids.insert(labels.object_ids.end(), scene.fruits[f].grasps.size(), static_cast<int>(f));
  return labels;
}

namespace {

// The files generate_synthetic_nbmod writes for `job`, under `root`: image, depth, labels.
std::array<std::filesystem::path, 3> synth_files(const std::string& root, const SynthImage& job,
                                                 const SynthOptions& options) {
  const std::filesystem::path sub = synth_subset_folder(job.subset);
  const std::string depth_stem = job.stem.substr(0, job.stem.size() - 1) + options.depth_suffix;
  return {std::filesystem::path(root) / "img" / sub / (job.stem + ".png"),
          std::filesystem::path(root) / options.depth_dir / sub / (depth_stem + ".png"),
          std::filesystem::path(root) / "label" / sub / (job.stem + ".xml")};
}

// A file under root's img/, label/ or depth folder that this run does not write would be read beside its
// scenes (a larger earlier run's, or another data set's): refused before anything is written. The run's own
// files (a killed run of the same command) and temporary files are not in the way.
void refuse_foreign_files(const std::string& root, const std::vector<SynthImage>& jobs, const SynthOptions& options) {
  namespace fs = std::filesystem;
  std::set<fs::path> own;
  for (const SynthImage& job : jobs)
    for (const fs::path& f : synth_files(root, job, options)) own.insert(f.lexically_normal());
  for (const std::string& dir : {std::string("img"), std::string("label"), options.depth_dir}) {
    const fs::path folder = fs::path(root) / dir;
    if (!fs::is_directory(folder)) continue;
    std::size_t foreign = 0;
    fs::path first;
    for (const auto& entry : fs::recursive_directory_iterator(folder)) {
      if (!entry.is_regular_file() || is_temporary_file_name(entry.path().filename().string())) continue;
      if (own.count(entry.path().lexically_normal())) continue;
      if (foreign++ == 0) first = entry.path();
    }
    if (foreign > 0)
      throw std::runtime_error(fmt::format(
          "synth: {} holds {} file{} that this run does not write (the first: {}); they would be read beside the new "
          "scenes: choose an empty folder, or remove them",
          root, foreign, foreign == 1 ? "" : "s", first.string()));
  }
}

}  // namespace

SynthSummary generate_synthetic_nbmod(const std::string& root, const SynthOptions& options) {
  namespace fs = std::filesystem;
  const std::vector<SynthImage> jobs = synth_images(options);
  refuse_foreign_files(root, jobs, options);
  std::set<SynthSubset> subsets;
  for (const SynthImage& job : jobs) subsets.insert(job.subset);
  for (const SynthSubset subset : subsets)
    for (const std::string& dir : {std::string("img"), std::string("label"), options.depth_dir}) {
      const fs::path folder = fs::path(root) / dir / synth_subset_folder(subset);
      fs::create_directories(folder);
      remove_stale_temporaries(folder.string());
    }
  struct Stats {
    int fruits = 0, grasps = 0;
    double w = 0, h = 0;
  };
  fs::create_directories(root);
  save_camera(synth_camera(), (fs::path(root) / "camera.yaml").string());
  std::vector<Stats> stats(jobs.size());
  std::string error;
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (size_t j = 0; j < jobs.size(); ++j) {
    try {
      const SynthImage& job = jobs[j];
      const SynthScene scene = render_scene(job.subset, job.index, options.seed);
      const auto [image, depth, label] = synth_files(root, job, options);
      cv::Mat bgr;
      cv::cvtColor(scene.rgb, bgr, cv::COLOR_RGB2BGR);
      write_image(image.string(), bgr, Flush::kByCaller);
      write_image(depth.string(), scene.depth, Flush::kByCaller);
      const XmlLabels labels = synth_labels(scene, job.stem);
      write_xml_labels(label.string(), labels, Flush::kByCaller);
      Stats& s = stats[j];
      s.fruits = static_cast<int>(scene.fruits.size());
      for (const Grasp& g : labels.grasps) s.grasps += 1, s.w += g.w, s.h += g.h;
    } catch (const std::exception& e) {
#pragma omp critical(synth_error)
      if (error.empty()) error = e.what();
    }
  }
  if (!error.empty()) throw std::runtime_error(error);
  flush_filesystem(root);
  SynthSummary summary{options.sss, options.nss, options.mos, 0, 0, 0, 0};
  double w = 0, h = 0;
  for (const Stats& s : stats) summary.fruits += s.fruits, summary.grasps += s.grasps, w += s.w, h += s.h;
  if (summary.grasps > 0) summary.mean_w = w / summary.grasps, summary.mean_h = h / summary.grasps;
  return summary;
}

}  // namespace ragrasp
