// Euclidean-distance-transform sphere filling and sphere-union volumes (see sphere_fill.hpp).
#include "dem/shapes/sphere_fill.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace dem::shapes {

namespace {

/// Rows parallel to x through the centres of a square grid in the (y, z) plane:
/// row (j, k) passes through y = y0 + (j + 1/2) h, z = z0 + (k + 1/2) h.
struct RowGrid {
  double y0 = 0.0, z0 = 0.0, h = 1.0;
  int ny = 0, nz = 0;
  double y(int j) const { return y0 + (j + 0.5) * h; }
  double z(int k) const { return z0 + (k + 0.5) * h; }
};

using Interval = std::pair<double, double>;
using Intervals = std::vector<Interval>;  // sorted, disjoint

/// Where each row crosses the mesh, as (x, winding step) sorted by x; the winding step is +1 where
/// the row enters the solid (outward normal against +x) and -1 where it leaves.
std::vector<std::vector<std::pair<double, int>>> row_crossings(const TriangleMesh& mesh, const RowGrid& g) {
  std::vector<std::vector<std::pair<double, int>>> rows(static_cast<std::size_t>(g.ny) * g.nz);
  const auto& V = mesh.vertices;
  for (const auto& t : mesh.triangles) {
    const double ay = V[t[0]][1], az = V[t[0]][2];
    const double by = V[t[1]][1], bz = V[t[1]][2];
    const double cy = V[t[2]][1], cz = V[t[2]][2];
    // x component of the (unnormalised) normal = orientation of the triangle projected on (y, z).
    const double o = (by - ay) * (cz - az) - (bz - az) * (cy - ay);
    if (o == 0.0) continue;  // edge-on to the rows: its neighbours carry the crossing
    const double s = o > 0.0 ? 1.0 : -1.0;
    const int step = o > 0.0 ? -1 : +1;  // n_x > 0: the row leaves the solid here
    // Rows whose centre can lie in the triangle's (y, z) box (one extra row each side is harmless:
    // the point test rejects it); clamped in double before the cast, so no overflow.
    auto first_row = [&](double lo, double o0, int n) {
      return static_cast<int>(std::clamp(std::floor((lo - o0) / g.h - 0.5), 0.0, double(n)));
    };
    auto last_row = [&](double hi, double o0, int n) {
      return static_cast<int>(std::clamp(std::ceil((hi - o0) / g.h - 0.5), -1.0, double(n - 1)));
    };
    const int j0 = first_row(std::min({ay, by, cy}), g.y0, g.ny), j1 = last_row(std::max({ay, by, cy}), g.y0, g.ny);
    const int k0 = first_row(std::min({az, bz, cz}), g.z0, g.nz), k1 = last_row(std::max({az, bz, cz}), g.z0, g.nz);
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) {
        const double qy = g.y(j), qz = g.z(k);
        double w[3];  // w[e] for the edge opposite corner e, positive inside after the factor s
        bool inside = true;
        for (int e = 0; e < 3 && inside; ++e) {
          const int iu = t[(e + 1) % 3], iv = t[(e + 2) % 3];
          // Evaluate the edge function in canonical order (lower vertex index first), so that the
          // two triangles sharing this edge compute the same bits and a tie is seen by both.
          const int lo = std::min(iu, iv), hi = std::max(iu, iv);
          const double uy = V[lo][1], uz = V[lo][2], vy = V[hi][1], vz = V[hi][2];
          double f = (vy - uy) * (qz - uz) - (vz - uz) * (qy - uy);
          if (lo != iu) f = -f;
          f *= s;
          w[e] = f;
          if (f > 0.0) continue;
          if (f < 0.0) {
            inside = false;
            continue;
          }
          // On the edge: it belongs to the one triangle that runs along it, counter-clockwise,
          // with direction d satisfying d_y > 0 or (d_y == 0 and d_z > 0) (a top-left rule).
          const double dy = s * (V[iv][1] - V[iu][1]), dz = s * (V[iv][2] - V[iu][2]);
          inside = dy > 0.0 || (dy == 0.0 && dz > 0.0);
        }
        if (!inside) continue;
        const double sum = w[0] + w[1] + w[2];
        const double x = sum > 0.0 ? (w[0] * V[t[0]][0] + w[1] * V[t[1]][0] + w[2] * V[t[2]][0]) / sum
                                   : (V[t[0]][0] + V[t[1]][0] + V[t[2]][0]) / 3.0;
        rows[static_cast<std::size_t>(k) * g.ny + j].emplace_back(x, step);
      }
  }
  for (auto& r : rows) std::sort(r.begin(), r.end());
  return rows;
}

