// Random convex ballast stones in the classes of spec §7 (see stone_generator.hpp).
#include "dem/shapes/stone_generator.hpp"

#include "dem/shapes/convex_hull.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dem::shapes {

namespace {

struct ClassRanges {
  double long_lo, long_hi;    // L/I
  double short_lo, short_hi;  // S/I
};

ClassRanges ranges(StoneClass c) {
  switch (c) {
    case StoneClass::Long: return {1.85, 2.60, 0.63, 0.90};
    case StoneClass::Flat: return {1.15, 1.75, 0.35, 0.57};
    case StoneClass::Cubic: break;
  }
  return {1.15, 1.75, 0.63, 0.90};
}

/// One attempt of steps 1-3; false if the hull is degenerate (cannot happen for n >= 4 random
/// points, but a false here only means "try the next attempt").
bool attempt(StoneClass c, SplitMix64& rng, const StoneShapeOptions& o, TriangleMesh& mesh) {
  const ClassRanges r = ranges(c);
  const double target_long = rng.uniform(r.long_lo, r.long_hi);
  const double target_short = rng.uniform(r.short_lo, r.short_hi);
  const int n = o.points_min + static_cast<int>(rng.uniform() * (o.points_max - o.points_min + 1));
  const double q = rng.uniform(3.0, 8.0);
  std::vector<Vec3> pts;
  pts.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double z = rng.uniform(-1.0, 1.0), phi = rng.uniform(0.0, 2.0 * M_PI);
    const double s = std::sqrt(1.0 - z * z);
    const Vec3 u(s * std::cos(phi), s * std::sin(phi), z);
    const double norm_q =
        std::pow(std::pow(std::abs(u[0]), q) + std::pow(std::abs(u[1]), q) + std::pow(std::abs(u[2]), q), 1.0 / q);
    const double jitter = rng.uniform(0.8, 1.2);
    pts.push_back(Vec3(target_long * u[0], u[1], target_short * u[2]) * (jitter / norm_q));
  }
  std::string why;
  TriangleMesh hull;
  if (!convex_hull(pts, hull, why)) return false;
  const MassProperties mp = mass_properties(hull, 1.0);
  if (!(mp.volume > 0.0)) return false;
  mesh = to_principal_frame(hull, mp);
  // Stretch each principal axis to its target extent (the longest principal extent becomes L, etc.).
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const Vec3& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Vec3 extent = hi - lo;
  std::array<int, 3> order = {0, 1, 2};  // axes by extent, descending
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return extent[a] > extent[b] || (extent[a] == extent[b] && a < b); });
  Vec3 stretch;
  stretch[order[0]] = target_long / extent[order[0]];
  stretch[order[1]] = 1.0 / extent[order[1]];
  stretch[order[2]] = target_short / extent[order[2]];
  for (Vec3& v : mesh.vertices) v = v.cwiseProduct(stretch);
  return true;
}

}  // namespace

double ellipsoid_deviation(const TriangleMesh& mesh, const MassProperties& mp) {
  const TriangleMesh m = to_principal_frame(mesh, mp);
  // Principal second moments C_kk from the principal moments of inertia J: J_0 = C_11 + C_22, etc.
  const Vec3 J = mp.principal_moments / (mp.mass / mp.volume);  // per unit density
  const double sum = J.sum();
  Vec3 semi;
  for (int k = 0; k < 3; ++k) semi[k] = std::sqrt(5.0 * (0.5 * sum - J[k]) / mp.volume);
  double outer = 0.0, inner = INFINITY;
  for (const Vec3& v : m.vertices) outer = std::max(outer, v.cwiseQuotient(semi).norm());
  for (const auto& t : m.triangles) {
    // The plane n.x = d becomes (n o semi).y = d in the scaled coordinates y = x / semi.
    const Vec3& a = m.vertices[t[0]];
    const Vec3 nrm = (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).normalized();
    inner = std::min(inner, nrm.dot(a) / nrm.cwiseProduct(semi).norm());
  }
  return outer / inner;
}

bool generate_stone(StoneClass shape_class, std::uint64_t seed, GeneratedStone& stone, std::string& why,
                    const StoneShapeOptions& options) {
  for (int k = 0; k < options.max_attempts; ++k) {
    // Stream of this (seed, class, attempt): independent of how many numbers earlier attempts drew.
    SplitMix64 mixer(seed);
    const std::uint64_t a = mixer.next();
    SplitMix64 rng(a ^ SplitMix64(0xA0761D6478BD642Full * (static_cast<std::uint64_t>(shape_class) + 1) +
                                  static_cast<std::uint64_t>(k)).next());
    TriangleMesh mesh;
    if (!attempt(shape_class, rng, options, mesh)) continue;
    MassProperties mp = mass_properties(mesh, 1.0);
    PrincipalDimensions dims = principal_dimensions(mesh, mp);
    // Normalise the intermediate dimension to exactly 1 and re-centre in the principal frame.
    for (Vec3& v : mesh.vertices) v /= dims.I;
    mp = mass_properties(mesh, 1.0);
    mesh = to_principal_frame(mesh, mp);
    mp = mass_properties(mesh, 1.0);
    dims = principal_dimensions(mesh, mp);
    const double psi = sphericity(mp.volume, mp.area);
    std::string invalid;
    if (classify_stone(dims.L, dims.S, dims.I) != shape_class) continue;
    if (psi < options.sphericity_min || psi > options.sphericity_max) continue;
    if (count_facets(mesh) < options.min_facets) continue;
    if (ellipsoid_deviation(mesh, mp) < options.min_ellipsoid_deviation) continue;
    if (!validate_mesh(mesh, invalid)) continue;
    stone.mesh = std::move(mesh);
    stone.mass = mp;
    stone.dims = dims;
    stone.sphericity = psi;
    stone.shape_class = shape_class;
    stone.attempts = k + 1;
    return true;
  }
  why = std::string("no ") + stone_class_name(shape_class) + " stone accepted in " +
        std::to_string(options.max_attempts) + " attempts (seed " + std::to_string(seed) + ")";
  return false;
}

}  // namespace dem::shapes
