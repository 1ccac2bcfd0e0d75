// candidate_neighbours.cpp — kd-tree with weight bounds, and symmetric candidate rows.
#include "diagram/candidate_neighbours.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "base/parallel.h"

namespace capscatter {

namespace {

constexpr int32_t kLeafSize = 8;
// Relative margin on the security distance: a site at the bound within rounding is kept.
constexpr double kMargin = 1e-9;

double box_distance2(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = p[a] < lo[a] ? lo[a] - p[a] : (p[a] > hi[a] ? p[a] - hi[a] : 0.0);
    d2 += d * d;
  }
  return d2;
}

// The distance below which a site of weight w_j can beat site i (weight w_i) within R of x_i.
inline double security_distance(double radius, double wi, double wj) {
  return (radius + std::sqrt(std::max(0.0, radius * radius + wj - wi))) * (1 + kMargin);
}

}  // namespace

WeightedSiteTree::WeightedSiteTree(const std::vector<Vec3>& sites, const std::vector<double>& weights)
    : sites_(sites), weights_(weights) {
  const int32_t n = static_cast<int32_t>(sites.size());
  order_.resize(n);
  for (int32_t i = 0; i < n; ++i) order_[i] = i;
  nodes_.reserve(2 * (n / kLeafSize + 1));
  if (n > 0) build(0, n);
  bound_weights();
}

void WeightedSiteTree::set_weights(const std::vector<double>& weights) {
  weights_ = weights;
  bound_weights();
}

bool WeightedSiteTree::has_sites(const std::vector<Vec3>& sites) const {
  return sites.size() == sites_.size() &&
         (sites.empty() || std::memcmp(sites.data(), sites_.data(), sites.size() * sizeof(Vec3)) == 0);
}

// Children follow their parent in nodes_, so one backward pass bounds every node.
void WeightedSiteTree::bound_weights() {
  for (size_t k = nodes_.size(); k-- > 0;) {
    Node& node = nodes_[k];
    if (node.child[0] < 0) {
      node.max_weight = -std::numeric_limits<double>::infinity();
      for (int32_t m = node.begin; m < node.end; ++m) node.max_weight = std::max(node.max_weight, weight(order_[m]));
    } else {
      node.max_weight = std::max(nodes_[node.child[0]].max_weight, nodes_[node.child[1]].max_weight);
    }
  }
}

// Median split along the box's longest axis, ties by site index: the tree is a function of the
// input only.
int32_t WeightedSiteTree::build(int32_t begin, int32_t end) {
  const int32_t id = static_cast<int32_t>(nodes_.size());
  nodes_.push_back(Node{});
  Node node;
  node.begin = begin;
  node.end = end;
  node.child[0] = node.child[1] = -1;
  node.lo = node.hi = sites_[order_[begin]];
  node.max_weight = -std::numeric_limits<double>::infinity();  // (bound_weights)
  for (int32_t k = begin; k < end; ++k) {
    const Vec3& p = sites_[order_[k]];
    for (int a = 0; a < 3; ++a) {
      node.lo[a] = std::min(node.lo[a], p[a]);
      node.hi[a] = std::max(node.hi[a], p[a]);
    }
  }
  if (end - begin > kLeafSize) {
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (node.hi[a] - node.lo[a] > node.hi[axis] - node.lo[axis]) axis = a;
    const int32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int32_t a, int32_t b) {
                       const double pa = sites_[a][axis], pb = sites_[b][axis];
                       return pa < pb || (pa == pb && a < b);
                     });
    node.child[0] = build(begin, mid);
    node.child[1] = build(mid, end);
  }
  nodes_[id] = node;
  return id;
}

double WeightedSiteTree::kth_neighbour_distance(int32_t i, int k) const {
  if (nodes_.empty() || k < 1) return std::numeric_limits<double>::infinity();
  const Vec3& p = sites_[i];
  // The k smallest squared distances so far, increasing.
  double best[16];
  k = std::min(k, 16);
  int found = 0;
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    const double bound = found == k ? best[k - 1] : std::numeric_limits<double>::infinity();
    if (box_distance2(p, node.lo, node.hi) >= bound) continue;
    if (node.child[0] < 0) {
      for (int32_t m = node.begin; m < node.end; ++m) {
        const int32_t j = order_[m];
        if (j == i) continue;
        const double d2 = norm2(sites_[j] - p);
        if (found == k && d2 >= best[k - 1]) continue;
        int at = found == k ? k - 1 : found++;
        while (at > 0 && best[at - 1] > d2) {
          best[at] = best[at - 1];
          --at;
        }
        best[at] = d2;
      }
      continue;
    }
    // Nearer child last, so it is searched first.
    const Node& a = nodes_[node.child[0]];
    const Node& b = nodes_[node.child[1]];
    const bool a_first = box_distance2(p, a.lo, a.hi) <= box_distance2(p, b.lo, b.hi);
    stack[top++] = a_first ? node.child[1] : node.child[0];
    stack[top++] = a_first ? node.child[0] : node.child[1];
  }
  return found == k ? std::sqrt(best[k - 1]) : std::numeric_limits<double>::infinity();
}

