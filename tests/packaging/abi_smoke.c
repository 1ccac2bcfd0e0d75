/* Loads libcapscatter.so by path with dlopen (its own dependencies resolved by the dynamic
 * loader as on a user's machine) and runs one small scatter through the C ABI: a 12 x 9 grid,
 * 40 samples, seed 5. Prints "abi <version>" and one line per sample with the positions in C99
 * hex floats (exact), or an error on stderr with exit status 1.
 *   abi_smoke /path/to/libcapscatter.so */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "capscatter.h"

#define LOAD(name) __typeof__(name)* p_##name = (__typeof__(name)*)dlsym(lib, #name); \
  if (!p_##name) { fprintf(stderr, "missing %s\n", #name); return 1; }

int main(int argc, char** argv) {
  if (argc != 2) { fprintf(stderr, "usage: abi_smoke LIB\n"); return 2; }
  void* lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 1; }
  LOAD(capscatter_abi_version) LOAD(capscatter_last_error) LOAD(capscatter_mesh_create)
  LOAD(capscatter_mesh_free) LOAD(capscatter_sampler_options_defaults) LOAD(capscatter_sample)
  LOAD(capscatter_result_count) LOAD(capscatter_result_samples) LOAD(capscatter_result_free)
  enum { NX = 12, NY = 9, NV = (NX + 1) * (NY + 1), NT = 2 * NX * NY, N = 40 };
  static double v[3 * NV];
  static int32_t t[3 * NT];
  for (int j = 0; j <= NY; ++j)
    for (int i = 0; i <= NX; ++i) {
      double* p = v + 3 * (j * (NX + 1) + i);
      p[0] = i / (double)NX; p[1] = 0.75 * j / NY; p[2] = 0.05 * ((i * j) % 3);
    }
  int k = 0;
  for (int j = 0; j < NY; ++j)
    for (int i = 0; i < NX; ++i) {
      int a = j * (NX + 1) + i, b = a + 1, c = a + NX + 2, d = a + NX + 1;
      int32_t q[6] = {a, b, c, a, c, d};
      for (int m = 0; m < 6; ++m) t[k++] = q[m];
    }
  capscatter_mesh* mesh = NULL;
  if (p_capscatter_mesh_create(v, NV, t, NT, NULL, &mesh) != 0) {
    fprintf(stderr, "mesh: %s\n", p_capscatter_last_error()); return 1;
  }
  capscatter_sampler_options opt;
  p_capscatter_sampler_options_defaults(&opt);
  opt.seed = 5;
  int32_t counts[1] = {N};
  capscatter_result* res = NULL;
  if (p_capscatter_sample(mesh, 1, counts, NULL, NULL, NULL, NULL, &opt, &res) != 0) {
    fprintf(stderr, "sample: %s\n", p_capscatter_last_error()); return 1;
  }
  int n = p_capscatter_result_count(res);
  double* pos = malloc(sizeof(double) * 3 * (size_t)n);
  if (!pos || n != N || p_capscatter_result_samples(res, pos, NULL, NULL, NULL, NULL, NULL, NULL,
                                                      NULL) != 0) {
    fprintf(stderr, "result: %d samples\n", n); return 1;
  }
  printf("abi %d\n", p_capscatter_abi_version());
  for (int i = 0; i < n; ++i) printf("%a %a %a\n", pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
  free(pos);
  p_capscatter_result_free(res);
  p_capscatter_mesh_free(mesh);
  return 0;
}
