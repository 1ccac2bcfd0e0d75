// metrics.h — quality metrics of any point set on a surface (capacity accuracy, blue noise).
//
// Definitions (the paper's section 5):
//  - cells are the restricted power cells of the sites with their weights (weights 0: restricted
//    Voronoi cells), masses m_i = integral of density over cell i (restricted_power_diagram.h);
//  - targets t_i: given, or equal t_i = M / n with M the total mass;
//  - relative capacity error e_i = (m_i - t_i) / t_i;  max_rel = max |e_i|,
//    rms_rel = sqrt(mean e_i^2), capacity_variance = (1 / M) sqrt(mean (m_i - t_i)^2) (Fig. 13);
//  - empty cells: m_i == 0 exactly (hidden sites, or cells that miss the surface);
//  - valence histogram: RRT valence (number of cells sharing a boundary of positive length) of
//    the non-empty cells, bin 15 collecting ">= 15";
//  - delta_min / delta_avg: minimum / mean Euclidean nearest-neighbour distance of the sites
//    divided by the hexagonal packing spacing sqrt(2 A / (sqrt(3) n)), A the total area (a
//    perfect hexagonal lattice of n points covering area A has delta_min = delta_avg = 1).
//    Both are 0 when n < 2 (undefined).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "base/vec3.h"
#include "diagram/restricted_power_diagram.h"
#include "geometry/surface_mesh.h"

namespace capscatter {

struct Metrics {
  int32_t n = 0;
  int32_t empty_cells = 0;
  double max_rel_capacity_error = 0;
  double rms_rel_capacity_error = 0;
  double capacity_variance = 0;
  double delta_min = 0;
  double delta_avg = 0;
  double hex_spacing = 0;                     // sqrt(2 A / (sqrt(3) n))
  std::array<int32_t, 16> valence_histogram{};  // non-empty cells by valence, 15 = ">= 15"

  // Per site, for pictures and tests.
  std::vector<double> mass;            // m_i
  std::vector<double> target;          // t_i
  std::vector<double> rel_error;       // (m_i - t_i) / t_i
  std::vector<int32_t> valence;        // RRT valence (0 for an empty cell)
  std::vector<double> nn_distance;     // Euclidean distance to the nearest other site
};

// Metrics from an already evaluated RPD of `sites` (so a caller holding one does not pay twice).
// targets: [n] > 0, or empty for equal targets. Throws Error(INVALID_ARGUMENT) on bad targets.
Metrics metrics_from_rpd(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                         const std::vector<double>& targets, const RpdResult& rpd, int threads);

// Evaluate the RPD of sites [n] with weights [n] (or empty: 0) and compute the metrics.
// Throws Error(INVALID_ARGUMENT) for n < 1, non-finite sites/weights, targets <= 0 or non-finite.
Metrics evaluate_metrics(const SurfaceMesh& mesh, const std::vector<Vec3>& sites,
                         const std::vector<double>& weights, const std::vector<double>& targets,
                         int threads);

}  // namespace capscatter
