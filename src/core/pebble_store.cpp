#include "dem/core/pebble_store.hpp"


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
// pebble every step: it was 18 ns per pebble with the reloads and Eigen's q * v). kDisplacement:
// also the largest squared displacement from the references (else 0, and x_ref is not read).
template <bool kDisplacement>
double move_rows(const BodyStore& b, const PebbleStore& P, BodyStore& rows, std::size_t begin, std::size_t end) {
  const Vec3* __restrict bx = b.x.data();
  const Quat* __restrict bq = b.q.data();
  const std::int32_t* __restrict fst = P.first.data();
  const Vec3* __restrict off = P.offset.data();
  const Vec3* __restrict ref = rows.x_ref.data();
  Vec3* __restrict rx = rows.x.data();
  double d2max = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    const Quat q = bq[i];
    const double X = bx[i].x(), Y = bx[i].y(), Z = bx[i].z();
    for (std::int32_t k = fst[i]; k < fst[i + 1]; ++k) {
      // Component by component, as Eigen's X + q * offset (and the squared norm's (x^2 + y^2) + z^2).
      double ox, oy, oz;
      rotate_components(q, off[k].x(), off[k].y(), off[k].z(), ox, oy, oz);
      const double x = X + ox, y = Y + oy, z = Z + oz;
      double* __restrict p = rx[k].data();
      p[0] = x;
      p[1] = y;
      p[2] = z;
      if constexpr (kDisplacement) {
        const double dx = x - ref[k].x(), dy = y - ref[k].y(), dz = z - ref[k].z();
        const double d2 = (dx * dx + dy * dy) + dz * dz;
        d2max = d2 > d2max ? d2 : d2max;
      }
    }
  }
  return d2max;
}

}  // namespace

double PebbleStore::update(const BodyStore& b, std::size_t begin, std::size_t end) { return move_rows<true>(b, *this, rows, begin, end); }

void PebbleStore::update_positions(const BodyStore& b, std::size_t begin, std::size_t end) {
  move_rows<false>(b, *this, rows, begin, end);
}

void PebbleStore::clear_forces() {
  for (std::size_t k = 0; k < rows.size(); ++k) rows.force[k] = rows.torque[k] = Vec3::Zero();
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
