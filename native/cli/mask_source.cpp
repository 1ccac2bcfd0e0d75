// mask_source.cpp — --slope, --altitude, --avoid, --attract, --exclude.
#include "mask_source.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "cli_util.h"

namespace capscatter_cli {

namespace {

// "A:B[:C]" from the right: the last one or two fields are numbers, the rest is `head` (a
// path, or empty when `with_head` is false).
std::vector<double> parse_numbers(const std::string& flag, const std::string& syntax,
                                  const std::string& text, bool with_head, size_t min_numbers,
                                  std::string& head) {
  std::vector<std::string> fields;
  size_t start = 0;
  for (size_t colon; (colon = text.find(':', start)) != std::string::npos; start = colon + 1)
    fields.push_back(text.substr(start, colon - start));
  fields.push_back(text.substr(start));
  const size_t max_numbers = min_numbers + 1;
  size_t count = std::min(max_numbers, fields.size() - (with_head ? 1 : 0));
  if (with_head) {
    // A path may hold colons: take as numbers only what parses, at least min_numbers.
    while (count > min_numbers) {
      try {
        parse_double(flag, fields[fields.size() - count]);
        break;
      } catch (const UsageError&) {
        --count;
      }
    }
  }
  if (count < min_numbers || (!with_head && fields.size() != count))
    throw UsageError(flag + " expects " + syntax + ", got '" + text + "'");
  head.clear();
  for (size_t i = 0; i + count < fields.size(); ++i) head += (i ? ":" : "") + fields[i];
  if (with_head && head.empty()) throw UsageError(flag + " needs a ZONE mesh file, got '" + text + "'");
  std::vector<double> out;
  for (size_t i = fields.size() - count; i < fields.size(); ++i) {
    const double v = parse_double(flag, fields[i]);
    if (!std::isfinite(v)) throw UsageError(flag + " needs finite numbers, got '" + text + "'");
    out.push_back(v);
  }
  return out;
}

Flag band_flag(const std::string& name, int32_t kind, std::string help, MaskSource& out) {
  return Flag{{name}, "LO:HI[:F]", std::move(help), [name, kind, &out](const std::string& text) {
                std::string head;
                const std::vector<double> v = parse_numbers(name, "LO:HI[:F]", text, false, 2, head);
                capscatter_mask m;
                capscatter_mask_defaults(&m);
                m.kind = kind;
                m.low = v[0];
                m.high = v[1];
                m.falloff = v.size() > 2 ? v[2] : 0.0;
                out.masks.push_back(m);
                out.zones.emplace_back();
              }};
}

Flag proximity_flag(const std::string& name, int32_t kind, std::string help, MaskSource& out) {
  return Flag{{name}, "ZONE:D[:F]", std::move(help), [name, kind, &out](const std::string& text) {
                std::string zone;
                const std::vector<double> v = parse_numbers(name, "ZONE:D[:F]", text, true, 1, zone);
                capscatter_mask m;
                capscatter_mask_defaults(&m);
                m.kind = kind;
                m.low = v[0];
                m.falloff = v.size() > 1 ? v[1] : 0.0;
                out.masks.push_back(m);
                out.zones.push_back(zone);
              }};
}

struct Zone {
  capscatter_zone* zone = nullptr;
  explicit Zone(const std::string& path) {
    const MeshArrays z = read_mesh(path, "");
    check_status(capscatter_zone_create(z.vertices.data(), int32_t(z.vertices.size() / 3),
                                        z.triangles.data(), int32_t(z.triangles.size() / 3),
                                        nullptr, 0, &zone),
                 "zone '" + path + "'");
  }
  ~Zone() { capscatter_zone_free(zone); }
};

struct Refined {
  capscatter_refined* r = nullptr;
  ~Refined() { capscatter_refined_free(r); }
};

// The arrays of a derived mesh (source_face: the input's, through the parents).
MeshArrays derived_arrays(const capscatter_refined* r, const MeshArrays& input,
                          std::vector<int32_t>* parent, std::vector<double>* corner_uv) {
  int32_t nv = 0, nt = 0;
  check_status(capscatter_refined_size(r, &nv, &nt));
  MeshArrays a;
  a.vertices.resize(3 * size_t(nv));
  a.triangles.resize(3 * size_t(nt));
  a.density.resize(nv);
  check_status(capscatter_refined_arrays(r, a.vertices.data(), a.triangles.data(), a.density.data()));
  std::vector<int32_t> p(nt);
  std::vector<double> uv(6 * size_t(nt));
  check_status(capscatter_refined_parents(r, p.data(), uv.data()));
  a.source_face.resize(nt);
  for (int32_t f = 0; f < nt; ++f) a.source_face[f] = input.source_face.empty() ? p[f] : input.source_face[p[f]];
  if (parent) *parent = std::move(p);
  if (corner_uv) *corner_uv = std::move(uv);
  return a;
}

}  // namespace

std::vector<std::string> MaskSource::zone_paths() const {
  std::vector<std::string> out;
  for (const std::string& z : zones)
    if (!z.empty()) out.push_back(z);
  if (!exclude_zone.empty()) out.push_back(exclude_zone);
  return out;
}

std::vector<Flag> mask_flags(MaskSource& out) {
  return {
      band_flag("--slope", CAPSCATTER_MASK_SLOPE,
                "slope mask: 1 where a face's normal is LO..HI degrees from +Z, linear to 0\n"
                "over F degrees outside (default 0); exact per face",
                out),
      band_flag("--altitude", CAPSCATTER_MASK_ALTITUDE,
                "altitude mask: 1 where z is in LO..HI, linear to 0 over F outside (default 0);\n"
                "per vertex, linear over each triangle",
                out),
      proximity_flag("--avoid", CAPSCATTER_MASK_AVOID,
                     "mask by the distance d to the mesh file ZONE: 0 for d < D, linear to 1\n"
                     "at D + F (default 0); per vertex",
                     out),
      proximity_flag("--attract", CAPSCATTER_MASK_ATTRACT, "the opposite of --avoid: 1 for d < D", out),
      Flag{{"--exclude"}, "ZONE:R[:H]",
           "no sample and no cell mass within R of the mesh file ZONE (exact: the\n"
           "triangles at the zone's boundary are refined to edges <= H, default a tenth\n"
           "of the mean spacing, and the density is lowered only for R <= d < R + 2H).\n"
           "face u v of the output then refer to the input mesh's triangles",
           [&out](const std::string& text) {
             std::string zone;
             const std::vector<double> v = parse_numbers("--exclude", "ZONE:R[:H]", text, true, 1, zone);
             out.exclude_zone = zone;
             out.exclude_distance = v[0];
             out.exclude_tolerance = v.size() > 1 ? v[1] : 0.0;
             if (v.size() > 1 && !(v[1] > 0)) throw UsageError("--exclude tolerance H must be > 0");
           }},
  };
}

MaskedMesh apply_masks(const MeshArrays& arrays, const std::string& path, const MaskSource& masks,
                       int64_t n, int threads) {
  MaskedMesh out;
  out.arrays = arrays;
  if (!masks.any()) return out;
  MeshHandle mesh(arrays, path);
  const size_t nt = arrays.triangles.size() / 3;
  std::vector<double> corner(3 * nt, 1.0);
  if (!arrays.density.empty())
    for (size_t c = 0; c < 3 * nt; ++c) corner[c] = arrays.density[arrays.triangles[c]];
  std::vector<double> factor(3 * nt);
  for (size_t k = 0; k < masks.masks.size(); ++k) {
    std::unique_ptr<Zone> zone;
    if (!masks.zones[k].empty()) zone = std::make_unique<Zone>(masks.zones[k]);
    check_status(capscatter_mask_evaluate(mesh.mesh, &masks.masks[k], zone ? zone->zone : nullptr,
                                          threads, factor.data()));
    for (size_t c = 0; c < 3 * nt; ++c) corner[c] *= factor[c];
  }
  // The split keeps the input's triangles (same order and corners): no parents to keep.
  Refined split;
  check_status(capscatter_split_corners(mesh.mesh, corner.data(), &split.r));
  out.arrays = derived_arrays(split.r, arrays, nullptr, nullptr);
  if (masks.exclude_zone.empty()) return out;
  MeshHandle masked(out.arrays, path);
  double tolerance = masks.exclude_tolerance;
  if (!(tolerance > 0)) {
    double area = 0;
    check_status(capscatter_mesh_measure(masked.mesh, &area, nullptr));
    tolerance = 0.1 * std::sqrt(2.0 * area / (std::sqrt(3.0) * double(std::max<int64_t>(n, 1))));
  }
  Zone zone(masks.exclude_zone);
  Refined refined;
  check_status(capscatter_exclusion_refine(masked.mesh, zone.zone, masks.exclude_distance, tolerance,
                                           threads, &refined.r),
               "--exclude");
  out.arrays = derived_arrays(refined.r, arrays, &out.parent, &out.corner_uv);
  return out;
}

void map_to_input(const MaskedMesh& mesh, std::vector<int32_t>& face, std::vector<double>& uv) {
  if (mesh.parent.empty()) return;
  for (size_t i = 0; i < face.size(); ++i) {
    const int32_t f = face[i];
    const double* c = &mesh.corner_uv[6 * size_t(f)];
    const double u = uv[2 * i], v = uv[2 * i + 1], w = 1 - u - v;
    uv[2 * i] = w * c[0] + u * c[2] + v * c[4];
    uv[2 * i + 1] = w * c[1] + u * c[3] + v * c[5];
    face[i] = mesh.parent[f];
  }
}

}  // namespace capscatter_cli
