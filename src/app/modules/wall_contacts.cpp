/*
 * Wall contacts: the list through rebuilds, the force loop (with the rank's exact wall-force sums
 * and the sleeper's face bins), stiffness and contact counts per wall, strain energy, snapshot
 * rows and checkpoint records of the sphere-wall (pebble-wall) contacts.
 */
#include "dem/app/modules/wall_contacts.hpp"

#include "dem/app/modules/pair_contacts.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>

namespace dem {

template <bool kTrack>
void WallContacts::wall_forces(ForceContext& fc) {
  BodyStore& S = scene_.rows();
  const BodyStore& B = scene_.bodies;  // a row's centroid, velocity and spin: at its body (Scene::row_bodies)
  const std::int32_t* rb = scene_.row_bodies();
  const phys::ContactLaw& law = scene_.opt.contact;
  const std::vector<Wall>& walls = scene_.walls;
  const double dt = scene_.dt;
  double* inc = fc.increments;
  std::vector<FixedVec3>& wf = fc.wall_force;
  std::vector<FixedVec3>& wt = fc.wall_torque;
  // Energy of sleeper contacts also goes into its face bins (output only; -1: nothing to bin).
  SleeperFaceEnergy* const bins = scene_.sleeper_faces;
  const int sleeper = kTrack && bins ? bins->wall() : -1;
  double slip = 0.0, dash = 0.0, rel = 0.0;
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const Wall& wall = walls[wall_pairs_.wall[k]];
    phys::ContactHistory& h = wall_pairs_.hist[k];
    const phys::ClosestFeature cf = wall.closest(S.x[i]);
    const double overlap = S.radius[i] - cf.distance;
    const int bi = body_of_row(rb, i);
    const phys::ContactEnd ea{S.x[i], B.x[bi], B.v[bi], B.w[bi], S.radius[i], S.mass[i]};
    const phys::ContactEnd eb{cf.point, wall.x, wall.v, wall.w, 0.0, wall.dynamic() ? wall.mass : kInf};
    if (overlap <= 0.0) {
      if (h.active) {
        double tail = 0.0;
        rel += phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt, tail);
        dash += tail;
        if (wall_pairs_.wall[k] == sleeper) bins->add(wall, cf.face, cf.point, 0.0, tail);
      }
      continue;
    }
    const phys::ContactResult res =
        phys::evaluate_touching<kTrack, phys::RuntimeVariant>(law, ea, eb, cf.normal, overlap, phys::effective_mass(ea.mass, eb.mass), dt, h);
    S.force[i] -= res.force_on_b;
    S.torque[i] += res.torque_on_a;
    wf[wall_pairs_.wall[k]].add(res.force_on_b);
    wt[wall_pairs_.wall[k]].add(res.torque_on_b);
    slip += res.d_slip;
    dash += res.d_dashpot;
    if (wall_pairs_.wall[k] == sleeper) bins->add(wall, cf.face, res.point, res.d_slip, res.d_dashpot);
  }
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

void WallContacts::add_boundary_forces(ForceContext& c) {
  ScopedEvent e(log_events().walls);
  if (c.track) wall_forces<true>(c);
  else wall_forces<false>(c);
}

std::size_t WallContacts::travelling_contacts() const { return nbr::active_count(wall_pairs_.hist); }

void WallContacts::collect_contact_records(std::vector<nbr::HistoryRecord>& out) const {
  nbr::append_records(scene_.rows(), wall_pairs_, out);
}

void WallContacts::list_contacts(const std::vector<nbr::HistoryRecord>& records) {
  nbr::build_wall_pairs(scene_.rows(), scene_.walls, scene_.opt.neighbor.skin, records, wall_pairs_);
}

void WallContacts::after_setup_evaluation() {
  for (phys::ContactHistory& h : wall_pairs_.hist) restart_contact_history(h);
}

void WallContacts::add_stiffness(StiffnessContext& c) const {
  const phys::ContactLaw& law = scene_.opt.contact;
  const BodyStore& S = scene_.rows();
  std::vector<phys::BodyStiffness>& s = c.rows;
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const phys::ClosestFeature f = scene_.walls[wall_pairs_.wall[k]].closest(S.x[i]);
    if (f.distance >= S.radius[i]) continue;
    const double arm = scene_.clumps() ? (S.x[i] + (0.5 * (S.radius[i] + f.distance)) * f.normal - scene_.centroid_of_row((std::size_t)i)).norm()
                                       : S.radius[i] - 0.5 * (S.radius[i] - f.distance);
    s[i].k_tran += law.kn;
    s[i].k_rot += law.ks * arm * arm;
    ++c.wall_contacts[wall_pairs_.wall[k]];
  }
}

void WallContacts::add_stored_energy(StoredEnergySums& sums) const {
  const BodyStore& S = scene_.rows();
  const phys::ContactLaw& law = scene_.opt.contact;
  wall_pairs_.for_each_active([&](std::size_t k, int i) {
    const double overlap = S.radius[i] - scene_.walls[wall_pairs_.wall[k]].closest(S.x[i]).distance;
    sums.contact_strain += to_fixed(phys::strain_energy(law, wall_pairs_.hist[k], overlap), kReportFixedScale);
  });
}

void WallContacts::count_contacts(ContactCount& c) const {
  wall_pairs_.for_each_active([&](std::size_t k, int) {
    ++c.walls;
    c.max_force2 = std::max(c.max_force2, contact_force2(wall_pairs_.hist[k]));
  });
}

PetscErrorCode WallContacts::add_snapshot_fields(SnapshotContext& c) {
  PetscFunctionBeginUser;
  if (!c.with_contacts) PetscFunctionReturn(PETSC_SUCCESS);
  const BodyStore& S = scene_.rows();
  wall_pairs_.for_each_active([&](std::size_t k, int i) {
    const phys::ClosestFeature f = scene_.walls[wall_pairs_.wall[k]].closest(S.x[i]);
    const double overlap = S.radius[i] - f.distance;
    const Vec3 point = S.x[i] + (S.radius[i] - 0.5 * overlap) * f.normal;
    if (c.in_region(point))
      append_contact_row(scene_, c.data, S.gid[i], nbr::wall_key(wall_pairs_.wall[k]), point, f.normal, wall_pairs_.hist[k],
                         overlap, S.x[i], f.point);
  });
  PetscFunctionReturn(PETSC_SUCCESS);
}

void WallContacts::add_checkpoint_contacts(CheckpointContacts& c) const {
  const BodyStore& S = scene_.rows();
  wall_pairs_.for_each_active([&](std::size_t k, int i) {
    c.records.push_back({nbr::wall_contact_key(S.gid[i], wall_pairs_.wall[k]), wall_pairs_.hist[k]});
    c.block_lo.push_back(scene_.block_of_row((std::size_t)i));
    c.block_hi.push_back(scene_.block_of_row((std::size_t)i));
  });
}

}  // namespace dem
