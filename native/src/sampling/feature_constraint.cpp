// feature_constraint.cpp — cells crossed by the feature edges, projection onto the skeleton,
// corner pins (feature_constraint.h).
#include "sampling/feature_constraint.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

#include "base/error.h"
#include "base/json.h"

namespace capscatter {

namespace {

// The power diagram of the evaluated sites, as the walks below see it.
struct PowerSites {
  const RpdResult& rpd;
  const std::vector<SurfacePoint>& points;
  const std::vector<double>& weights;
  double power(int32_t i, const Vec3& p) const {
    return norm2(p - points[i].position) - (weights.empty() ? 0.0 : weights[i]);
  }
};

// The site whose power cell holds p, by descent from `start` (a site of the triangulation)
// along the regular-triangulation edges: while p is outside the current cell, one of the
// cell's facets separates them, and the neighbour across it is strictly closer in power.
int32_t owner_of(const PowerSites& s, const Vec3& p, int32_t start) {
  int32_t c = start;
  double best = s.power(c, p);
  for (int32_t steps = 0; steps <= s.rpd.n; ++steps) {
    int32_t next = -1;
    for (int32_t k = s.rpd.adj_offset[c]; k < s.rpd.adj_offset[c + 1]; ++k) {
      const int32_t j = s.rpd.adj_index[k];
      const double pj = s.power(j, p);
      if (pj < best) best = pj, next = j;
    }
    if (next < 0) return c;
    c = next;
  }
  return c;  // rounding made the descent cycle: c is within rounding of the owner
}

// Adds to chord[i] the length of segment (a, b) inside each cell i it crosses, starting from the
// owner `c` of a, and returns the owner of b; with `pieces`, also appends (cell, length) in
// order along the segment (a cell continuing the last piece extends it). Along
// p(t) = a + t (b - a), power_j - power_c changes at the constant rate 2 (x_c - x_j) . (b - a);
// the segment leaves cell c where the first such difference reaches 0.
int32_t walk_segment(const PowerSites& s, const Vec3& a, const Vec3& b, int32_t c, std::vector<double>& chord,
                     std::vector<std::pair<int32_t, double>>* pieces = nullptr) {
  const Vec3 d = b - a;
  const double length = norm(d);
  double t = 0;
  for (int32_t steps = 0; steps <= s.rpd.n; ++steps) {
    const Vec3 p = a + t * d;
    const double pc = s.power(c, p);
    double exit = std::numeric_limits<double>::infinity();
    int32_t next = -1;
    for (int32_t k = s.rpd.adj_offset[c]; k < s.rpd.adj_offset[c + 1]; ++k) {
      const int32_t j = s.rpd.adj_index[k];
      const double rate = 2 * dot(s.points[c].position - s.points[j].position, d);
      if (!(rate < 0)) continue;
      const double tj = t + std::max(0.0, s.power(j, p) - pc) / -rate;
      if (tj < exit) exit = tj, next = j;
    }
    const double piece = (std::min(exit, 1.0) - t) * length;
    chord[c] += piece;
    if (pieces) {
      if (!pieces->empty() && pieces->back().first == c) pieces->back().second += piece;
      else pieces->emplace_back(c, piece);
    }
    if (next < 0 || exit >= 1) return c;
    c = next;
    t = exit;
  }
  return c;
}

}  // namespace

FeatureConstraint::FeatureConstraint(const SurfaceProjector& projector, const FeatureGraph& graph)
    : mesh_(projector.mesh()),
      graph_(graph),
      skeleton_(projector, graph),
      curves_(feature_curves(mesh_, graph)),
      covered_(curves_.length.size(), 0) {}

void FeatureConstraint::pin_corners(std::vector<SurfacePoint>& points, const std::vector<double>& spacing) {
  const int32_t n = (int32_t)points.size(), corners = (int32_t)graph_.corners.size();
  if (spacing.size() != points.size()) fail(CAPSCATTER_ERROR_INTERNAL, "corner spacings of another sample count");
  const auto nearest = [&](const Vec3& at, const std::vector<uint8_t>* taken) {
    int32_t best_i = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int32_t i = 0; i < n; ++i) {
      const double d = norm2(points[i].position - at);
      if ((!taken || !(*taken)[i]) && d < best) best = d, best_i = i;
    }
    return best_i;
  };
  std::vector<double> corner_spacing(corners, 0.0);
  for (int32_t c = 0; c < corners && n > 0; ++c)
    corner_spacing[c] = spacing[nearest(mesh_.vertices[graph_.corners[c]], nullptr)];
  group_corners(corner_spacing);
  const int32_t groups = (int32_t)pinned_corner_.size();
  if (groups > n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "the feature curves have " + std::to_string(groups) + " corners (curve ends and junctions, counting those closer than " +
             json_number(kCornerMerge) + " local spacings as one) but only " + std::to_string(n) +
             " samples are asked for: each corner takes one sample");
  std::vector<uint8_t> taken(n, 0);
  pinned_.assign(groups, -1);
  for (int32_t g = 0; g < groups; ++g) {
    const SurfacePoint at = skeleton_.corner(pinned_corner_[g]);
    pinned_[g] = nearest(at.position, &taken);
    taken[pinned_[g]] = 1;
    points[pinned_[g]] = at;
  }
}

