/*
 * The bed as bed preparation sees it: energies, surface, bulk and interior porosity.
 */
#include "dem/app/simulation.hpp"

#include "dem/app/track.hpp"
#include "dem/util/fixed_point.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace dem {

double Simulation::bed_volume_below(double top) const {
  // A track's bed: the trapezoid's cross-section along the section minus the sleepers (docs/track.md).
  if (opt_.track.enabled()) return track_profile(opt_, &walls_).bed_volume(top);
  const Vec3 lo = opt_.box.lo, hi = opt_.box.hi;
  return box_volume_minus_sleeper(lo, Vec3(hi.x(), hi.y(), std::max(lo.z(), top)));
}

std::vector<Eigen::AlignedBox3d> Simulation::sleeper_bounds() const {
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const Wall& w : walls_) {
    if (w.shape != phys::WallShape::Box) continue;
    const Vec3 e = w.q.toRotationMatrix().cwiseAbs() * w.half;  // half extents of the rotated box's bounds
    boxes.emplace_back(w.x - e, w.x + e);
  }
  return boxes;
}

double Simulation::box_volume_minus_sleeper(const Vec3& lo, const Vec3& hi) const {
  const Eigen::AlignedBox3d region(lo, hi);
  double v = (hi - lo).cwiseMax(0.0).prod();
  for (const Eigen::AlignedBox3d& b : sleeper_bounds())
    if (region.intersects(b)) v -= region.intersection(b).volume();
  return std::max(0.0, v);
}

