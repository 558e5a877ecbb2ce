#include "curb/road/frenet.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace curb {
namespace {

constexpr int kCoarseStride = 8;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Uniform arc-length resampling of a polyline with `intervals` equal steps.
std::vector<Vec2> Resample(const std::vector<Vec2>& pts, int intervals) {
  std::vector<double> cum(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
  const double total = cum.back();
  std::vector<Vec2> out;
  out.reserve(intervals + 1);
  std::size_t seg = 0;
  for (int k = 0; k <= intervals; ++k) {
    const double s = total * k / intervals;
    while (seg + 2 < pts.size() && cum[seg + 1] < s) ++seg;
    const double len = cum[seg + 1] - cum[seg];
    const double t = len > 0.0 ? std::clamp((s - cum[seg]) / len, 0.0, 1.0) : 0.0;
    out.push_back(pts[seg] + t * (pts[seg + 1] - pts[seg]));
  }
  out.front() = pts.front();
  out.back() = pts.back();
  return out;
}

// Centred moving average with a window that shrinks symmetrically at the ends.
std::vector<Vec2> MovingAverage(const std::vector<Vec2>& pts, int half_window) {
  const int n = static_cast<int>(pts.size());
  std::vector<Vec2> prefix(n + 1, Vec2::Zero());
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + pts[i];
  std::vector<Vec2> out(n);
  for (int i = 0; i < n; ++i) {
    const int w = std::min({half_window, i, n - 1 - i});
    out[i] = (prefix[i + w + 1] - prefix[i - w]) / static_cast<double>(2 * w + 1);
  }
  return out;
}

}  // namespace

Result<ReferencePath> ReferencePath::Create(const Polyline& points_m, const ReferencePathOptions& options) {
  if (!(options.knot_spacing_m > 0.0) || !std::isfinite(options.knot_spacing_m)) {
    return InvalidArgumentError("ReferencePath: knot_spacing_m must be a positive finite number, got " +
                                std::to_string(options.knot_spacing_m));
  }
  if (!(options.smoothing_half_window_m >= 0.0) || !std::isfinite(options.smoothing_half_window_m)) {
    return InvalidArgumentError("ReferencePath: smoothing_half_window_m must be >= 0, got " +
                                std::to_string(options.smoothing_half_window_m));
  }
  std::vector<Vec2> pts;
  pts.reserve(points_m.size());
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    const Vec2& p = points_m[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
      return InvalidArgumentError("ReferencePath: point " + std::to_string(i) + " is not finite");
    }
    if (pts.empty() || (p - pts.back()).norm() >= 1e-3) pts.push_back(p);
  }
  if (pts.size() < 2) {
    return InvalidArgumentError("ReferencePath: needs at least 2 distinct points, got " +
                                std::to_string(pts.size()) + " (of " + std::to_string(points_m.size()) +
                                " input points)");
  }
  double total = 0.0;
  for (std::size_t i = 1; i < pts.size(); ++i) total += (pts[i] - pts[i - 1]).norm();
  const int intervals = std::max(1, static_cast<int>(std::lround(total / options.knot_spacing_m)));
  const double step = total / intervals;

  ReferencePath path;
  path.knots_ = Resample(pts, intervals);
  const int half = static_cast<int>(std::lround(options.smoothing_half_window_m / step));
  if (half > 0) {
    path.knots_ = MovingAverage(MovingAverage(path.knots_, half), half);
  }
  const int n = static_cast<int>(path.knots_.size());
  const auto& k = path.knots_;
  path.tangents_.resize(n);
  for (int i = 0; i < n; ++i) {
    const Vec2 diff = k[std::min(i + 1, n - 1)] - k[std::max(i - 1, 0)];
    path.tangents_[i] = diff.normalized();
  }
  path.chord_.resize(n - 1);
  for (int i = 0; i + 1 < n; ++i) path.chord_[i] = (k[i + 1] - k[i]).norm();
  // Arc length per segment by 5-point Gauss-Legendre on [0, 1].
  static constexpr double kNodes[5] = {0.0469100770306680, 0.2307653449471585, 0.5, 0.7692346550528415,
                                       0.9530899229693320};
  static constexpr double kWeights[5] = {0.1184634425280945, 0.2393143352496832, 0.2844444444444444,
                                         0.2393143352496832, 0.1184634425280945};
  path.s_.assign(n, 0.0);
  for (int i = 0; i + 1 < n; ++i) {
    double len = 0.0;
    for (int q = 0; q < 5; ++q) len += kWeights[q] * path.DerivOn(i, kNodes[q]).norm();
    path.s_[i + 1] = path.s_[i] + len;
  }
  return path;
}