void FeatureConstraint::group_corners(const std::vector<double>& corner_spacing) {
  const int32_t corners = (int32_t)graph_.corners.size();
  std::vector<int32_t> corner_of(mesh_.vertices.size(), -1), degree(corners, 0);
  for (int32_t c = 0; c < corners; ++c) corner_of[graph_.corners[c]] = c;
  for (const MeshEdge& e : graph_.edges)
    for (int32_t v : e)
      if (corner_of[v] >= 0) ++degree[corner_of[v]];
  const auto at = [&](int32_t c) -> const Vec3& { return mesh_.vertices[graph_.corners[c]]; };
  std::vector<int32_t> order(corners), by_x(corners);
  std::iota(order.begin(), order.end(), 0);
  std::iota(by_x.begin(), by_x.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int32_t a, int32_t b) { return degree[a] != degree[b] ? degree[a] > degree[b] : a < b; });
  std::sort(by_x.begin(), by_x.end(), [&](int32_t a, int32_t b) {
    return at(a)[0] != at(b)[0] ? at(a)[0] < at(b)[0] : a < b;
  });
  std::vector<double> xs(corners);
  for (int32_t k = 0; k < corners; ++k) xs[k] = at(by_x[k])[0];
  std::vector<int32_t> centre(corners, -1);
  for (int32_t c : order) {
    if (centre[c] >= 0) continue;
    centre[c] = c;
    const double r = kCornerMerge * corner_spacing[c];
    const auto lo = std::lower_bound(xs.begin(), xs.end(), at(c)[0] - r) - xs.begin();
    const auto hi = std::upper_bound(xs.begin(), xs.end(), at(c)[0] + r) - xs.begin();
    for (auto k = lo; k < hi; ++k)
      if (centre[by_x[k]] < 0 && norm(at(by_x[k]) - at(c)) < r) centre[by_x[k]] = c;
  }
  pinned_corner_.clear();
  for (int32_t c = 0; c < corners; ++c)
    if (centre[c] == c) pinned_corner_.push_back(c);
  const size_t curves = curves_.length.size();
  covered_.assign(curves, 0);
  for (size_t c = 0; c < curves; ++c) {
    if (!curves_.between_corners[c]) continue;
    const auto end_vertex = [&](int32_t k, bool last) {
      const bool forward = curves_.edge_arc[k][0] <= curves_.edge_arc[k][1];
      return graph_.edges[k][forward == last ? 1 : 0];
    };
    const int32_t a = corner_of[end_vertex(curves_.edges[c].front(), false)];
    const int32_t b = corner_of[end_vertex(curves_.edges[c].back(), true)];
    if (a < 0 || b < 0) fail(CAPSCATTER_ERROR_INTERNAL, "a feature curve between corners ends elsewhere");
    const int32_t ca = centre[a], cb = centre[b];
    if (a != b && ca == cb) {
      covered_[c] = curves_.length[c] < 2 * kCornerMerge * corner_spacing[ca];
    } else if (ca != cb && degree[a] >= 3 && degree[b] >= 3) {  // two junctions
      const double span = norm(at(ca) - at(a)) + curves_.length[c] + norm(at(b) - at(cb));
      covered_[c] = span < kShortCurve * 0.5 * (corner_spacing[ca] + corner_spacing[cb]);
    }
  }
}

