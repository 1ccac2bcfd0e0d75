// test_capi.cpp — the C ABI: status codes and messages for bad input, never a crash, and the
// Hessian export.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "capscatter.h"
#include "test_meshes.h"

using namespace capscatter_test;

namespace {

int create(const Arrays& a, const double* rho, capscatter_mesh** m) {
  return capscatter_mesh_create(a.V.data(), a.nv(), a.F.data(), a.nt(), rho, m);
}

void expect_mesh_error(const Arrays& a, const double* rho, int status, const char* needle) {
  capscatter_mesh* m = reinterpret_cast<capscatter_mesh*>(0x1);
  EXPECT_EQ(create(a, rho, &m), status);
  EXPECT_EQ(m, nullptr);
  EXPECT_NE(std::string(capscatter_last_error()).find(needle), std::string::npos)
      << capscatter_last_error();
}

}  // namespace

TEST(CApi, Version) {
  EXPECT_EQ(capscatter_abi_version(), CAPSCATTER_ABI_VERSION);
  EXPECT_STREQ(capscatter_version(), "0.1.0");
}

TEST(CApi, BadMeshesGetCodesAndMessages) {
  Arrays a = grid_square(2);
  Arrays nan = a;
  nan.V[4] = NAN;
  expect_mesh_error(nan, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "non-finite");
  Arrays inf = a;
  inf.V[0] = INFINITY;
  expect_mesh_error(inf, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "non-finite");
  Arrays oob = a;
  oob.F[5] = 99;
  expect_mesh_error(oob, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "out of range");
  oob.F[5] = -1;
  expect_mesh_error(oob, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "out of range");
  Arrays empty = a;
  empty.F.clear();
  expect_mesh_error(empty, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "no triangles");
  Arrays flat = a;
  for (int v = 0; v < flat.nv(); ++v) flat.V[3 * v + 1] = 0;  // every triangle collapses
  expect_mesh_error(flat, nullptr, CAPSCATTER_ERROR_INVALID_MESH, "zero total area");
  std::vector<double> rho(a.nv(), 1.0);
  rho[3] = -0.5;
  expect_mesh_error(a, rho.data(), CAPSCATTER_ERROR_INVALID_MESH, "negative");
  rho[3] = NAN;
  expect_mesh_error(a, rho.data(), CAPSCATTER_ERROR_INVALID_MESH, "not finite");
  std::vector<double> zero(a.nv(), 0.0);
  expect_mesh_error(a, zero.data(), CAPSCATTER_ERROR_ZERO_MASS, "zero everywhere");
  EXPECT_EQ(capscatter_mesh_create(nullptr, 3, a.F.data(), 1, nullptr, nullptr),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
}

TEST(CApi, EvaluateValidatesItsArguments) {
  const Arrays a = grid_square(2);
  capscatter_mesh* m = nullptr;
  ASSERT_EQ(create(a, nullptr, &m), CAPSCATTER_OK);
  double area = 0, mass = 0;
  EXPECT_EQ(capscatter_mesh_measure(m, &area, &mass), CAPSCATTER_OK);
  EXPECT_NEAR(area, 1.0, 1e-15);
  std::vector<double> x = {0.25, 0.5, 0, 0.75, 0.5, 0};
  std::vector<double> masses(2, -1.0);
  EXPECT_EQ(capscatter_rpd_evaluate(m, x.data(), nullptr, 0, nullptr, masses.data(), nullptr, nullptr, nullptr),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(capscatter_rpd_evaluate(nullptr, x.data(), nullptr, 2, nullptr, masses.data(), nullptr, nullptr, nullptr),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(masses[0], -1.0);  // nothing written on failure
  capscatter_rpd_options bad;
  capscatter_rpd_options_defaults(&bad);
  bad.struct_size = 1000;
  EXPECT_EQ(capscatter_rpd_evaluate(m, x.data(), nullptr, 2, &bad, masses.data(), nullptr, nullptr, nullptr),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(capscatter_last_error()).find("struct_size"), std::string::npos);
  x[3] = NAN;
  EXPECT_EQ(capscatter_rpd_evaluate(m, x.data(), nullptr, 2, nullptr, masses.data(), nullptr, nullptr, nullptr),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  x[3] = 0.75;
  double energy = -1;
  std::vector<double> c(6);
  std::vector<int32_t> val(2);
  EXPECT_EQ(capscatter_rpd_evaluate(m, x.data(), nullptr, 2, nullptr, masses.data(), c.data(), val.data(), &energy),
            CAPSCATTER_OK);
  EXPECT_STREQ(capscatter_last_error(), "");
  EXPECT_NEAR(masses[0], 0.5, 1e-15);
  EXPECT_NEAR(c[0], 0.25, 1e-15);
  EXPECT_EQ(val[0], 1);
  // Energy of two half-squares about their centres: 2 * (1/2)(1/4 + 1)/12 ... = (0.25+1)/12 * 1/2 * 2
  EXPECT_NEAR(energy, (0.25 + 1.0) / 12.0, 1e-15);
  capscatter_mesh_free(m);
}

TEST(CApi, HessianPairs) {
  const Arrays a = grid_square(2);
  capscatter_mesh* m = nullptr;
  ASSERT_EQ(create(a, nullptr, &m), CAPSCATTER_OK);
  // Two sites 0.5 apart on a unit square: boundary length 1, c = 1 / (2 * 0.5) = 1.
  std::vector<double> x = {0.25, 0.5, 0, 0.75, 0.5, 0};
  int64_t n_pairs = 0;
  ASSERT_EQ(capscatter_rpd_hessian(m, x.data(), nullptr, 2, nullptr, &n_pairs, nullptr, nullptr), CAPSCATTER_OK);
  ASSERT_EQ(n_pairs, 1);
  int32_t pairs[2];
  double values[1];
  int64_t too_small = 0;
  EXPECT_EQ(capscatter_rpd_hessian(m, x.data(), nullptr, 2, nullptr, &too_small, pairs, values),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(too_small, 1);  // the count needed
  ASSERT_EQ(capscatter_rpd_hessian(m, x.data(), nullptr, 2, nullptr, &n_pairs, pairs, values), CAPSCATTER_OK);
  EXPECT_EQ(pairs[0], 0);
  EXPECT_EQ(pairs[1], 1);
  EXPECT_NEAR(values[0], 1.0, 1e-14);
  capscatter_mesh_free(m);
}

TEST(CApi, LastErrorIsPerThread) {
  const Arrays a = grid_square(1);
  Arrays nan = a;
  nan.V[0] = NAN;
  capscatter_mesh* m = nullptr;
  EXPECT_NE(create(nan, nullptr, &m), CAPSCATTER_OK);
  std::string other;
  std::thread t([&] { other = capscatter_last_error(); });
  t.join();
  EXPECT_EQ(other, "");
  EXPECT_NE(std::string(capscatter_last_error()), "");
}

// A located warm start (capscatter_sample_located) keeps the layout exactly; its extra arrays
// are checked.
TEST(CApi, LocatedWarmStart) {
  const Arrays a = grid_square(4);
  capscatter_mesh* m = nullptr;
  ASSERT_EQ(create(a, nullptr, &m), CAPSCATTER_OK);
  const int32_t counts[1] = {6};
  capscatter_result* r = nullptr;
  ASSERT_EQ(capscatter_sample(m, 1, counts, nullptr, nullptr, nullptr, nullptr, nullptr, &r), CAPSCATTER_OK)
      << capscatter_last_error();
  std::vector<double> pos(18), uv(12), w(6);
  std::vector<int32_t> faces(6);
  ASSERT_EQ(capscatter_result_samples(r, pos.data(), nullptr, w.data(), nullptr, nullptr, nullptr, faces.data(), uv.data()),
            CAPSCATTER_OK);
  capscatter_result_free(r);
  r = reinterpret_cast<capscatter_result*>(0x1);
  EXPECT_EQ(capscatter_sample_located(m, 1, counts, nullptr, pos.data(), w.data(), nullptr, faces.data(), nullptr,
                                      nullptr, &r),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(r, nullptr);
  EXPECT_NE(std::string(capscatter_last_error()).find("init_barycentric"), std::string::npos);
  EXPECT_EQ(capscatter_sample_located(m, 1, counts, nullptr, nullptr, nullptr, nullptr, faces.data(), uv.data(),
                                      nullptr, &r),
            CAPSCATTER_ERROR_INVALID_ARGUMENT);  // without init_positions
  ASSERT_EQ(capscatter_sample_located(m, 1, counts, nullptr, pos.data(), w.data(), nullptr, faces.data(), uv.data(),
                                      nullptr, &r),
            CAPSCATTER_OK)
      << capscatter_last_error();
  std::vector<double> pos2(18);
  ASSERT_EQ(capscatter_result_samples(r, pos2.data(), nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            CAPSCATTER_OK);
  EXPECT_EQ(pos, pos2);  // the layout kept exactly
  capscatter_result_free(r);
  capscatter_mesh_free(m);
}
