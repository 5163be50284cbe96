/*
 * Fixed, moved and loaded bodies: membership, the constraints' fields, the added load and the
 * work of both.
 */
#include "dem/app/modules/body_groups.hpp"

#include "dem/app/simulation.hpp"

#include <algorithm>

namespace dem {

namespace {

/// Ids of this rank's bodies inside [lo, hi], gathered from every rank and sorted (collective).
PetscErrorCode ids_in_region(MPI_Comm comm, const BodyStore& B, const io::BodySelection& sel, std::vector<GlobalId>& out) {
  PetscFunctionBeginUser;
  out.clear();
  if (!sel.region_set) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<long long> mine;
  const Eigen::AlignedBox3d box(sel.region_lo, sel.region_hi);
  for (std::size_t i = 0; i < B.n_owned; ++i)
    if (box.contains(B.x[i])) mine.push_back((long long)B.gid[i]);
  int size = 0;
  MPI_Comm_size(comm, &size);
  int n = (int)mine.size();
  std::vector<int> counts(size), offsets(size, 0);
  PetscCallMPI(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm));
  for (int r = 1; r < size; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<long long> all((std::size_t)(offsets[size - 1] + counts[size - 1]));
  PetscCallMPI(MPI_Allgatherv(mine.data(), n, MPI_LONG_LONG, all.data(), counts.data(), offsets.data(), MPI_LONG_LONG, comm));
  out.assign(all.begin(), all.end());
  std::sort(out.begin(), out.end());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace

bool BodyGroups::member(const io::BodySelection& sel, const std::vector<GlobalId>& region, GlobalId id, std::int64_t tag) const {
  for (const auto& r : sel.ids)
    if (id >= r[0] && id <= r[1]) return true;
  for (const auto& r : sel.tags)
    if (tag >= r[0] && tag <= r[1]) return true;
  return std::binary_search(region.begin(), region.end(), id);
}

void BodyGroups::refresh_members() {
  const long long rebuilds = scene_.engine.rebuilds();
  const BodyStore& B = scene_.bodies;
  if (rebuilds == members_rebuild_ && B.n_owned == members_owned_) return;
  members_rebuild_ = rebuilds;
  members_owned_ = B.n_owned;
  fixed_.clear();
  moved_.clear();
  loaded_.clear();
  for (std::size_t i = 0; i < B.n_owned; ++i) {
    const GlobalId id = B.gid[i];
    const std::int64_t tag = B.tag_field ? B.tag[i] : -1;
    if (member(opt_.fix, fix_region_, id, tag)) fixed_.push_back((int)i);
    else if (member(opt_.move, move_region_, id, tag)) moved_.push_back((int)i);
    if (member(opt_.load, load_region_, id, tag)) loaded_.push_back((int)i);
  }
  moved_force_.assign(moved_.size(), Vec3::Zero());
}

PetscErrorCode BodyGroups::bodies_placed() {
  PetscFunctionBeginUser;
  BodyStore& B = scene_.bodies;
  for (const auto& [sel, name] : {std::pair{&opt_.fix, "-fix_tags"}, {&opt_.move, "-move_tags"}, {&opt_.load, "-load_tags"}})
    DEM_CHECK_COLLECTIVE(sel->tags.empty() || B.tag_field, scene_.comm,
                         "Option %s: the bodies have no tags (give the particle or stone file a tag column, docs/options.md \"Tags\")",
                         name);
  PetscCall(ids_in_region(scene_.comm, B, opt_.fix, fix_region_));
  PetscCall(ids_in_region(scene_.comm, B, opt_.move, move_region_));
  PetscCall(ids_in_region(scene_.comm, B, opt_.load, load_region_));
  // The owned members (a fixed body takes precedence over a moved one), and the last evaluation's
  // forces, which the first step's work needs: a restart has them in the checkpoint (the bodies'
  // total force); a fresh run's set-up evaluation sets them again.
  members_rebuild_ = -2;
  refresh_members();
  for (std::size_t k = 0; k < moved_.size(); ++k) moved_force_[k] = B.force[moved_[k]];
  // Infinite mass and inertia: the kicks add nothing, so the velocity stays what it is set to here
  // (exactly: v + 0·F). A stone's rotation comes from its angular momentum, which stays 0: a moved
  // stone translates.
  const bool clumps = scene_.clumps();
  auto constrain = [&](int i, const Vec3& v, const Vec3& w) {
    B.inv_mass[i] = 0.0;
    B.inv_inertia[i] = 0.0;
    B.v[i] = v;
    B.w[i] = clumps && B.shape[i] >= 0 ? Vec3::Zero() : w;
    if (clumps) B.angmom[i] = Vec3::Zero();
  };
  for (int i : fixed_) constrain(i, Vec3::Zero(), Vec3::Zero());
  for (int i : moved_) constrain(i, opt_.move_velocity, opt_.move_spin);
  long long counts[3] = {(long long)fixed_.size(), (long long)moved_.size(), (long long)loaded_.size()};
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, counts, 3, MPI_LONG_LONG, MPI_SUM, scene_.comm));
  PetscCall(PetscPrintf(scene_.comm, "run: bodies fixed %lld, moved %lld, loaded %lld (-fix_*, -move_*, -load_*)\n", counts[0], counts[1],
                        counts[2]));
  load_at(scene_.time, load_force_, load_torque_);
  PetscFunctionReturn(PETSC_SUCCESS);
}

void BodyGroups::load_at(double t, Vec3& force, Vec3& torque) const {
  const auto& rows = opt_.load_table;
  if (rows.empty()) {
    force = opt_.load_force;
    torque = opt_.load_torque;
    return;
  }
  std::size_t k = 0;
  while (k + 1 < rows.size() && rows[k + 1][0] <= t) ++k;
  const auto& a = rows[k];
  const auto& b = rows[std::min(k + 1, rows.size() - 1)];
  const double s = (t <= a[0] || b[0] == a[0]) ? 0.0 : std::min(1.0, (t - a[0]) / (b[0] - a[0]));
  for (int d = 0; d < 3; ++d) {
    force[d] = a[1 + d] + s * (b[1 + d] - a[1 + d]);
    torque[d] = a[4 + d] + s * (b[4 + d] - a[4 + d]);
  }
}

void BodyGroups::after_drift(const DriftContext& c) {
  // First halves of the step's work: the last evaluation's forces over this drift, dx = dt v.
  if (!c.track) return;
  const BodyStore& B = scene_.bodies;
  const double dt = scene_.dt;
  double boundary = 0.0, body = 0.0;
  for (std::size_t k = 0; k < moved_.size(); ++k) boundary -= 0.5 * moved_force_[k].dot(dt * B.v[moved_[k]]);
  for (int i : loaded_) body += 0.5 * (load_force_.dot(dt * B.v[i]) + load_torque_.dot(dt * B.w[i]));
  c.acc.boundary_work += c.mask[1] * boundary;
  c.acc.body_work += c.mask[0] * body;
}

void BodyGroups::add_body_forces(ForceContext& c) {
  refresh_members();
  BodyStore& B = scene_.bodies;
  const double dt = scene_.dt;
  load_at(scene_.time, load_force_, load_torque_);
  double boundary = 0.0, body = 0.0;
  for (int i : loaded_) {
    B.force[i] += load_force_;
    B.torque[i] += load_torque_;
    body += 0.5 * (load_force_.dot(dt * B.v[i]) + load_torque_.dot(dt * B.w[i]));
  }
  // The constraint cancels a moved body's total force (contacts, gravity, the load): its work.
  for (std::size_t k = 0; k < moved_.size(); ++k) {
    moved_force_[k] = B.force[moved_[k]];
    boundary -= 0.5 * moved_force_[k].dot(dt * B.v[moved_[k]]);
  }
  if (c.track) {
    c.acc.boundary_work += c.mask[1] * boundary;
    c.acc.body_work += c.mask[0] * body;
  }
}

double BodyGroups::bytes() const {
  return (double)((fixed_.size() + moved_.size() + loaded_.size()) * sizeof(int) + moved_force_.size() * sizeof(Vec3) +
                  (fix_region_.size() + move_region_.size() + load_region_.size()) * sizeof(GlobalId));
}

}  // namespace dem
