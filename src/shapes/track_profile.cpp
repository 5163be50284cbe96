#include "dem/shapes/track_profile.hpp"

#include "dem/shapes/stone_generator.hpp"

#include <algorithm>
#include <cmath>

namespace dem::shapes {

std::array<HalfSpace, 3> TrackProfile::faces() const {
  // A slope plane contains the crest edge (y = centre -+ crest_halfwidth, z = crest_height) and
  // falls `slope` outwards per unit of depth: its inward normal is (0, +-1, -slope) normalised.
  const double s = 1.0 / std::sqrt(1.0 + slope * slope);
  HalfSpace floor_face{Vec3(x0, centre_y, floor), Vec3::UnitZ()};
  HalfSpace low{Vec3(x0, centre_y - crest_halfwidth, crest_height), Vec3(0.0, s, -slope * s)};
  HalfSpace high{Vec3(x0, centre_y + crest_halfwidth, crest_height), Vec3(0.0, -s, -slope * s)};
  return {floor_face, low, high};
}

double TrackProfile::inside_distance(const Vec3& p) const {
  double d = INFINITY;
  for (const HalfSpace& h : faces()) d = std::min(d, h.distance(p));
  return d;
}

int TrackProfile::sleeper_at(double x) const {
  const double u = (x - x0) / spacing;  // sleeper k's footprint: |u - (k + 1/2)| <= width / (2 spacing)
  const int k = (int)std::floor(u);
  if (k < 0 || k >= sleepers) return -1;
  return std::abs(u - (k + 0.5)) * spacing <= 0.5 * sleeper_size.x() ? k : -1;
}

unsigned TrackProfile::region_of(const Vec3& p) const {
  if (std::abs(p.y() - centre_y) > 0.5 * sleeper_size.y()) return kTrackShoulder;
  const int k = sleeper_at(p.x());
  if (k >= 0 && p.z() < bottom_of(k)) return kTrackUnderSleeper;
  return kTrackCrib;
}

double TrackProfile::cross_section_area(double top) const {
  const double h = std::max(0.0, top - floor);
  // Width 2 (c + s (H - z)) integrated from the floor to floor + h.
  return 2.0 * h * (crest_halfwidth + slope * (crest_height - floor - 0.5 * h));
}

double TrackProfile::bed_volume(double top) const {
  double v = length() * cross_section_area(top);
  for (int k = 0; k < sleepers; ++k) v -= sleeper_size.x() * sleeper_size.y() * std::clamp(top - bottom_of(k), 0.0, sleeper_size.z());
  return std::max(0.0, v);
}

std::vector<Sphere> track_spheres(const TrackProfile& p, const TrackSphereOptions& o) {
  // Face-centred cubic sites: nearest neighbours at a = 2 r_max + gap never overlap, whatever the
  // offsets below; cubic cells of edge a sqrt(2) with four sites each.
  const double a = 2.0 * o.r_max + o.gap, edge = a * std::sqrt(2.0);
  static const double basis[4][3] = {{0.25, 0.25, 0.25}, {0.75, 0.75, 0.25}, {0.75, 0.25, 0.75}, {0.25, 0.75, 0.75}};
  const double y_lo = p.centre_y - p.toe_halfwidth(), y_hi = p.centre_y + p.toe_halfwidth();
  // Along the track the cells fill the section exactly (stretched a little: sites only move
  // apart), so the lattice is periodic there and a periodic section has no seam at its ends.
  const long nx = std::max(1L, (long)std::floor(p.length() / edge)), ny = (long)std::ceil((y_hi - y_lo) / edge);
  const double edge_x = p.length() / (double)nx;
  // Layers (edge / 2 apart) are aligned so that one of them, of r_max spheres, ends a gap below the
  // sleepers' underside: the sleepers start on the ballast. The lowest layer is the lowest one at
  // least r_max + gap above the floor.
  const double top_layer = p.sleeper_bottom - o.gap - o.r_max;
  const double lowest = p.floor + o.r_max + o.gap;
  const double z_first = top_layer - std::floor((top_layer - lowest) / (0.5 * edge)) * (0.5 * edge);
  const double z0 = z_first - 0.25 * edge;
  const long nz = (long)std::ceil((o.fill_top - z0) / edge);
  std::vector<Sphere> out;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i)
        for (int b = 0; b < 4; ++b) {
          SplitMix64 rng(o.seed * 0x9E3779B97F4A7C15ull ^ (std::uint64_t)(4 * ((k * ny + j) * nx + i) + b));
          const double r = rng.uniform(o.r_min, o.r_max);
          // A smaller sphere may move by its radius deficit (|offset| <= r_max - r: each axis by
          // 1/sqrt(3) of it) and still clear its neighbours, whatever their offsets.
          const double slack = (o.r_max - r) / std::sqrt(3.0);
          Vec3 c(p.x0 + (i + basis[b][0]) * edge_x, y_lo + (j + basis[b][1]) * edge, z0 + (k + basis[b][2]) * edge);
          for (int d = 0; d < 3; ++d) c[d] += rng.uniform(-slack, slack);
          if (p.inside_distance(c) < r + o.gap || c.z() + r > o.fill_top) continue;
          if (!o.periodic_x && (c.x() - r < p.x0 || c.x() + r > p.x0 + p.length())) continue;
          bool clear = true;
          for (int s = 0; s < p.sleepers && clear; ++s) {
            const Vec3 sc = p.sleeper_centre(s), h = 0.5 * p.sleeper_size;
            // The sleeper and the column above it.
            const Vec3 lo = sc - h, hi(sc.x() + h.x(), sc.y() + h.y(), INFINITY);
            double d2 = 0.0;
            for (int d = 0; d < 3; ++d) {
              const double e = std::max({lo[d] - c[d], 0.0, c[d] - hi[d]});
              d2 += e * e;
            }
            clear = d2 >= (r + o.gap) * (r + o.gap);
          }
          if (clear) out.push_back({c, r});
        }
  return out;
}

}  // namespace dem::shapes
