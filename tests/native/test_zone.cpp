// test_zone.cpp — distances to a zone, exclusion by refinement, masks and corner splitting
// (C++ and C ABI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.h"
#include "capscatter.h"
#include "geometry/corner_split.h"
#include "geometry/density_masks.h"
#include "geometry/distance_field.h"
#include "geometry/exclusion_refinement.h"
#include "geometry/surface_projection.h"
#include "test_meshes.h"

using namespace capscatter;
using capscatter_test::grid_square;

namespace {
// Zone: one triangle, one loose edge, one isolated point.
DistanceField mixed_zone() {
  const double v[] = {0, 0, 0, 1, 0, 0, 0, 1, 0,  5, 0, 0, 6, 0, 0,  0, 0, 9};
  const int32_t t[] = {0, 1, 2};
  const int32_t e[] = {3, 4};
  return DistanceField(v, 6, t, 1, e, 1);
}

double distance_to_point(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  double u, v;
  closest_point_on_triangle(p, a, b, c, u, v);
  return norm(p - ((1 - u - v) * a + u * b + v * c));
}
}  // namespace

TEST(DistanceField, TrianglesSegmentsAndPoints) {
  const DistanceField zone = mixed_zone();
  EXPECT_DOUBLE_EQ(zone.distance({0.25, 0.25, 2}), 2.0);        // above the triangle
  EXPECT_DOUBLE_EQ(zone.distance({5.5, 3, 0}), 3.0);            // beside the segment
  EXPECT_DOUBLE_EQ(zone.distance({0, 0, 8.5}), 0.5);            // near the point
  EXPECT_DOUBLE_EQ(zone.distance({-3, -4, 0}), 5.0);            // the triangle's corner
  const std::vector<Vec3> q = {{0.25, 0.25, 2}, {5.5, 3, 0}};
  const std::vector<double> d = zone.distances(q, 2);
  EXPECT_DOUBLE_EQ(d[0], 2.0);
  EXPECT_DOUBLE_EQ(d[1], 3.0);
}

TEST(DistanceField, DegenerateTrianglesCountAsEdges) {
  const double v[] = {0, 0, 0, 2, 0, 0, 1, 0, 0};  // collinear: the segment [0, 2] on x
  const int32_t t[] = {0, 1, 2};
  const DistanceField zone(v, 3, t, 1, nullptr, 0);
  EXPECT_DOUBLE_EQ(zone.distance({1.5, 1, 0}), 1.0);
}

TEST(DistanceField, BadInputIsAnError) {
  const double v[] = {0, 0, 0, NAN, 0, 0};
  const int32_t e[] = {0, 2};
  EXPECT_THROW({ DistanceField z(v, 0, nullptr, 0, nullptr, 0); }, Error);
  EXPECT_THROW({ DistanceField z(v, 2, nullptr, 0, nullptr, 0); }, Error);
  EXPECT_THROW({ DistanceField z(v, 1, nullptr, 0, e, 1); }, Error);
}

// Exclusion around a point 0.05 above a coarse square (its triangles are much larger than the
// zone): no triangle that keeps density comes within r of the point anywhere, the density is
// unchanged from r + 2 tolerance on, and the result is the same for 1 and 2 threads.
TEST(Exclusion, NoDensityWithinTheDistanceAndThinBand) {
  const capscatter_test::Arrays a = grid_square(2);
  const SurfaceMesh mesh = make_surface_mesh(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr);
  const Vec3 centre{0.4, 0.45, 0.05};
  const double pv[] = {centre.x, centre.y, centre.z};
  const DistanceField zone(pv, 1, nullptr, 0, nullptr, 0);
  const double r = 0.2, tol = 0.01;
  const DerivedMesh m = exclude_zone(mesh, zone, r, tol, 2);
  ASSERT_GT(m.faces.size(), mesh.faces.size());
  double kept_area = 0;
  for (const auto& f : m.faces) {
    const Vec3 &x = m.vertices[f[0]], &y = m.vertices[f[1]], &z = m.vertices[f[2]];
    const bool massive = m.density[f[0]] > 0 || m.density[f[1]] > 0 || m.density[f[2]] > 0;
    const double dist = distance_to_point(centre, x, y, z);
    if (massive) {
      EXPECT_GE(dist, r);
      kept_area += 0.5 * norm(cross(y - x, z - x));
    }
    if (dist >= r + 2 * tol)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(m.density[f[k]], 1.0);
  }
  // The excluded disk has radius sqrt(r^2 - h^2); the band adds at most 2 tol around it.
  const double disk = std::sqrt(r * r - centre.z * centre.z);
  EXPECT_LT(kept_area, 1.0 - M_PI * disk * disk);
  EXPECT_GT(kept_area, 1.0 - M_PI * (disk + 2 * tol) * (disk + 2 * tol));
  const DerivedMesh m1 = exclude_zone(mesh, zone, r, tol, 1);
  EXPECT_EQ(m1.faces, m.faces);
  EXPECT_EQ(m1.density, m.density);
}