std::vector<uint8_t> FeatureConstraint::crossed_cells(const RpdResult& rpd, const std::vector<SurfacePoint>& points,
                                                      const std::vector<double>& weights,
                                                      const std::vector<double>& spacing) const {
  if (rpd.n != (int32_t)points.size() || spacing.size() != points.size())
    fail(CAPSCATTER_ERROR_INTERNAL, "feature cells asked of a stale diagram");
  std::vector<uint8_t> flags(rpd.n, 0);
  int32_t start = 0;
  while (start < rpd.n && rpd.hidden[start]) ++start;
  if (start == rpd.n) return flags;
  const PowerSites sites{rpd, points, weights};
  std::vector<double> chord(rpd.n, 0.0);
  for (size_t k = 0; k < graph_.edges.size(); ++k) {
    if (covered_[curves_.edge_curve[k]]) continue;
    const Vec3 &a = mesh_.vertices[graph_.edges[k][0]], &b = mesh_.vertices[graph_.edges[k][1]];
    start = walk_segment(sites, a, b, owner_of(sites, a, start), chord);
  }
  // The reach rule also holds for a sample the last constraint put on a curve whose cell the
  // weights have since moved off it: it is still on it (or within reach).
  for (int32_t i = 0; i < rpd.n; ++i) {
    if (!(chord[i] > 0) && !on_curve(i)) continue;
    const Vec3& x = points[i].position;
    const FeatureSkeleton::EdgePoint q = skeleton_.closest(x);
    flags[i] = !covered(q) && (chord[i] >= kFeatureChord * spacing[i] ||
                               norm(skeleton_.on_edge(q.edge, q.t).position - x) < kFeatureReach * spacing[i]);
  }
  std::vector<uint8_t> held = flags;  // the cells whose samples hold the curve
  for (int32_t i : pinned_) held[i] = 1;
  std::vector<double> scratch(rpd.n, 0.0);  // the chords again (not read)
  for (size_t c = 0; c < curves_.length.size(); ++c) {
    if (covered_[c]) continue;
    std::vector<std::pair<int32_t, double>> pieces;
    for (int32_t k : curves_.edges[c]) {
      const MeshEdge& e = graph_.edges[k];
      const bool forward = curves_.edge_arc[k][0] <= curves_.edge_arc[k][1];
      const Vec3 &a = mesh_.vertices[e[forward ? 0 : 1]], &b = mesh_.vertices[e[forward ? 1 : 0]];
      start = walk_segment(sites, a, b, owner_of(sites, a, start), scratch, &pieces);
    }
    fill_curve_gaps(pieces, spacing, held, flags);
  }
  return flags;
}

void FeatureConstraint::fill_curve_gaps(const std::vector<std::pair<int32_t, double>>& pieces,
                                        const std::vector<double>& spacing, std::vector<uint8_t>& held,
                                        std::vector<uint8_t>& flags) const {
  // Where the sample of held piece k will sit, as the arc length from the piece's start: its
  // middle (a Lloyd step puts the sample near the middle of its chord), or the curve's end for
  // a corner's piece there (the pinned sample stays on its corner).
  const auto anchor = [&](size_t k) {
    const bool pinned = std::find(pinned_.begin(), pinned_.end(), pieces[k].first) != pinned_.end();
    if (pinned && k == 0) return 0.0;
    if (pinned && k + 1 == pieces.size()) return pieces[k].second;
    return 0.5 * pieces[k].second;
  };
  for (;;) {
    int32_t best = -1;
    double best_offset = 0;
    size_t first = 0;
    while (first < pieces.size() && best < 0) {
      while (first < pieces.size() && held[pieces[first].first]) ++first;
      if (first == pieces.size()) break;
      size_t last = first;
      // The gap the held samples on either side will leave: the run plus their pieces' parts
      // beyond their anchors; mid[k]: the middle of piece k from the gap's start.
      const double before = first > 0 ? pieces[first - 1].second - anchor(first - 1) : 0.0;
      double run = 0, reach = 0;
      std::vector<std::pair<int32_t, double>> mid;
      for (; last < pieces.size() && !held[pieces[last].first]; ++last) {
        mid.emplace_back(pieces[last].first, before + run + 0.5 * pieces[last].second);
        run += pieces[last].second;
        reach = std::max(reach, spacing[pieces[last].first]);
      }
      const double span = before + run + (last < pieces.size() ? anchor(last) : 0.0);
      if (span > kFeatureGapRun * reach)
        for (const auto& [i, at] : mid)
          if (best < 0 || std::abs(at - 0.5 * span) < best_offset) best_offset = std::abs(at - 0.5 * span), best = i;
      first = last;
    }
    if (best < 0) return;
    held[best] = flags[best] = 1;
  }
}

FeatureSkeleton::EdgePoint FeatureConstraint::at_arc(int32_t c, double arc) const {
  const std::vector<double>& start = curves_.edge_start[c];
  const size_t j = std::max<size_t>(1, std::upper_bound(start.begin(), start.end(), arc) - start.begin()) - 1;
  const int32_t k = curves_.edges[c][j];
  const std::array<double, 2>& ka = curves_.edge_arc[k];
  return {k, std::clamp((arc - ka[0]) / (ka[1] - ka[0]), 0.0, 1.0)};
}