/// Intervals of a row where the winding number is not zero.
Intervals winding_intervals(const std::vector<std::pair<double, int>>& crossings) {
  Intervals out;
  int w = 0;
  double start = 0.0;
  for (const auto& c : crossings) {
    const int before = w;
    w += c.second;
    if (before == 0 && w != 0) start = c.first;
    if (before != 0 && w == 0 && c.first > start) out.emplace_back(start, c.first);
  }
  return out;
}

/// Union of the chords of `spheres` along the row through (y, z).
Intervals sphere_intervals(const std::vector<Sphere>& spheres, double y, double z, Intervals& scratch) {
  scratch.clear();
  for (const Sphere& s : spheres) {
    const double dy = y - s.centre[1], dz = z - s.centre[2];
    const double r2 = s.radius * s.radius - dy * dy - dz * dz;
    if (r2 <= 0.0) continue;
    const double half = std::sqrt(r2);
    scratch.emplace_back(s.centre[0] - half, s.centre[0] + half);
  }
  std::sort(scratch.begin(), scratch.end());
  Intervals out;
  for (const Interval& iv : scratch) {
    if (!out.empty() && iv.first <= out.back().second) out.back().second = std::max(out.back().second, iv.second);
    else out.push_back(iv);
  }
  return out;
}

double length(const Intervals& a) {
  double l = 0.0;
  for (const Interval& iv : a) l += iv.second - iv.first;
  return l;
}

double overlap_length(const Intervals& a, const Intervals& b) {
  double l = 0.0;
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const double lo = std::max(a[i].first, b[j].first), hi = std::min(a[i].second, b[j].second);
    if (hi > lo) l += hi - lo;
    (a[i].second < b[j].second ? i : j) += 1;
  }
  return l;
}

/// A square row grid covering the (y, z) box [ylo, yhi] x [zlo, zhi] with `rows` rows across the
/// larger extent.
RowGrid cover(double ylo, double yhi, double zlo, double zhi, int rows) {
  RowGrid g;
  g.h = std::max(yhi - ylo, zhi - zlo) / rows;
  g.ny = std::max(1, static_cast<int>(std::ceil((yhi - ylo) / g.h)));
  g.nz = std::max(1, static_cast<int>(std::ceil((zhi - zlo) / g.h)));
  g.y0 = 0.5 * (ylo + yhi) - 0.5 * g.ny * g.h;
  g.z0 = 0.5 * (zlo + zhi) - 0.5 * g.nz * g.h;
  return g;
}

void sphere_box(const std::vector<Sphere>& spheres, Vec3& lo, Vec3& hi) {
  lo = Vec3::Constant(INFINITY);
  hi = Vec3::Constant(-INFINITY);
  for (const Sphere& s : spheres) {
    lo = lo.cwiseMin(s.centre - Vec3::Constant(s.radius));
    hi = hi.cwiseMax(s.centre + Vec3::Constant(s.radius));
  }
}

/// Exact 1D squared distance transform of the sampled function f (Felzenszwalb & Huttenlocher):
/// d[q] = min_p (q - p)^2 + f[p], the lower envelope of parabolas rooted at (p, f[p]).
void edt_1d(const double* f, int n, double* d, int* v, double* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -INFINITY;
  z[1] = INFINITY;
  for (int q = 1; q < n; ++q) {
    // Intersection of the parabola of q with the rightmost one kept; drop kept parabolas that the
    // new one hides (z[0] = -inf ends the loop).
    double s = ((f[q] + double(q) * q) - (f[v[k]] + double(v[k]) * v[k])) / (2.0 * (q - v[k]));
    while (s <= z[k]) {
      --k;
      s = ((f[q] + double(q) * q) - (f[v[k]] + double(v[k]) * v[k])) / (2.0 * (q - v[k]));
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = INFINITY;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = q - v[k];
    d[q] = dq * dq + f[v[k]];
  }
}

/// Squared EDT (in voxel units) of the foreground `inside` on an nx x ny x nz grid, x fastest.
/// Background voxels get 0. The grid is padded, so every row holds background.
void squared_edt(const std::vector<char>& inside, const std::array<int, 3>& n, std::vector<double>& dist) {
  const int nx = n[0], ny = n[1], nz = n[2];
  const int nmax = std::max({nx, ny, nz});
  // A foreground voxel starts "infinitely" far: larger than any squared distance in the grid, and
  // small enough that (f + q^2) stays exact in double.
  const double far = 4.0 * (double(nx) * nx + double(ny) * ny + double(nz) * nz) + 1.0;
  dist.resize(inside.size());
  for (std::size_t i = 0; i < inside.size(); ++i) dist[i] = inside[i] ? far : 0.0;
  std::vector<double> f(nmax), d(nmax), z(nmax + 1);
  std::vector<int> v(nmax);
  const std::array<std::size_t, 3> stride = {1, std::size_t(nx), std::size_t(nx) * ny};
  for (int axis = 0; axis < 3; ++axis) {
    const int len = n[axis];
    const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;  // the two other axes
    for (int u = 0; u < n[a1]; ++u)
      for (int w = 0; w < n[a2]; ++w) {
        const std::size_t base = u * stride[a1] + w * stride[a2];
        for (int q = 0; q < len; ++q) f[q] = dist[base + q * stride[axis]];
        edt_1d(f.data(), len, d.data(), v.data(), z.data());
        for (int q = 0; q < len; ++q) dist[base + q * stride[axis]] = d[q];
      }
  }
}

}  // namespace

