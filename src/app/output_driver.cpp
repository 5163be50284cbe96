/*
 * What the run writes: series rows, snapshots with per-contact fields, the final text dump,
 * checkpoints; the modules add their columns, fields, groups, scalars and records.
 */
#include "dem/app/simulation.hpp"

#include "dem/app/contact_census.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/output.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cstdio>

namespace dem {

std::vector<Simulation::SeriesGroup> Simulation::make_series_groups() {
  std::vector<SeriesGroup> groups;
  // Every run: time, the energy budget, contact and bond counts.
  SeriesGroup run{{{"step", "1"}, {"time", "s"}, {"dt", "s"}}, [this](const EnergyReport& r, std::vector<double>& row) -> PetscErrorCode {
                    PetscFunctionBeginUser;
                    long long np, nw;
                    double fmax;
                    PetscCall(count_contacts(np, nw, fmax));
                    for (double c : {(double)step_, time_, dt_}) row.push_back(c);
                    for (double c : energy_columns(r)) row.push_back(c);
                    BondCensus census;
                    long long broken = 0;
                    PetscCall(count_bonds(census, broken));
                    const long long nbonds = census.by_type[0] + census.by_type[1] + census.by_type[2] + census.by_type[3];
                    for (double c : {(double)np, (double)nw, fmax, (double)n_global_, (double)rebuilds_, (double)nbonds, (double)broken})
                      row.push_back(c);
                    PetscFunctionReturn(PETSC_SUCCESS);
                  }};
  for (const SeriesColumn& c : energy_series_columns()) run.columns.push_back(c);
  for (SeriesColumn c : {SeriesColumn{"contacts_pair", "1"}, {"contacts_wall", "1"}, {"max_contact_force", "N"}, {"bodies", "1"},
                         {"rebuilds", "1"}, {"bonds", "1"}, {"bonds_broken", "1"}})
    run.columns.push_back(std::move(c));
  groups.push_back(std::move(run));
  // The modules' groups (the sleeper's, the track's).
  for (const std::unique_ptr<Module>& m : modules_) m->add_series_groups(groups);
  return groups;
}

PetscErrorCode Simulation::write_series_row() {
  PetscFunctionBeginUser;
  EnergyReport r;
  PetscCall(energy_report(r));
  std::vector<double> row;
  for (const SeriesGroup& g : series_groups_) {
    const std::size_t before = row.size();
    PetscCall(g.values(r, row));
    // Names and values of a group are written side by side: a mismatch is a bug here, not input.
    PetscCheck(row.size() - before == g.columns.size(), comm_, PETSC_ERR_PLIB, "series group '%s...' gave %zu values for %zu columns",
               g.columns.front().name.c_str(), row.size() - before, g.columns.size());
  }
  PetscCall(series_->append(row));
  last_row_step_ = step_;
  // The residual's scale: the largest work put in at any series row (so it does not depend on how
  // often progress lines or tests ask for a report), at least the stored energy at t0.
  budget_.note_series_row(r);
  last_report_ = r;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_snapshot() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.output);
  io::SnapshotData s;
  s.step = step_;
  s.time = time_;
  const std::size_t n = bodies_.n_owned;
  s.id.resize(n);
  s.position.resize(3 * n);
  s.velocity.resize(3 * n);
  s.spin.resize(3 * n);
  s.radius.resize(n);
  s.rank.assign(n, rank_);
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = bodies_.gid[i];
    s.radius[i] = bodies_.radius[i];
    for (int d = 0; d < 3; ++d) {
      s.position[3 * i + d] = bodies_.x[i][d];
      s.velocity[3 * i + d] = full_velocity(i)[d];
      s.spin[3 * i + d] = full_spin(i)[d];
    }
  }
  s.with_tags = bodies_.tag_field;
  if (s.with_tags) s.tag.assign(bodies_.tag.begin(), bodies_.tag.begin() + (std::ptrdiff_t)n);
  // Volume limits at track scale (docs/output.md): contacts only every -output_contacts_every
  // steps, only inside -output_contacts_region, only the field groups of -output_contact_fields.
  const io::OutputOptions& oo = opt_.output;
  s.with_contacts = oo.contacts && (oo.contacts_every == 0 || step_ % oo.contacts_every == 0);
  s.fields = oo.contact_fields;
  const Eigen::AlignedBox3d region(oo.contacts_region_lo, oo.contacts_region_hi);
  auto in_region = [&](const Vec3& p) { return !oo.contacts_region_set || region.contains(p); };
  // The modules' per-record fields: the contacts', the bonds', the sleeper's faces.
  const std::function<bool(const Vec3&)> region_test = in_region;
  SnapshotContext sc{s, s.with_contacts, region_test};
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->add_snapshot_fields(sc));
  PetscCall(reduce_wall_forces());
  for (const Wall& w : walls_) {
    s.wall_names.push_back(w.name);
    for (int d = 0; d < 3; ++d) {
      s.wall_position.push_back(w.x[d]);
      s.wall_force.push_back(w.force[d]);
    }
  }
  append_wall_surfaces(s);
  std::string path;
  io::SnapshotEntry entry;
  PetscCall(io::write_snapshot_file(comm_, opt_.output.dir, s, path, entry));
  PetscCall(snapshot_index_->add(entry));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Simulation::append_wall_surfaces(io::SnapshotData& s) const {
  phys::SurfaceMesh mesh;
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    const Wall& w = walls_[k];
    const std::size_t before = mesh.triangles.size();
    if (w.shape == phys::WallShape::Plane) phys::append_plane_surface(w.x, w.normal, grid_.lo, grid_.hi, mesh);
    else phys::append_box_surface(w.x, w.q, w.half, mesh);
    s.wall_mesh_wall.insert(s.wall_mesh_wall.end(), mesh.triangles.size() - before, (std::int32_t)k);
  }
  for (const Vec3& p : mesh.points) s.wall_mesh_points.insert(s.wall_mesh_points.end(), {p[0], p[1], p[2]});
  for (const auto& t : mesh.triangles) s.wall_mesh_triangles.insert(s.wall_mesh_triangles.end(), t.begin(), t.end());
}