PetscErrorCode Simulation::bed_report(BedReport& r, bool interior) {
  PetscFunctionBeginUser;
  EnergyStored e;
  PetscCall(stored_energy(e));
  r = BedReport{};
  r.kinetic = e.kinetic;
  const Vec3 g = opt_.time.gravity, lo = opt_.box.lo, hi = opt_.box.hi;
  // Exact sums: the rest test and the interior window (its inset) must not depend on the rank count.
  Fixed128 loc[3] = {0, 0, 0};  // potential, solid volume, radius sum
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    loc[0] += to_fixed(-bodies_.mass[i] * g.dot(bodies_.x[i] - lo), kReportFixedScale);
    if (clumps() && bodies_.shape[i] >= 0)
      loc[1] += to_fixed(shapes_[(std::size_t)bodies_.shape[i]].volume * std::pow(bodies_.scale[i], 3), kReportFixedScale);
    else
      loc[1] += to_fixed(4.0 / 3.0 * M_PI * std::pow(bodies_.radius[i], 3), kReportFixedScale);
    loc[2] += to_fixed(bodies_.radius[i], kReportFixedScale);
  }
  double glob[3];
  PetscCallMPI(allreduce_exact(comm_, loc, 3, kReportFixedScale, glob));
  r.potential = glob[0];
  r.solid_volume = glob[1];
  // The surface: columns of edge 2 x mean radius over the footprint, the highest top in each, averaged
  // over the columns that hold any stone (a single stone sticking out does not lift it).
  const double cell = n_global_ > 0 ? std::max(1e-6, 2.0 * glob[2] / (double)n_global_) : 1.0;
  const int nx = std::max(1, (int)std::floor((hi.x() - lo.x()) / cell)), ny = std::max(1, (int)std::floor((hi.y() - lo.y()) / cell));
  std::vector<double> top((std::size_t)nx * ny, -kInf);
  const BodyStore& S = rows();
  for (std::size_t k = 0; k < S.n_owned; ++k) {
    const int cx = std::min(nx - 1, std::max(0, (int)std::floor((S.x[k].x() - lo.x()) / (hi.x() - lo.x()) * nx)));
    const int cy = std::min(ny - 1, std::max(0, (int)std::floor((S.x[k].y() - lo.y()) / (hi.y() - lo.y()) * ny)));
    double& t = top[(std::size_t)cy * nx + cx];
    t = std::max(t, S.x[k].z() + S.radius[k]);
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, top.data(), (int)top.size(), MPI_DOUBLE, MPI_MAX, comm_));
  // Columns under the sleeper hold the ballast below it, not the bed surface: they are left out (the
  // bulk volume below subtracts the sleeper instead).
  const std::vector<Eigen::AlignedBox3d> sleeper = sleeper_bounds();
  r.sleeper_bottom = kNaN;
  for (const Eigen::AlignedBox3d& b : sleeper)
    r.sleeper_bottom = std::isnan(r.sleeper_bottom) ? b.min().z() : std::min(r.sleeper_bottom, b.min().z());
  double sum = 0.0;
  long long filled = 0;
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx) {
      const double t = top[(std::size_t)cy * nx + cx];
      if (!(t > -kInf)) continue;
      const double px = lo.x() + (cx + 0.5) * (hi.x() - lo.x()) / nx, py = lo.y() + (cy + 0.5) * (hi.y() - lo.y()) / ny;
      bool covered = false;
      for (const Eigen::AlignedBox3d& b : sleeper)
        covered = covered || (px > b.min().x() && px < b.max().x() && py > b.min().y() && py < b.max().y());
      if (covered) continue;
      sum += t;
      ++filled;
    }
  r.surface = filled ? sum / (double)filled : lo.z();
  r.bulk_volume = bed_volume_below(r.surface);
  r.porosity = r.bulk_volume > 0.0 ? 1.0 - r.solid_volume / r.bulk_volume : 0.0;
  // Interior window: one mean stone size in from the side walls, the floor, the surface and the
  // sleeper's faces.
  r.window_inset = n_global_ > 0 ? 2.0 * glob[2] / (double)n_global_ : 0.0;
  if (!interior || !(r.window_inset > 0.0)) PetscFunctionReturn(PETSC_SUCCESS);
  const double h = r.window_inset / 20.0;
  const Vec3 wlo(lo.x() + r.window_inset, lo.y() + r.window_inset, lo.z() + r.window_inset);
  const Vec3 span = Vec3(hi.x() - r.window_inset, hi.y() - r.window_inset, r.surface - r.window_inset) - wlo;
  if (span.minCoeff() <= 0.0) PetscFunctionReturn(PETSC_SUCCESS);
  std::array<long long, 3> n;
  for (int d = 0; d < 3; ++d) n[d] = (long long)std::floor(span[d] / h);
  // The sleeper grown by the inset, as ranges of grid points strictly inside it.
  struct PointRange {
    std::array<long long, 3> a, b;
    bool contains(long long ix, long long iy, long long iz) const {
      return ix >= a[0] && ix <= b[0] && iy >= a[1] && iy <= b[1] && iz >= a[2] && iz <= b[2];
    }
  };
  std::vector<PointRange> out;
  for (const Eigen::AlignedBox3d& s : sleeper) {
    PointRange q;
    for (int d = 0; d < 3; ++d) {
      q.a[d] = (long long)std::floor((s.min()[d] - r.window_inset - wlo[d]) / h - 0.5) + 1;
      q.b[d] = (long long)std::ceil((s.max()[d] + r.window_inset - wlo[d]) / h - 0.5) - 1;
    }
    out.push_back(q);
  }
  // Inside the first `k` ranges.
  auto excluded = [&out](long long ix, long long iy, long long iz, std::size_t k) {
    for (std::size_t i = 0; i < k; ++i)
      if (out[i].contains(ix, iy, iz)) return true;
    return false;
  };
  // Window volume: the grid points left outside the grown sleeper (every rank counts the same).
  long long points = n[0] * n[1] * n[2];
  for (std::size_t j = 0; j < out.size(); ++j) {
    std::array<long long, 3> a, b;
    for (int d = 0; d < 3; ++d) a[d] = std::max(0LL, out[j].a[d]), b[d] = std::min(n[d] - 1, out[j].b[d]);
    for (long long iz = a[2]; iz <= b[2]; ++iz)
      for (long long iy = a[1]; iy <= b[1]; ++iy)
        for (long long ix = a[0]; ix <= b[0]; ++ix)
          if (!excluded(ix, iy, iz, j)) --points;  // not counted by an earlier box already
  }
  long long solid = 0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const std::size_t r0 = clumps() ? (std::size_t)pebbles_.first[i] : i, r1 = clumps() ? (std::size_t)pebbles_.first[i + 1] : i + 1;
    std::array<long long, 3> a, b;  // grid points of the stone's bounding box, clipped to the window
    bool empty = false;
    for (int d = 0; d < 3; ++d) {
      double mn = kInf, mx = -kInf;
      for (std::size_t k = r0; k < r1; ++k) {
        mn = std::min(mn, S.x[k][d] - S.radius[k]);
        mx = std::max(mx, S.x[k][d] + S.radius[k]);
      }
      a[d] = std::max(0LL, (long long)std::ceil((mn - wlo[d]) / h - 0.5));
      b[d] = std::min(n[d] - 1, (long long)std::floor((mx - wlo[d]) / h - 0.5));
      empty = empty || a[d] > b[d];
    }
    if (empty) continue;
    for (long long iz = a[2]; iz <= b[2]; ++iz)
      for (long long iy = a[1]; iy <= b[1]; ++iy)
        for (long long ix = a[0]; ix <= b[0]; ++ix) {
          if (excluded(ix, iy, iz, out.size())) continue;
          const Vec3 p = wlo + h * Vec3(ix + 0.5, iy + 0.5, iz + 0.5);
          for (std::size_t k = r0; k < r1; ++k)
            if ((p - S.x[k]).squaredNorm() < S.radius[k] * S.radius[k]) {
              ++solid;
              break;
            }
        }
  }
  long long solid_all = 0;
  PetscCallMPI(MPI_Allreduce(&solid, &solid_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  r.window_solid = (double)solid_all * h * h * h;
  r.window_volume = (double)points * h * h * h;
  r.window_porosity = r.window_volume > 0.0 ? 1.0 - r.window_solid / r.window_volume : 0.0;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