double sphere_union_volume(const std::vector<Sphere>& spheres, int rows) {
  if (spheres.empty() || rows < 1) return 0.0;
  Vec3 lo, hi;
  sphere_box(spheres, lo, hi);
  const RowGrid g = cover(lo[1], hi[1], lo[2], hi[2], rows);
  Intervals scratch;
  double sum = 0.0;
  for (int k = 0; k < g.nz; ++k) {
    double row_sum = 0.0;  // per-k partial sums keep the rounding error small
    for (int j = 0; j < g.ny; ++j) row_sum += length(sphere_intervals(spheres, g.y(j), g.z(k), scratch));
    sum += row_sum;
  }
  return sum * g.h * g.h;
}

FillComparison compare_fill(const std::vector<Sphere>& spheres, const TriangleMesh& mesh, int rows) {
  FillComparison c;
  if (rows < 1) return c;
  Vec3 lo, hi;
  sphere_box(spheres, lo, hi);
  for (const Vec3& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const RowGrid g = cover(lo[1], hi[1], lo[2], hi[2], rows);
  const auto crossings = row_crossings(mesh, g);
  Intervals scratch;
  double u = 0.0, m = 0.0, both = 0.0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j) {
      const Intervals a = sphere_intervals(spheres, g.y(j), g.z(k), scratch);
      const Intervals b = winding_intervals(crossings[static_cast<std::size_t>(k) * g.ny + j]);
      u += length(a);
      m += length(b);
      both += overlap_length(a, b);
    }
  const double cell = g.h * g.h;
  c.union_volume = u * cell;
  c.mesh_volume = m * cell;
  c.intersection_volume = both * cell;
  return c;
}