int32_t WeightedSiteTree::power_nearest(const Vec3& p, int32_t guess) const {
  int32_t best_site = guess;
  double best = guess >= 0 ? norm2(p - sites_[guess]) - weight(guess) : std::numeric_limits<double>::infinity();
  int32_t stack[128];
  int top = 0;
  if (!nodes_.empty()) stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (box_distance2(p, node.lo, node.hi) - node.max_weight > best) continue;
    if (node.child[0] < 0) {
      for (int32_t m = node.begin; m < node.end; ++m) {
        const int32_t j = order_[m];
        const double pj = norm2(p - sites_[j]) - weight(j);
        if (pj < best || (pj == best && j < best_site)) {
          best = pj;
          best_site = j;
        }
      }
      continue;
    }
    const Node& a = nodes_[node.child[0]];
    const Node& b = nodes_[node.child[1]];
    const bool a_first = box_distance2(p, a.lo, a.hi) - a.max_weight <= box_distance2(p, b.lo, b.hi) - b.max_weight;
    stack[top++] = a_first ? node.child[1] : node.child[0];
    stack[top++] = a_first ? node.child[0] : node.child[1];
  }
  return best_site;
}

void WeightedSiteTree::candidates(int32_t i, double radius, Buffer<int32_t>& row) const {
  if (nodes_.empty()) return;
  const Vec3& p = sites_[i];
  const double wi = weight(i);
  int32_t stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    const double reach = security_distance(radius, wi, node.max_weight);
    if (box_distance2(p, node.lo, node.hi) > reach * reach) continue;
    if (node.child[0] < 0) {
      for (int32_t m = node.begin; m < node.end; ++m) {
        const int32_t j = order_[m];
        if (j == i) continue;
        const double r = security_distance(radius, wi, weight(j));
        if (norm2(sites_[j] - p) <= r * r) row.push_back(j);
      }
      continue;
    }
    stack[top++] = node.child[0];
    stack[top++] = node.child[1];
  }
}

void build_candidate_rows(const std::vector<Vec3>& sites, const WeightedSiteTree& tree,
                          const Buffer<double>& radius, int threads, PowerTriangulation& rows) {
  const int32_t n = static_cast<int32_t>(sites.size());
  constexpr int64_t kChunk = 2048;
  const int64_t chunks = chunk_count(n, kChunk);
  // Each site's own candidates, sorted, per chunk of the tree's leaf order (queries in that
  // order touch the tree coherently), then moved to the site's place in `own`.
  const Buffer<int32_t>& order = tree.leaf_order();
  Buffer<Buffer<int32_t>> own_index(chunks);
  Buffer<int32_t> own_count(n, 0);
  parallel_chunks(n, kChunk, threads, [&](int64_t c, int64_t begin, int64_t end) {
    Buffer<int32_t> row;
    Buffer<int32_t>& out = own_index[c];
    for (int64_t k = begin; k < end; ++k) {
      const int32_t i = order[k];
      row.clear();
      tree.candidates(i, radius[i], row);
      std::sort(row.begin(), row.end());
      own_count[i] = static_cast<int32_t>(row.size());
      out.insert(out.end(), row.begin(), row.end());
    }
  });
  Buffer<int32_t> own_offset(n + 1, 0);
  for (int32_t i = 0; i < n; ++i) own_offset[i + 1] = own_offset[i] + own_count[i];
  Buffer<int32_t> own(own_offset[n]);
  parallel_chunks(n, kChunk, threads, [&](int64_t c, int64_t begin, int64_t end) {
    auto from = own_index[c].begin();
    for (int64_t k = begin; k < end; ++k) {
      const int32_t i = order[k];
      std::copy(from, from + own_count[i], own.begin() + own_offset[i]);
      from += own_count[i];
    }
  });
  own_index.clear();
  // The reverse lists (i is in the row of j): a counting sort by j keeps each list increasing.
  Buffer<int32_t> rev_offset(n + 1, 0);
  for (int32_t j : own) ++rev_offset[j + 1];
  for (int32_t i = 0; i < n; ++i) rev_offset[i + 1] += rev_offset[i];
  Buffer<int32_t> rev(own.size());
  {
    Buffer<int32_t> fill(rev_offset.begin(), rev_offset.end() - 1);
    for (int32_t i = 0; i < n; ++i)
      for (int32_t s = own_offset[i]; s < own_offset[i + 1]; ++s) rev[fill[own[s]]++] = i;
  }
  // Rows: the union of both sorted lists.
  rows.n = n;
  rows.hidden.assign(n, 0);
  rows.adj_offset.assign(n + 1, 0);
  for (int32_t i = 0; i < n; ++i) {
    const auto a0 = own.begin() + own_offset[i], a1 = own.begin() + own_offset[i + 1];
    const auto b0 = rev.begin() + rev_offset[i], b1 = rev.begin() + rev_offset[i + 1];
    int32_t count = 0;
    auto a = a0, b = b0;
    while (a != a1 || b != b1) {
      if (b == b1 || (a != a1 && *a < *b)) ++a;
      else if (a == a1 || *b < *a) ++b;
      else ++a, ++b;
      ++count;
    }
    rows.adj_offset[i + 1] = rows.adj_offset[i] + count;
  }
  rows.adj_index.resize(rows.adj_offset[n]);
  parallel_chunks(n, kChunk, threads, [&](int64_t, int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i)
      std::set_union(own.begin() + own_offset[i], own.begin() + own_offset[i + 1], rev.begin() + rev_offset[i],
                     rev.begin() + rev_offset[i + 1], rows.adj_index.begin() + rows.adj_offset[i]);
  });
  Vec3 lo, hi;
  if (n > 0) set_morton_order(sites, rows, lo, hi);
}

bool has_coincident_sites(const std::vector<Vec3>& sites) {
  Buffer<Vec3> sorted(sites.begin(), sites.end());
  std::sort(sorted.begin(), sorted.end(), [](const Vec3& a, const Vec3& b) {
    return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
  });
  for (size_t k = 1; k < sorted.size(); ++k)
    if (sorted[k].x == sorted[k - 1].x && sorted[k].y == sorted[k - 1].y && sorted[k].z == sorted[k - 1].z)
      return true;
  return false;
}

}  // namespace capscatter