TEST(Exclusion, TooFineIsAnError) {
  const capscatter_test::Arrays a = grid_square(2);
  const SurfaceMesh mesh = make_surface_mesh(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr);
  const double pv[] = {0.5, 0.5, 0};
  const DistanceField zone(pv, 1, nullptr, 0, nullptr, 0);
  try {
    exclude_zone(mesh, zone, 0.2, 1e-6, 1, 2000);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("raise the tolerance"), std::string::npos);
  }
}

TEST(Exclusion, MidpointsKeepTheLinearDensity) {
  const capscatter_test::Arrays a = grid_square(1);
  const std::vector<double> rho = {0.0, 1.0, 1.0, 2.0};  // rho = x + y
  const SurfaceMesh mesh = make_surface_mesh(a.V.data(), a.nv(), a.F.data(), a.nt(), rho.data());
  const double pv[] = {5, 5, 0};
  const DistanceField zone(pv, 1, nullptr, 0, nullptr, 0);
  const DerivedMesh m = exclude_zone(mesh, zone, 6.5, 0.3, 1);  // the band crosses the square
  for (size_t v = 0; v < m.vertices.size(); ++v)
    if (m.density[v] > 0) EXPECT_DOUBLE_EQ(m.density[v], m.vertices[v].x + m.vertices[v].y);
}

TEST(Exclusion, CApiRoundTripAndErrors) {
  const capscatter_test::Arrays a = grid_square(2);
  capscatter_mesh* mesh = nullptr;
  ASSERT_EQ(capscatter_mesh_create(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr, &mesh),
            CAPSCATTER_OK);
  const double pv[] = {0.5, 0.5, 0};
  capscatter_zone* zone = nullptr;
  ASSERT_EQ(capscatter_zone_create(pv, 1, nullptr, 0, nullptr, 0, &zone), CAPSCATTER_OK);
  double d = -1;
  const double q[] = {0.5, 0.5, 3};
  ASSERT_EQ(capscatter_zone_distance(zone, q, 1, 0, &d), CAPSCATTER_OK);
  EXPECT_DOUBLE_EQ(d, 3.0);
  capscatter_refined* refined = nullptr;
  EXPECT_EQ(capscatter_exclusion_refine(mesh, zone, -1.0, 0.1, 0, &refined),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(refined, nullptr);
  EXPECT_EQ(capscatter_exclusion_refine(mesh, zone, 0.2, 0.0, 0, &refined),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(capscatter_last_error()).find("tolerance"), std::string::npos);
  ASSERT_EQ(capscatter_exclusion_refine(mesh, zone, 0.2, 0.05, 0, &refined), CAPSCATTER_OK);
  int32_t nv = 0, nt = 0;
  ASSERT_EQ(capscatter_refined_size(refined, &nv, &nt), CAPSCATTER_OK);
  EXPECT_GT(nt, a.nt());
  std::vector<double> V(3 * size_t(nv)), rho(nv);
  std::vector<int32_t> F(3 * size_t(nt));
  ASSERT_EQ(capscatter_refined_arrays(refined, V.data(), F.data(), rho.data()), CAPSCATTER_OK);
  for (int32_t v = 0; v < nv; ++v)
    if (std::hypot(V[3 * v] - 0.5, V[3 * v + 1] - 0.5) < 0.2) EXPECT_EQ(rho[v], 0.0);
  capscatter_refined_free(refined);
  capscatter_zone_free(zone);
  capscatter_mesh_free(mesh);
}

TEST(Exclusion, ParentsMapBackToTheInputTriangles) {
  const capscatter_test::Arrays a = grid_square(2);
  const SurfaceMesh mesh = make_surface_mesh(a.V.data(), a.nv(), a.F.data(), a.nt(), nullptr);
  const double pv[] = {0.3, 0.6, 0};
  const DistanceField zone(pv, 1, nullptr, 0, nullptr, 0);
  const DerivedMesh m = exclude_zone(mesh, zone, 0.2, 0.02, 1);
  ASSERT_EQ(m.parent.size(), m.faces.size());
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    const Vec3 p = (1.0 / 3.0) * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]);
    const auto uv = parent_barycentric(m, int32_t(f), 1.0 / 3.0, 1.0 / 3.0);
    const auto& q = mesh.faces[m.parent[f]];
    const Vec3 back = (1 - uv[0] - uv[1]) * mesh.vertices[q[0]] + uv[0] * mesh.vertices[q[1]] +
                      uv[1] * mesh.vertices[q[2]];
    EXPECT_LT(norm(back - p), 1e-14);
  }
}

