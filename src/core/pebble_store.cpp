#include "dem/core/pebble_store.hpp"

#include <algorithm>

namespace dem {

void PebbleStore::build(const BodyStore& b, const ShapeTable& shapes) {
  const std::size_t nb = b.size();
  first.assign(nb + 1, 0);
  for (std::size_t i = 0; i < nb; ++i)
    first[i + 1] = first[i] + (b.shape[i] < 0 ? 1 : (std::int32_t)shapes[(std::size_t)b.shape[i]].center.size());
  const std::size_t n = (std::size_t)first[nb];
  rows.clear_ghosts();
  rows.n_owned = 0;
  rows.resize(0);
  rows.reserve(n);
  rows.resize(n);
  rows.n_owned = (std::size_t)first[b.n_owned];
  body.resize(n);
  offset.resize(n);
  particle_radius.resize(n);
  for (std::size_t i = 0; i < nb; ++i) {
    const ClumpShape* s = b.shape[i] < 0 ? nullptr : &shapes[(std::size_t)b.shape[i]];
    const double c = b.scale[i];
    for (std::int32_t k = first[i]; k < first[i + 1]; ++k) {
      const int p = k - first[i];
      body[k] = (std::int32_t)i;
      offset[k] = s ? Vec3(c * s->center[p]) : Vec3::Zero();
      rows.radius[k] = s ? c * s->radius[p] : b.radius[i];
      particle_radius[k] = s ? c * s->equivalent_radius() : b.radius[i];
      rows.gid[k] = b.gid[i] * kPebbleStride + p;
      rows.x_ref[k] = b.x_ref[i] + b.q_ref[i] * offset[k];
      rows.mass[k] = b.mass[i];
      rows.inertia[k] = b.inertia[i];
      rows.force[k] = rows.torque[k] = rows.force_damp[k] = Vec3::Zero();
      rows.v[k] = rows.w[k] = Vec3::Constant(kNaN);  // read through the body (header)
      rows.q[k].coeffs().setConstant(kNaN);
      rows.shape[k] = b.shape[i];
      rows.scale[k] = c;
      rows.image[k] = b.image[i];  // a pebble of an image is an image
    }
  }
  update(b, 0, nb);
}

namespace {

// Restrict-qualified raw pointers: the tables never alias, so the compiler keeps every pointer in
// a register instead of reloading it from the vectors after each store (this loop touches every
// pebble every step: it was 18 ns per pebble with the reloads and Eigen's q * v). One flat loop over
// the rows, each reading its body's pose through `body`, so that the compiler evaluates it in SIMD
// lanes (a loop per body runs 10 rows at a time, scalar); every row rounds as before, and the largest
// displacement is a max, exact in any order. kDisplacement: also the largest squared displacement
// from the references (else 0, and x_ref is not read).
template <bool kDisplacement>
double move_rows(const BodyStore& b, const PebbleStore& P, BodyStore& rows, std::size_t begin, std::size_t end) {
  if (begin >= end) return 0.0;
  const double* __restrict bx = b.x.data()->data();
  const double* __restrict bq = b.q.data()->coeffs().data();  // x, y, z, w (Eigen's order)
  const std::int32_t* __restrict body = P.body.data();
  const double* __restrict off = P.offset.data()->data();
  const double* __restrict ref = rows.x_ref.data()->data();
  double* __restrict rx = rows.x.data()->data();
  static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(Quat) == 4 * sizeof(double), "packed rows");
  const std::ptrdiff_t k0 = P.first[begin], k1 = P.first[end];
  double d2max = 0.0;
#pragma omp simd reduction(max : d2max)
  for (std::ptrdiff_t k = k0; k < k1; ++k) {
    const std::ptrdiff_t i = body[k];
    const double qx = bq[4 * i], qy = bq[4 * i + 1], qz = bq[4 * i + 2], qw = bq[4 * i + 3];
    const double vx = off[3 * k], vy = off[3 * k + 1], vz = off[3 * k + 2];
    // rotate_components (core/types.hpp), operation for operation, then X + q * offset.
    double ux = qy * vz - qz * vy, uy = qz * vx - qx * vz, uz = qx * vy - qy * vx;
    ux += ux;
    uy += uy;
    uz += uz;
    const double ox = vx + qw * ux + (qy * uz - qz * uy);
    const double oy = vy + qw * uy + (qz * ux - qx * uz);
    const double oz = vz + qw * uz + (qx * uy - qy * ux);
    const double x = bx[3 * i] + ox, y = bx[3 * i + 1] + oy, z = bx[3 * i + 2] + oz;
    rx[3 * k] = x;
    rx[3 * k + 1] = y;
    rx[3 * k + 2] = z;
    if constexpr (kDisplacement) {
      const double dx = x - ref[3 * k], dy = y - ref[3 * k + 1], dz = z - ref[3 * k + 2];
      const double d2 = (dx * dx + dy * dy) + dz * dz;
      d2max = d2 > d2max ? d2 : d2max;
    }
  }
  return d2max;
}

}  // namespace

double PebbleStore::update(const BodyStore& b, std::size_t begin, std::size_t end) { return move_rows<true>(b, *this, rows, begin, end); }

void PebbleStore::update_positions(const BodyStore& b, const std::vector<std::int32_t>& which) {
  for (std::size_t j = 0; j < which.size();) {
    std::size_t end = j + 1;
    while (end < which.size() && which[end] == which[end - 1] + 1) ++end;
    move_rows<false>(b, *this, rows, (std::size_t)which[j], (std::size_t)which[j] + (end - j));
    j = end;
  }
}

void PebbleStore::clear_forces() {
  // Two fills (each a memset of +0.0) instead of one loop writing both tables.
  std::fill(rows.force.begin(), rows.force.end(), Vec3::Zero());
  std::fill(rows.torque.begin(), rows.torque.end(), Vec3::Zero());
}

void PebbleStore::reduce(BodyStore& b) const {
  for (std::size_t i = 0; i < b.n_owned; ++i) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (std::int32_t k = first[i]; k < first[i + 1]; ++k) {
      f += rows.force[k];
      t += rows.torque[k];
    }
    b.force[i] += f;
    b.torque[i] += t;
  }
}

}  // namespace dem