double FeatureConstraint::arc_of(FeatureSkeleton::EdgePoint p) const {
  const std::array<double, 2>& arc = curves_.edge_arc[p.edge];
  return (1 - p.t) * arc[0] + p.t * arc[1];
}

FeatureSkeleton::EdgePoint FeatureConstraint::clear_of_corners(FeatureSkeleton::EdgePoint p, double clearance) const {
  const int32_t c = curves_.edge_curve[p.edge];
  if (!curves_.between_corners[c]) return p;
  const double at = arc_of(p), length = curves_.length[c];
  const double lo = std::min(clearance, 0.5 * length), hi = std::max(length - clearance, 0.5 * length);
  const double want = std::clamp(at, lo, hi);
  if (want == at) return p;
  return at_arc(c, want);
}

void FeatureConstraint::even_out(const std::vector<double>& spacing, const std::vector<double>& clearance,
                                 std::vector<SurfacePoint>& points) const {
  const size_t curves = curves_.length.size();
  std::vector<std::vector<std::pair<double, int32_t>>> along(curves);  // (arc, sample) per curve
  for (size_t i = 0; i < points.size(); ++i)
    if (on_curve_[i] && placed_[i].edge >= 0)
      along[curves_.edge_curve[placed_[i].edge]].emplace_back(arc_of(placed_[i]), (int32_t)i);
  for (size_t c = 0; c < curves; ++c) {
    std::vector<std::pair<double, int32_t>>& row = along[c];
    if (row.empty()) continue;
    std::sort(row.begin(), row.end());
    const size_t m = row.size();
    const double length = curves_.length[c];
    const bool loop = !curves_.between_corners[c];
    // gap[k]: before row[k] (k = m: after the last; on a loop k = 0 is the gap from the last).
    std::vector<double> gap(loop ? m : m + 1);
    double total = 0;
    for (size_t k = 0; k < gap.size(); ++k) {
      const int32_t left = row[k == 0 ? (loop ? m - 1 : 0) : k - 1].second, right = row[k == m ? m - 1 : k].second;
      total += gap[k] = spacing[left] + spacing[right];
    }
    for (double& g : gap) g *= length / total;
    if (!loop && m > 1) {
      // The end gaps no shorter than the clearances (the rest shared out as before), so that
      // keeping the corner clearance afterwards moves no sample onto its neighbour.
      const double lo = std::min(clearance[row[0].second], 0.5 * length);
      const double hi = std::min(clearance[row[m - 1].second], 0.5 * length);
      const double ends = std::max(gap[0], lo) + std::max(gap[m], hi), inner = length - gap[0] - gap[m];
      if (ends < length && inner > 0) {
        const double scale = (length - ends) / inner;
        gap[0] = std::max(gap[0], lo), gap[m] = std::max(gap[m], hi);
        for (size_t k = 1; k < m; ++k) gap[k] *= scale;
      }
    }
    // On a loop the samples keep their mean arc length (up to the wrap).
    double at = 0;
    if (loop) {
      double shift = 0, cum = 0;
      for (size_t k = 0; k < m; ++k) {
        if (k > 0) cum += gap[k];
        shift += row[k].first - cum;
      }
      at = shift / m;
    }
    for (size_t k = 0; k < m; ++k) {
      at += loop ? (k > 0 ? gap[k] : 0.0) : gap[k];
      const double wrapped = loop ? at - length * std::floor(at / length) : at;
      const int32_t i = row[k].second;
      const FeatureSkeleton::EdgePoint p = clear_of_corners(at_arc((int32_t)c, wrapped), clearance[i]);
      points[i] = skeleton_.on_edge(p.edge, p.t);
    }
  }
}

void FeatureConstraint::constrain(const std::vector<uint8_t>& flags, const std::vector<double>& clearance,
                                  std::vector<SurfacePoint>& points) {
  on_curve_ = flags;
  placed_.assign(points.size(), FeatureSkeleton::EdgePoint{-1, 0.0});
  for (size_t i = 0; i < points.size(); ++i)
    if (flags[i]) {
      const FeatureSkeleton::EdgePoint q = skeleton_.closest(points[i].position);
      if (covered(q)) {  // moved near a curve left unconstrained: left off the curves
        on_curve_[i] = 0;
        continue;
      }
      const FeatureSkeleton::EdgePoint p = clear_of_corners(q, clearance[i]);
      points[i] = skeleton_.on_edge(p.edge, p.t);
      placed_[i] = p;
    }
  for (size_t g = 0; g < pinned_.size(); ++g) {
    points[pinned_[g]] = skeleton_.corner(pinned_corner_[g]);
    on_curve_[pinned_[g]] = 1;
    placed_[pinned_[g]].edge = -1;
  }
}

}  // namespace capscatter