TEST(Masks, SlopeAltitudeAndProximityPerCorner) {
  // Two triangles: one flat at z = 0, one at 45 degrees (rising along x from x = 1).
  const double v[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 2, 0, 1};
  const int32_t t[] = {0, 1, 2, 1, 4, 3};
  const SurfaceMesh mesh = make_surface_mesh(v, 5, t, 2, nullptr);
  DensityMask slope{kMaskSlope, 0, 30, 0, 0};
  auto s = mask_corner_values(mesh, slope, nullptr, 1);
  EXPECT_EQ(s[0], (std::array<double, 3>{1, 1, 1}));
  EXPECT_EQ(s[1], (std::array<double, 3>{0, 0, 0}));
  slope.falloff = 30;
  EXPECT_DOUBLE_EQ(mask_corner_values(mesh, slope, nullptr, 1)[1][0], 0.5);
  const DensityMask altitude{kMaskAltitude, 0.5, 10, 0, 0.25};  // z + 0.25 in [0.5, 10]
  const auto h = mask_corner_values(mesh, altitude, nullptr, 1);
  EXPECT_EQ(h[1], (std::array<double, 3>{0, 1, 0}));
  const double pv[] = {0, 0, 0};
  const DistanceField zone(pv, 1, nullptr, 0, nullptr, 0);
  const DensityMask avoid{kMaskAvoid, 1.0, 0, 0.5, 0};
  const auto d = mask_corner_values(mesh, avoid, &zone, 1);
  EXPECT_EQ(d[0][0], 0.0);                                   // at the point
  EXPECT_DOUBLE_EQ(d[0][1], 0.0);                            // d = 1: the start of the ramp
  EXPECT_DOUBLE_EQ(d[1][2], std::clamp((std::sqrt(2.0) - 1) / 0.5, 0.0, 1.0));
  const DensityMask attract{kMaskAttract, 1.0, 0, 0.5, 0};
  EXPECT_DOUBLE_EQ(mask_corner_values(mesh, attract, &zone, 1)[1][2], 1 - d[1][2]);
  EXPECT_THROW(mask_corner_values(mesh, avoid, nullptr, 1), Error);
  EXPECT_THROW(check_mask(DensityMask{kMaskSlope, 40, 30, 0, 0}), Error);
  EXPECT_THROW(check_mask(DensityMask{kMaskSlope, 0, 190, 0, 0}), Error);
  EXPECT_THROW(check_mask(DensityMask{kMaskAvoid, -1, 0, 0, 0}), Error);
  EXPECT_THROW(check_mask(DensityMask{7, 0, 0, 0, 0}), Error);
}

TEST(Masks, SplitCornersCarriesCornerValuesExactly) {
  const std::vector<Vec3> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {5, 5, 5}};
  const std::vector<std::array<int32_t, 3>> f = {{0, 1, 2}, {1, 3, 2}};
  const std::vector<std::array<double, 3>> c = {{1, 1, 1}, {0.5, 0.25, 1}};
  const DerivedMesh m = split_corners(v, f, c);
  ASSERT_EQ(m.vertices.size(), 6u);      // vertex 1 gets a copy for its value 0.5
  for (size_t t = 0; t < f.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(m.density[m.faces[t][k]], c[t][k]);
      EXPECT_EQ(m.vertices[m.faces[t][k]].x, v[f[t][k]].x);
    }
  EXPECT_EQ(m.density[4], 0.0);          // unused
  const DerivedMesh same = split_corners(v, f, {{1, 1, 1}, {1, 1, 1}});
  EXPECT_EQ(same.faces, f);
  EXPECT_EQ(same.vertices.size(), v.size());
}
