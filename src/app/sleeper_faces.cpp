#include "dem/app/sleeper_faces.hpp"

#include "dem/io/hdf5_util.hpp"

#include <algorithm>
#include <cstring>

namespace dem {

const char* sleeper_face_name(int group) {
  static const char* kNames[kSleeperFaceGroups] = {"left", "right", "bottom", "other"};
  return kNames[group];
}

std::vector<double> SleeperFaceGrid::u_edges() const {
  std::vector<double> e(nu + 1);
  const double h = half[kUAxis];
  for (int i = 0; i <= nu; ++i) e[i] = -h + 2.0 * h * i / nu;
  return e;
}

std::vector<double> SleeperFaceGrid::v_edges(int group) const {
  std::vector<double> e(nv + 1);
  const double h = half[v_axis(group)];
  for (int i = 0; i <= nv; ++i) e[i] = -h + 2.0 * h * i / nv;
  return e;
}

void SleeperFaceEnergy::setup(const std::vector<Wall>& walls, int nu, int nv) {
  wall_ = -1;
  // The box test's one sleeper (a track's sleeper_<k> are reported per sleeper instead).
  for (std::size_t k = 0; k < walls.size(); ++k)
    if (walls[k].shape == phys::WallShape::Box && walls[k].name == "sleeper") wall_ = (int)k;
  grid_.nu = nu;
  grid_.nv = nv;
  grid_.half = wall_ >= 0 ? walls[wall_].half : Vec3::Zero();
  slip_.assign(enabled() ? grid_.slots() : 0, 0.0);
  dashpot_.assign(slip_.size(), 0.0);
}

void SleeperFaceEnergy::clear() {
  std::fill(slip_.begin(), slip_.end(), 0.0);
  std::fill(dashpot_.begin(), dashpot_.end(), 0.0);
}

void SleeperFaceEnergy::assign(const std::vector<double>& slip, const std::vector<double>& dashpot) {
  slip_ = slip;
  dashpot_ = dashpot;
}

SleeperFaceCensus census_sleeper_faces(const BodyStore& rows, const nbr::WallPairList& wall_pairs,
                                       const nbr::BondList& wall_bonds, const std::vector<Wall>& walls, int sleeper) {
  SleeperFaceCensus c;
  if (sleeper < 0) return c;
  const Wall& w = walls[(std::size_t)sleeper];
  // Bonds: each group once, by its centre entry (sub 0), on its face at creation. The wall-bond
  // list holds owned rows only, so each bond is counted on one rank.
  std::vector<std::int32_t> bonded;
  for (std::size_t k = 0; k < wall_bonds.size(); ++k) {
    if (wall_bonds.b[k] != sleeper || wall_bonds.sub[k] != 0 || wall_bonds.broken(k)) continue;
    const int g = sleeper_face_group(wall_bonds.face[k]);
    ++c.bonds[g];
    ++c.contacts_a29[g];
    bonded.push_back(wall_bonds.a[k]);
  }
  std::sort(bonded.begin(), bonded.end());
  // Touching contacts (owned rows too); a bonded row that also touches is one A29 contact.
  for (std::size_t k = 0; k < wall_pairs.size(); ++k) {
    if (wall_pairs.wall[k] != sleeper || !wall_pairs.hist[k].active) continue;
    const int i = wall_pairs.body[k];
    const int g = sleeper_face_group(w.closest(rows.x[i]).face);
    const double fn = std::abs(wall_pairs.hist[k].fn);
    ++c.contacts[g];
    c.force_sum_fixed[g] += to_fixed(fn);
    c.force_max[g] = std::max(c.force_max[g], fn);
    if (!std::binary_search(bonded.begin(), bonded.end(), i)) ++c.contacts_a29[g];
  }
  return c;
}

PetscErrorCode reduce_sleeper_faces(MPI_Comm comm, const SleeperFaceEnergy& energy, const SleeperFaceCensus& census,
                                    SleeperFaceTable& table) {
  PetscFunctionBeginUser;
  table.grid = energy.grid();
  const int n = (int)energy.slip().size();
  table.slip.assign(n, 0.0);
  table.dashpot.assign(n, 0.0);
  PetscCallMPI(MPI_Allreduce(energy.slip().data(), table.slip.data(), n, MPI_DOUBLE, MPI_SUM, comm));
  PetscCallMPI(MPI_Allreduce(energy.dashpot().data(), table.dashpot.data(), n, MPI_DOUBLE, MPI_SUM, comm));
  constexpr int G = kSleeperFaceGroups;
  long long counts[3 * G], counts_all[3 * G];
  double forces_all[G], peaks_all[G];
  for (int g = 0; g < G; ++g) {
    counts[g] = census.contacts[g];
    counts[G + g] = census.bonds[g];
    counts[2 * G + g] = census.contacts_a29[g];
  }
  PetscCallMPI(MPI_Allreduce(counts, counts_all, 3 * G, MPI_LONG_LONG, MPI_SUM, comm));
  PetscCallMPI(allreduce_exact(comm, census.force_sum_fixed.data(), G, kFixedScale, forces_all));
  PetscCallMPI(MPI_Allreduce(census.force_max.data(), peaks_all, G, MPI_DOUBLE, MPI_MAX, comm));
  for (int g = 0; g < G; ++g) {
    table.census.contacts[g] = counts_all[g];
    table.census.bonds[g] = counts_all[G + g];
    table.census.contacts_a29[g] = counts_all[2 * G + g];
    table.census.force_sum[g] = forces_all[g];
    table.census.force_max[g] = peaks_all[g];
    table.slip_total[g] = table.dashpot_total[g] = 0.0;
  }
  // Per-face totals from the global bins, in bin order: the same on every rank.
  if (n > 0) {
    const std::size_t per_face = (std::size_t)table.grid.bins_per_face();
    for (int g = 0; g < kSleeperBinnedFaces; ++g)
      for (std::size_t b = 0; b < per_face; ++b) {
        table.slip_total[g] += table.slip[g * per_face + b];
        table.dashpot_total[g] += table.dashpot[g * per_face + b];
      }
    table.slip_total[kSleeperOther] = table.slip[table.grid.other_slot()];
    table.dashpot_total[kSleeperOther] = table.dashpot[table.grid.other_slot()];
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode write_sleeper_faces_group(MPI_Comm comm, hid_t file, const char* name, const SleeperFaceTable& t) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCall(io::h5_group(file, name,
                          "The sleeper's faces: contacts, bonds, forces and slip/dashpot energy by face, and the energies in bins_u x bins_v bins over each binned face"));
  hid_t g = H5Gopen2(file, name, H5P_DEFAULT);
  constexpr hsize_t G = kSleeperFaceGroups, B = kSleeperBinnedFaces;
  const SleeperFaceGrid& grid = t.grid;
  {
    // Face names as a dataset of fixed-length strings (h5py reads bytes: .astype(str)).
    constexpr std::size_t kLen = 8;
    char names[G][kLen] = {};
    for (hsize_t f = 0; f < G; ++f) std::strncpy(names[f], sleeper_face_name((int)f), kLen - 1);
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, kLen);
    hid_t fspace = H5Screate_simple(1, &G, nullptr);
    hid_t mspace = H5Screate_simple(1, &G, nullptr);
    hid_t d = H5Dcreate2(g, "face_names", type, fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    DEM_H5(d, "face_names");
    if (rank != 0) {
      H5Sselect_none(fspace);
      H5Sselect_none(mspace);
    }
    hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
    DEM_H5(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
    DEM_H5(H5Dwrite(d, type, mspace, fspace, xfer, names), "face_names");
    H5Pclose(xfer);
    PetscCall(io::h5_set_units(d, "face_names", "none"));
    H5Dclose(d);
    H5Sclose(mspace);
    H5Sclose(fspace);
    H5Tclose(type);
  }
  PetscCall(io::h5_attr_write(g, "bins_u", (std::int64_t)grid.nu));
  PetscCall(io::h5_attr_write(g, "bins_v", (std::int64_t)grid.nv));
  const double half[3] = {grid.half.x(), grid.half.y(), grid.half.z()};
  PetscCall(io::h5_attr_write_array(g, "half_extents", half, 3));
  const hsize_t nu = (hsize_t)grid.nu, nv = (hsize_t)grid.nv;
  std::vector<double> ue, ve;
  for (int f = 0; f < kSleeperBinnedFaces; ++f) {
    const std::vector<double> u = grid.u_edges(), v = grid.v_edges(f);
    ue.insert(ue.end(), u.begin(), u.end());
    ve.insert(ve.end(), v.begin(), v.end());
  }
  PetscCall(io::h5_write_root(comm, g, "u_edges", ue.data(), {B, nu + 1}, "m"));
  PetscCall(io::h5_write_root(comm, g, "v_edges", ve.data(), {B, nv + 1}, "m"));
  // The bins without the last slot (the unbinned other faces, which is in the *_total datasets).
  PetscCall(io::h5_write_root(comm, g, "slip_energy", t.slip.data(), {B, nu, nv}, "J"));
  PetscCall(io::h5_write_root(comm, g, "dashpot_energy", t.dashpot.data(), {B, nu, nv}, "J"));
  PetscCall(io::h5_write_root(comm, g, "slip_energy_total", t.slip_total.data(), {G}, "J"));
  PetscCall(io::h5_write_root(comm, g, "dashpot_energy_total", t.dashpot_total.data(), {G}, "J"));
  std::int64_t counts[3][G];
  for (hsize_t f = 0; f < G; ++f) {
    counts[0][f] = t.census.contacts[f];
    counts[1][f] = t.census.bonds[f];
    counts[2][f] = t.census.contacts_a29[f];
  }
  PetscCall(io::h5_write_root(comm, g, "contacts", counts[0], {G}, "1"));
  PetscCall(io::h5_write_root(comm, g, "bonds", counts[1], {G}, "1"));
  PetscCall(io::h5_write_root(comm, g, "contacts_a29", counts[2], {G}, "1"));
  PetscCall(io::h5_write_root(comm, g, "normal_force_sum", t.census.force_sum.data(), {G}, "N"));
  PetscCall(io::h5_write_root(comm, g, "normal_force_max", t.census.force_max.data(), {G}, "N"));
  H5Gclose(g);
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::vector<SeriesColumn> sleeper_face_series_columns() {
  std::vector<SeriesColumn> c;
  for (int g = 0; g < kSleeperFaceGroups; ++g)
    for (const auto& [what, units] : {std::pair{"contacts", "1"}, {"bonds", "1"}, {"slip", "J"}, {"dashpot", "J"}})
      c.push_back({std::string("sleeper_") + sleeper_face_name(g) + "_" + what, units});
  return c;
}

std::vector<double> sleeper_face_columns(const SleeperFaceTable& t) {
  std::vector<double> c;
  for (int g = 0; g < kSleeperFaceGroups; ++g) {
    c.push_back((double)t.census.contacts[g]);
    c.push_back((double)t.census.bonds[g]);
    c.push_back(t.slip_total[g]);
    c.push_back(t.dashpot_total[g]);
  }
  return c;
}

}  // namespace dem
