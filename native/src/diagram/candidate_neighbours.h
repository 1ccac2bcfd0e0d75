// candidate_neighbours.h — neighbour rows of weighted sites found without a triangulation.
//
// The power cell of site i meets the ball B(x_i, R) only where some site j beats i, and a site
// can beat i at a point p with |p - x_i| <= R only if (Levy's security radius, with weights)
//     |x_j - x_i| < R + sqrt(max(0, R^2 + w_j - w_i)).
// So if the restricted cell of i, clipped by the sites of its row, lies within R_i of x_i, the
// row holds every site that cuts it and the clipped cell is the exact one; the RPD checks that
// afterwards from each cell's reach (restricted_power_diagram.cpp). Unlike the 3D regular
// triangulation, whose conflict zones grow large and thin for sites on a nearly flat surface,
// the work here is a kd-tree search per site and does not depend on how flat the surface is.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "base/buffer.h"
#include "base/vec3.h"
#include "diagram/power_triangulation.h"

namespace capscatter {

// A kd-tree over the sites whose nodes bound the weights below them (it keeps its own copy of
// both; queries are const and may run in parallel).
class WeightedSiteTree {
 public:
  WeightedSiteTree(const std::vector<Vec3>& sites, const std::vector<double>& weights);

  // New weights for the same sites (the tree's shape depends on the sites only).
  void set_weights(const std::vector<double>& weights);
  bool has_sites(const std::vector<Vec3>& sites) const;

  // Every site once, in the order of the tree's leaves: sites close in space are close in it,
  // so queries made in this order touch the tree's memory coherently.
  const Buffer<int32_t>& leaf_order() const { return order_; }

  // Distance from x_i to its k-th nearest other site (+inf when there are not k others).
  double kth_neighbour_distance(int32_t i, int k) const;

  // The site of least power distance |p - x_j|^2 - w_j to p (the smallest index among equals);
  // `guess` (a site, or -1) only speeds the search up.
  int32_t power_nearest(const Vec3& p, int32_t guess) const;

  // Appends to `row` (unsorted) every site j != i with |x_j - x_i| within the bound above for
  // radius R (with a relative margin of 1e-9 for rounding).
  void candidates(int32_t i, double radius, Buffer<int32_t>& row) const;

 private:
  struct Node {
    Vec3 lo, hi;
    double max_weight;
    int32_t begin, end;   // range of order_
    int32_t child[2];     // -1 for a leaf
  };
  int32_t build(int32_t begin, int32_t end);
  double weight(int32_t i) const { return weights_.empty() ? 0.0 : weights_[i]; }

  void bound_weights();

  std::vector<Vec3> sites_;
  std::vector<double> weights_;
  Buffer<int32_t> order_;
  Buffer<Node> nodes_;
};

// What evaluations with the same sites share (Newton steps change only the weights): the site
// tree and each site's first radius. Owned by a PowerTriangulationCache.
struct CandidateState {
  std::unique_ptr<WeightedSiteTree> tree;
  Buffer<double> first_radius;
};

// Rows for the RPD: site i's row holds its candidates for radius[i] (WeightedSiteTree) and every
// site whose candidates hold i (rows are symmetric, sorted increasingly), in the layout of a
// PowerTriangulation (no site hidden; Morton order for the owner search's start). Deterministic
// for any thread count.
void build_candidate_rows(const std::vector<Vec3>& sites, const WeightedSiteTree& tree,
                          const Buffer<double>& radius, int threads, PowerTriangulation& rows);

// Whether two sites coincide (the candidate rows cannot separate their cells; the regular
// triangulation hides one of them).
bool has_coincident_sites(const std::vector<Vec3>& sites);

}  // namespace capscatter