double ReferencePath::length_m() const { return s_.back(); }

Vec2 ReferencePath::PointOn(int seg, double u) const {
  const double u2 = u * u;
  const double u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1;
  const double h10 = u3 - 2 * u2 + u;
  const double h01 = -2 * u3 + 3 * u2;
  const double h11 = u3 - u2;
  const double c = chord_[seg];
  return h00 * knots_[seg] + h10 * c * tangents_[seg] + h01 * knots_[seg + 1] + h11 * c * tangents_[seg + 1];
}

Vec2 ReferencePath::DerivOn(int seg, double u) const {
  const double u2 = u * u;
  const double d00 = 6 * u2 - 6 * u;
  const double d10 = 3 * u2 - 4 * u + 1;
  const double d01 = -6 * u2 + 6 * u;
  const double d11 = 3 * u2 - 2 * u;
  const double c = chord_[seg];
  return d00 * knots_[seg] + d10 * c * tangents_[seg] + d01 * knots_[seg + 1] + d11 * c * tangents_[seg + 1];
}

Vec2 ReferencePath::Deriv2On(int seg, double u) const {
  const double e00 = 12 * u - 6;
  const double e10 = 6 * u - 4;
  const double e01 = -12 * u + 6;
  const double e11 = 6 * u - 2;
  const double c = chord_[seg];
  return e00 * knots_[seg] + e10 * c * tangents_[seg] + e01 * knots_[seg + 1] + e11 * c * tangents_[seg + 1];
}

ReferencePath::Segment ReferencePath::Locate(double s_m) const {
  const int n = static_cast<int>(s_.size());
  if (s_m <= 0.0) return {0, 0.0};
  if (s_m >= s_.back()) return {n - 2, 1.0};
  const auto it = std::upper_bound(s_.begin(), s_.end(), s_m);
  const int seg = std::clamp(static_cast<int>(it - s_.begin()) - 1, 0, n - 2);
  const double len = s_[seg + 1] - s_[seg];
  return {seg, len > 0.0 ? (s_m - s_[seg]) / len : 0.0};
}

Vec2 ReferencePath::ToCartesian(const FrenetPoint& f) const {
  const double len = s_.back();
  Vec2 base;
  Vec2 tangent;
  if (f.s_m < 0.0) {
    tangent = tangents_.front();
    base = knots_.front() + f.s_m * tangent;
  } else if (f.s_m > len) {
    tangent = tangents_.back();
    base = knots_.back() + (f.s_m - len) * tangent;
  } else {
    const Segment g = Locate(f.s_m);
    base = PointOn(g.index, g.u);
    tangent = DerivOn(g.index, g.u).normalized();
  }
  return base + f.d_m * Vec2(-tangent.y(), tangent.x());
}

Vec2 ReferencePath::TangentAt(double s_m) const {
  if (s_m <= 0.0) return tangents_.front();
  if (s_m >= s_.back()) return tangents_.back();
  const Segment g = Locate(s_m);
  return DerivOn(g.index, g.u).normalized();
}

double ReferencePath::HeadingAt(double s_m) const {
  const Vec2 t = TangentAt(s_m);
  return std::atan2(t.y(), t.x());
}

double ReferencePath::CurvatureAt(double s_m) const {
  if (s_m < 0.0 || s_m > s_.back()) return 0.0;
  const Segment g = Locate(s_m);
  const Vec2 d1 = DerivOn(g.index, g.u);
  const Vec2 d2 = Deriv2On(g.index, g.u);
  const double n = d1.norm();
  return Cross(d1, d2) / (n * n * n);
}

