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
  centroid.resize(n);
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
      rows.shape[k] = b.shape[i];
      rows.scale[k] = c;
      rows.image[k] = b.image[i];  // a pebble of an image is an image
    }
  }
  update(b, 0, nb);
}

double PebbleStore::update(const BodyStore& b, std::size_t begin, std::size_t end) {
  double d2max = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    const Vec3 X = b.x[i], v = b.v[i], w = b.w[i];
    const Quat q = b.q[i];
    for (std::int32_t k = first[i]; k < first[i + 1]; ++k) {
      const Vec3 x = X + q * offset[k];
      rows.x[k] = x;
      rows.v[k] = v;
      rows.w[k] = w;
      rows.q[k] = q;
      centroid[k] = X;
      const double d2 = (x - rows.x_ref[k]).squaredNorm();
      d2max = d2 > d2max ? d2 : d2max;
    }
  }
  return d2max;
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