bool fill_with_spheres(const TriangleMesh& mesh, const SphereFillOptions& o, SphereFill& fill, std::string& why) {
  if (o.spheres < 1 || o.div < 1 || !(o.overlap >= 0.0 && o.overlap < 1.0) || !(o.r_min_fraction >= 0.0) ||
      o.volume_rows < 1) {
    why = "sphere fill: need spheres >= 1, div >= 1, 0 <= overlap < 1, r_min_fraction >= 0, volume_rows >= 1";
    return false;
  }
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    why = "sphere fill: empty mesh";
    return false;
  }
  fill = SphereFill();
  const MassProperties mp = mass_properties(mesh, 1.0);
  fill.mesh_volume = mp.volume;

  // 1. Voxelise.
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const Vec3& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Vec3 ext = hi - lo;
  const double h = ext.minCoeff() / o.div;
  if (!(h > 0.0)) {
    why = "sphere fill: the mesh is flat (a bounding-box edge has zero length)";
    return false;
  }
  constexpr int pad = 2;
  Vec3 origin;  // corner of the grid: voxel (i, j, k) has its centre at origin + (i + 1/2, ...) h
  for (int a = 0; a < 3; ++a) {
    fill.grid[a] = static_cast<int>(std::ceil(ext[a] / h)) + 2 * pad;
    origin[a] = 0.5 * (lo[a] + hi[a]) - 0.5 * fill.grid[a] * h;
  }
  fill.voxel_size = h;
  const int nx = fill.grid[0], ny = fill.grid[1], nz = fill.grid[2];
  RowGrid rows;
  rows.y0 = origin[1];
  rows.z0 = origin[2];
  rows.h = h;
  rows.ny = ny;
  rows.nz = nz;
  const auto crossings = row_crossings(mesh, rows);
  std::vector<char> inside(static_cast<std::size_t>(nx) * ny * nz, 0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) {
      const Intervals in = winding_intervals(crossings[static_cast<std::size_t>(k) * ny + j]);
      for (const Interval& iv : in) {
        // Voxel centres x_i = origin + (i + 1/2) h with iv.first <= x_i < iv.second.
        const int i0 = std::max(0, static_cast<int>(std::ceil((iv.first - origin[0]) / h - 0.5)));
        const int i1 = std::min(nx - 1, static_cast<int>(std::ceil((iv.second - origin[0]) / h - 0.5)) - 1);
        for (int i = i0; i <= i1; ++i) inside[(static_cast<std::size_t>(k) * ny + j) * nx + i] = 1;
      }
    }
  for (char c : inside) fill.inside_voxels += c;
  if (fill.inside_voxels == 0) {
    why = "sphere fill: no voxel centre inside the mesh (is it closed and outward oriented?)";
    return false;
  }

  // 2. Greedy spheres at the EDT maximum, carving each out.
  const Vec3 centroid_vox = (mp.centroid - origin) / h - Vec3::Constant(0.5);  // in voxel index units
  std::vector<double> dist;
  double first_radius = 0.0;
  for (int s = 0; s < o.spheres; ++s) {
    squared_edt(inside, fill.grid, dist);
    std::size_t best = 0;
    double best_d2 = 0.0, best_c2 = -1.0;
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          const std::size_t idx = (static_cast<std::size_t>(k) * ny + j) * nx + i;
          const double d2 = dist[idx];
          if (d2 < best_d2 || d2 == 0.0) continue;
          const double c2 = (Vec3(i, j, k) - centroid_vox).squaredNorm();
          if (d2 > best_d2 || c2 > best_c2) {  // equal distance: farthest from the centroid (CLUMP)
            best = idx;
            best_d2 = d2;
            best_c2 = c2;
          }
        }
    if (best_d2 == 0.0) break;  // everything carved
    const double r_vox = std::sqrt(best_d2);
    const double radius = r_vox * h;
    if (s == 0) first_radius = radius;
    if (radius < o.r_min_fraction * first_radius) break;
    const int bi = static_cast<int>(best % nx), bj = static_cast<int>((best / nx) % ny),
              bk = static_cast<int>(best / (static_cast<std::size_t>(nx) * ny));
    Sphere sph;
    sph.centre = origin + (Vec3(bi, bj, bk) + Vec3::Constant(0.5)) * h;
    sph.radius = radius;
    fill.spheres.push_back(sph);
    const double carve = (1.0 - o.overlap) * r_vox;
    const int reach = static_cast<int>(std::floor(carve));
    for (int k = std::max(0, bk - reach); k <= std::min(nz - 1, bk + reach); ++k)
      for (int j = std::max(0, bj - reach); j <= std::min(ny - 1, bj + reach); ++j)
        for (int i = std::max(0, bi - reach); i <= std::min(nx - 1, bi + reach); ++i) {
          const double d2 = double(i - bi) * (i - bi) + double(j - bj) * (j - bj) + double(k - bk) * (k - bk);
          if (d2 <= carve * carve) inside[(static_cast<std::size_t>(k) * ny + j) * nx + i] = 0;
        }
  }
  fill.inscribed_volume = sphere_union_volume(fill.spheres, o.volume_rows);
  if (!o.match_volume) return true;

  // 3. One common offset delta with union volume = mesh volume: bracket, then bisect.
  auto volume_at = [&](double delta) {
    std::vector<Sphere> s = fill.spheres;
    for (Sphere& x : s) x.radius += delta;
    return sphere_union_volume(s, o.volume_rows);
  };
  const double target = mp.volume;
  double smallest = INFINITY;
  for (const Sphere& x : fill.spheres) smallest = std::min(smallest, x.radius);
  double a = 0.0, b = 0.0;  // volume_at(a) <= target <= volume_at(b)
  if (fill.inscribed_volume < target) {
    for (double step = h; volume_at(b = a + step) < target; step *= 2.0) a = b;
  } else {
    for (double step = h; volume_at(a = std::max(b - step, -smallest)) > target && a > -smallest; step *= 2.0) b = a;
  }
  for (int it = 0; it < 60 && b - a > 1e-12 * h; ++it) {
    const double mid = 0.5 * (a + b);
    (volume_at(mid) < target ? a : b) = mid;
  }
  fill.dilation = 0.5 * (a + b);
  for (Sphere& x : fill.spheres) x.radius += fill.dilation;
  return true;
}

}  // namespace dem::shapes