int ReferencePath::NearestKnot(const Vec2& p, int start) const {
  const int n = static_cast<int>(knots_.size());
  int j = start;
  double best = (knots_[j] - p).squaredNorm();
  while (j > 0) {
    const double d = (knots_[j - 1] - p).squaredNorm();
    if (d >= best) break;
    best = d;
    --j;
  }
  while (j + 1 < n) {
    const double d = (knots_[j + 1] - p).squaredNorm();
    if (d >= best) break;
    best = d;
    ++j;
  }
  return j;
}

FrenetPoint ReferencePath::Project(const Vec2& p, int knot) const {
  const int last_seg = static_cast<int>(knots_.size()) - 2;
  int seg = std::min(knot, last_seg);
  // Start on the segment on whose side of the knot the point lies.
  if (knot > 0 && (p - knots_[knot]).dot(tangents_[knot]) < 0.0) seg = knot - 1;
  // g(u) = (C(u) - p) . C'(u) increases through the foot point; find the segment whose
  // [g(0), g(1)] brackets 0, then solve by Newton safeguarded with bisection.
  const auto g_at = [&](int sg, double u) { return (PointOn(sg, u) - p).dot(DerivOn(sg, u)); };
  int last_dir = 0;
  double u = 0.0;
  for (int moves = 0;; ++moves) {
    const double g0 = g_at(seg, 0.0);
    const double g1 = g_at(seg, 1.0);
    if (g0 > 0.0) {
      if (seg == 0) {
        const Vec2 t = tangents_.front();
        const Vec2 q = p - knots_.front();
        return {q.dot(t), Cross(t, q)};
      }
      if (last_dir == +1 || moves > 4096) {
        u = 0.0;
        break;
      }
      --seg;
      last_dir = -1;
      continue;
    }
    if (g1 < 0.0) {
      if (seg == last_seg) {
        const Vec2 t = tangents_.back();
        const Vec2 q = p - knots_.back();
        return {s_.back() + q.dot(t), Cross(t, q)};
      }
      if (last_dir == -1 || moves > 4096) {
        u = 1.0;
        break;
      }
      ++seg;
      last_dir = +1;
      continue;
    }
    double lo = 0.0;
    double hi = 1.0;
    const Vec2 chord = knots_[seg + 1] - knots_[seg];
    u = std::clamp((p - knots_[seg]).dot(chord) / std::max(chord.squaredNorm(), 1e-18), 0.0, 1.0);
    for (int iter = 0; iter < 40; ++iter) {
      const Vec2 r = PointOn(seg, u) - p;
      const Vec2 d1 = DerivOn(seg, u);
      const double g = r.dot(d1);
      if (g > 0.0) hi = u; else lo = u;
      const double gp = d1.squaredNorm() + r.dot(Deriv2On(seg, u));
      if (g == 0.0) break;
      double next = gp > 0.0 ? u - g / gp : 0.5 * (lo + hi);
      if (std::abs(next - u) < 1e-13 || hi - lo < 1e-13) {
        u = std::clamp(next, 0.0, 1.0);
        break;
      }
      if (!(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
      u = next;
    }
    break;
  }
  const Vec2 c = PointOn(seg, u);
  const Vec2 t = DerivOn(seg, u).normalized();
  return {s_[seg] + u * (s_[seg + 1] - s_[seg]), Cross(t, p - c)};
}

FrenetPoint ReferencePath::ToFrenet(const Vec2& point_m) const {
  const int n = static_cast<int>(knots_.size());
  int best = 0;
  double best_d = (knots_[0] - point_m).squaredNorm();
  for (int i = kCoarseStride; i < n; i += kCoarseStride) {
    const double d = (knots_[i] - point_m).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  const double d_last = (knots_[n - 1] - point_m).squaredNorm();
  if (d_last < best_d) best = n - 1;
  return Project(point_m, NearestKnot(point_m, best));
}

FrenetPoint ReferencePath::ToFrenet(const Vec2& point_m, double hint_s_m) const {
  if (!std::isfinite(hint_s_m)) return ToFrenet(point_m);
  const Segment g = Locate(hint_s_m);
  return Project(point_m, NearestKnot(point_m, g.index));
}

}  // namespace curb