PetscErrorCode Simulation::write_text_dump(const std::string& path) {
  PetscFunctionBeginUser;
  // Gather to rank 0 in chunks is enough for benchmark sizes (10^5 bodies); rows sorted by id.
  // Clump scenes add the orientation (qw qx qy qz): a stone's pose is not its centroid alone.
  const std::size_t n = bodies_.n_owned, nc = clumps() ? 12 : 8;
  std::vector<double> rows(n * nc);
  for (std::size_t i = 0; i < n; ++i) {
    double* r = &rows[nc * i];
    r[0] = (double)bodies_.gid[i];
    r[1] = bodies_.radius[i];
    for (int d = 0; d < 3; ++d) {
      r[2 + d] = bodies_.x[i][d];
      r[5 + d] = full_velocity(i)[d];
    }
    if (clumps()) {
      r[8] = bodies_.q[i].w();
      r[9] = bodies_.q[i].x();
      r[10] = bodies_.q[i].y();
      r[11] = bodies_.q[i].z();
    }
  }
  int cnt = (int)rows.size();
  std::vector<int> counts(size_), displs(size_, 0);
  PetscCallMPI(MPI_Gather(&cnt, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_));
  std::vector<double> all;
  if (rank_ == 0) {
    for (int r = 1; r < size_; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    all.resize((std::size_t)displs[size_ - 1] + counts[size_ - 1]);
  }
  PetscCallMPI(MPI_Gatherv(rows.data(), cnt, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, comm_));
  int ok = 1;
  if (rank_ == 0) {
    const std::size_t nb = all.size() / nc;
    std::vector<std::size_t> order(nb);
    for (std::size_t k = 0; k < nb; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[nc * a] < all[nc * b]; });
    const std::string tmp = path + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) ok = 0;
    else {
      std::fprintf(f, "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS ff ff ff\n", step_, nb);
      for (int d = 0; d < 3; ++d) std::fprintf(f, "%.10e %.10e\n", opt_.box.lo[d], opt_.box.hi[d]);
      std::fprintf(f, clumps() ? "ITEM: ATOMS id radius x y z vx vy vz qw qx qy qz\n" : "ITEM: ATOMS id radius x y z vx vy vz\n");
      for (std::size_t k : order) {
        const double* r = &all[nc * k];
        std::fprintf(f, "%lld %.10e %.10e %.10e %.10e %.10e %.10e %.10e", (long long)r[0], r[1], r[2], r[3], r[4], r[5],
                     r[6], r[7]);
        if (clumps()) std::fprintf(f, " %.10e %.10e %.10e %.10e", r[8], r[9], r[10], r[11]);
        std::fprintf(f, "\n");
      }
      ok = std::fclose(f) == 0 && std::rename(tmp.c_str(), path.c_str()) == 0;
    }
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm_));
  PetscCheck(ok, comm_, PETSC_ERR_FILE_WRITE, "Option -output_final_dump: cannot write '%s'", path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_checkpoint(const std::string& path) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.checkpoint);
  PetscCall(series_->flush());  // series.h5 holds every row up to the checkpoint's step
  // Resting walls' force and torque are reduced only for output: make them current, so a
  // checkpoint's walls are the same on any rank count (exact sums) rather than stale.
  PetscCall(reduce_wall_forces());
  io::CheckpointScalars sc;
  sc.step = step_;
  sc.time = time_;
  sc.dt = dt_;
  sc.dt_next = dt_next_;
  sc.pending_half_dt = pending_half_dt_;
  sc.n_global = n_global_;
  sc.rebuilds = rebuilds_;
  sc.rebuilds_since_check = rebuilds_since_check_;
  sc.dt_estimate = dt_estimate_;
  EnergyAccumulators glob;
  PetscCallMPI(budget_.global_tallies(comm_, glob));
  std::copy(glob.data(), glob.data() + EnergyAccumulators::kCount, sc.energy_acc.begin());
  std::copy(budget_.baseline().data(), budget_.baseline().data() + EnergyStored::kCount, sc.baseline.begin());
  sc.work_scale = budget_.work_scale();
  for (int d = 0; d < 3; ++d) {
    sc.grid_lo[d] = grid_.lo[d];
    sc.grid_hi[d] = grid_.hi[d];
    sc.grid_n[d] = grid_.n[d];
  }
  // Each contact once: by the rank owning its lower end (wall contacts by the body's owner).
  std::vector<nbr::HistoryRecord> recs;
  std::vector<std::int64_t> blo, bhi;
  CheckpointContacts contacts{recs, blo, bhi};
  for (const std::unique_ptr<Module>& m : modules_) m->add_checkpoint_contacts(contacts);
  // The modules' scalars and records (the bonds').
  io::BondRows bond_rows;
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->write_checkpoint(sc, bond_rows));
  sc.halo_width = halo_width_;
  sc.settlement_reference = settlement_reference();  // also in the walls; kept for older readers
  PetscCall(io::write_checkpoint_file(comm_, path, sc, bodies_, recs, blo, bhi, bond_rows, walls_, shapes_, opt_.checkpoint.debug_stall));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
