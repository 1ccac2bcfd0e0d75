// feature_constraint.cpp — cells crossed by the feature edges, projection onto the skeleton,
// corner pins (feature_constraint.h).
#include "sampling/feature_constraint.h"

#include <algorithm>
#include <limits>
#include <string>

#include "base/error.h"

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
    : mesh_(projector.mesh()), graph_(graph), skeleton_(projector, graph), curves_(feature_curves(mesh_, graph)) {}

void FeatureConstraint::pin_corners(std::vector<SurfacePoint>& points) {
  const int32_t n = (int32_t)points.size(), corners = (int32_t)graph_.corners.size();
  if (corners > n)
    fail(CAPSCATTER_ERROR_INVALID_ARGUMENT,
         "the feature curves have " + std::to_string(corners) + " corners (curve ends and junctions) but only " +
             std::to_string(n) + " samples are asked for: each corner takes one sample");
  std::vector<uint8_t> taken(n, 0);
  pinned_.assign(corners, -1);
  for (int32_t c = 0; c < corners; ++c) {
    const SurfacePoint at = skeleton_.corner(c);
    double best = std::numeric_limits<double>::infinity();
    for (int32_t i = 0; i < n; ++i) {
      const double d = norm2(points[i].position - at.position);
      if (!taken[i] && d < best) best = d, pinned_[c] = i;
    }
    taken[pinned_[c]] = 1;
    points[pinned_[c]] = at;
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
  for (const MeshEdge& e : graph_.edges) {
    const Vec3 &a = mesh_.vertices[e[0]], &b = mesh_.vertices[e[1]];
    start = walk_segment(sites, a, b, owner_of(sites, a, start), chord);
  }
  for (int32_t i = 0; i < rpd.n; ++i) {
    if (!(chord[i] > 0)) continue;
    const Vec3& x = points[i].position;
    flags[i] = chord[i] >= kFeatureChord * spacing[i] ||
               norm(skeleton_.project(x).position - x) < kFeatureReach * spacing[i];
  }
  std::vector<uint8_t> held = flags;  // the cells whose samples hold the curve
  for (int32_t i : pinned_) held[i] = 1;
  std::vector<double> scratch(rpd.n, 0.0);  // the chords again (not read)
  for (size_t c = 0; c < curves_.length.size(); ++c) {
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
  for (;;) {
    int32_t best = -1;
    double best_chord = 0;
    size_t first = 0;
    while (first < pieces.size() && best < 0) {
      while (first < pieces.size() && held[pieces[first].first]) ++first;
      size_t last = first;
      double run = 0, reach = 0;
      std::vector<std::pair<int32_t, double>> cells;  // (cell, its chord in the run)
      for (; last < pieces.size() && !held[pieces[last].first]; ++last) {
        const int32_t i = pieces[last].first;  // (a lambda may not capture a structured binding in C++17)
        const double length = pieces[last].second;
        run += length;
        reach = std::max(reach, spacing[i]);
        auto it = std::find_if(cells.begin(), cells.end(), [i](const auto& q) { return q.first == i; });
        if (it == cells.end()) cells.emplace_back(i, length);
        else it->second += length;
      }
      if (run > kFeatureGapRun * reach)
        for (const auto& [i, length] : cells)
          if (length > best_chord) best_chord = length, best = i;
      first = last;
    }
    if (best < 0) return;
    held[best] = flags[best] = 1;
  }
}

FeatureSkeleton::EdgePoint FeatureConstraint::clear_of_corners(FeatureSkeleton::EdgePoint p, double clearance) const {
  const int32_t c = curves_.edge_curve[p.edge];
  if (!curves_.between_corners[c]) return p;
  const std::array<double, 2>& arc = curves_.edge_arc[p.edge];
  const double at = (1 - p.t) * arc[0] + p.t * arc[1], length = curves_.length[c];
  const double lo = std::min(clearance, 0.5 * length), hi = std::max(length - clearance, 0.5 * length);
  const double want = std::clamp(at, lo, hi);
  if (want == at) return p;
  const std::vector<double>& start = curves_.edge_start[c];
  const size_t j = std::max<size_t>(1, std::upper_bound(start.begin(), start.end(), want) - start.begin()) - 1;
  const int32_t k = curves_.edges[c][j];
  const std::array<double, 2>& ka = curves_.edge_arc[k];
  return {k, std::clamp((want - ka[0]) / (ka[1] - ka[0]), 0.0, 1.0)};
}

void FeatureConstraint::constrain(const std::vector<uint8_t>& flags, const std::vector<double>& clearance,
                                  std::vector<SurfacePoint>& points) {
  on_curve_ = flags;
  for (size_t i = 0; i < points.size(); ++i)
    if (flags[i]) {
      const FeatureSkeleton::EdgePoint p = clear_of_corners(skeleton_.closest(points[i].position), clearance[i]);
      points[i] = skeleton_.on_edge(p.edge, p.t);
    }
  for (size_t c = 0; c < pinned_.size(); ++c) {
    points[pinned_[c]] = skeleton_.corner((int32_t)c);
    on_curve_[pinned_[c]] = 1;
  }
}

}  // namespace capscatter
