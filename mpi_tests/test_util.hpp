#pragma once
// Helpers shared by the tests: build a Simulation from an options string, write particle files,
// gather a run's state to one rank, and compare states bit for bit.
#include "dem/app/simulation.hpp"
#include "dem/app/module_options.hpp"
#include "dem/io/options.hpp"
#include "dem/shapes/track_profile.hpp"

#include <gtest/gtest.h>
#include <petscsys.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace dem::test {

/// Replace the options database by `opts` (space-separated, as on a command line).
inline void set_options(const std::string& opts) {
  PetscOptionsClear(nullptr);
  PetscOptionsInsertString(nullptr, opts.c_str());
}

/// Read options and set up a simulation on `comm`; returns nullptr (and records a failure) on error.
inline std::unique_ptr<Simulation> make_sim(MPI_Comm comm, const std::string& opts) {
  set_options(opts);
  io::RunOptions o;
  if (read_run_options(comm, o)) {
    ADD_FAILURE() << "read_options failed for: " << opts;
    return nullptr;
  }
  auto sim = std::make_unique<Simulation>();
  if (sim->setup(comm, o)) {
    ADD_FAILURE() << "setup failed for: " << opts;
    return nullptr;
  }
  return sim;
}

/// Write a particle file on rank 0 of `comm` (rows of "x y z r [vx vy vz]").
inline void write_particles(MPI_Comm comm, const std::string& path, const std::vector<std::vector<double>>& rows) {
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fprintf(f, "# test particles\n");
    for (const auto& r : rows) {
      for (std::size_t k = 0; k < r.size(); ++k) std::fprintf(f, "%s%.17g", k ? " " : "", r[k]);
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }
  MPI_Barrier(comm);
}

/// Rows of `cols` doubles (column 0 = the body id) from every rank, sorted by id, on rank 0 of comm.
inline std::vector<double> gather_sorted_rows(MPI_Comm comm, const std::vector<double>& mine, int cols) {
  int size, rank;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  int n = (int)mine.size();
  std::vector<int> counts(size), displs(size, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  std::vector<double> all;
  if (rank == 0) {
    for (int r = 1; r < size; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    all.resize((std::size_t)displs[size - 1] + counts[size - 1]);
  }
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, comm);
  if (rank != 0) return {};
  const std::size_t nb = all.size() / cols;
  std::vector<std::size_t> order(nb);
  for (std::size_t k = 0; k < nb; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return all[cols * p] < all[cols * q]; });
  std::vector<double> out(all.size());
  for (std::size_t k = 0; k < nb; ++k) std::memcpy(&out[cols * k], &all[cols * order[k]], cols * sizeof(double));
  return out;
}

/// Full state of every body, sorted by id, on rank 0 of the simulation's communicator:
/// id, x, v, w, force, torque (16 doubles per body, id as double).
inline std::vector<double> gather_state(const Simulation& sim) {
  const BodyStore& b = sim.bodies();
  std::vector<double> mine;
  for (std::size_t i = 0; i < b.n_owned; ++i) {
    mine.push_back((double)b.gid[i]);
    for (const Vec3* v : {&b.x[i], &b.v[i], &b.w[i], &b.force[i], &b.torque[i]})
      for (int d = 0; d < 3; ++d) mine.push_back((*v)[d]);
  }
  return gather_sorted_rows(sim.comm(), mine, 16);
}

/// Pose and motion of every body of a clump scene, sorted by id, on rank 0: id, x, v, w, q (w x y z),
/// angular momentum, force, torque (23 doubles per body).
inline std::vector<double> gather_pose(const Simulation& sim) {
  const BodyStore& b = sim.bodies();
  std::vector<double> mine;
  for (std::size_t i = 0; i < b.n_owned; ++i) {
    mine.push_back((double)b.gid[i]);
    for (const Vec3* v : {&b.x[i], &b.v[i], &b.w[i]})
      for (int d = 0; d < 3; ++d) mine.push_back((*v)[d]);
    for (double c : {b.q[i].w(), b.q[i].x(), b.q[i].y(), b.q[i].z()}) mine.push_back(c);
    const Vec3 angmom = b.clump_fields ? b.angmom[i] : Vec3::Zero();  // a sphere scene has no clump fields
    for (const Vec3* v : {&angmom, &b.force[i], &b.torque[i]})
      for (int d = 0; d < 3; ++d) mine.push_back((*v)[d]);
  }
  return gather_sorted_rows(sim.comm(), mine, 23);
}

/// Number of bit differences between two states (and the first differing index in `first`).
inline long long bit_differences(const std::vector<double>& a, const std::vector<double>& b, long long* first = nullptr) {
  if (a.size() != b.size()) return -1;
  long long diff = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (std::memcmp(&a[k], &b[k], sizeof(double)) != 0) {
      if (first && diff == 0) *first = (long long)k;
      ++diff;
    }
  return diff;
}

/// Logical AND of `ok` over all ranks of comm (use instead of ASSERT before a collective).
inline bool all_ranks(bool ok, MPI_Comm comm) {
  int v = ok ? 1 : 0, r = 0;
  MPI_Allreduce(&v, &r, 1, MPI_INT, MPI_LAND, comm);
  return r != 0;
}

inline int world_rank() {
  int r;
  MPI_Comm_rank(PETSC_COMM_WORLD, &r);
  return r;
}
inline int world_size() {
  int s;
  MPI_Comm_size(PETSC_COMM_WORLD, &s);
  return s;
}

/// Split the world into groups of the given sizes (in order); ranks beyond get MPI_COMM_NULL, and
/// `color` is the group index (-1 outside). Runs on sub-communicators compare rank counts in one launch.
inline MPI_Comm group_of(const std::vector<int>& sizes, int& color) {
  int r = world_rank(), start = 0;
  color = -1;
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    if (r >= start && r < start + sizes[k]) color = (int)k;
    start += sizes[k];
  }
  MPI_Comm c;
  MPI_Comm_split(PETSC_COMM_WORLD, color < 0 ? MPI_UNDEFINED : color, r, &c);
  return c;
}

/// A gathered state to and from a binary file (runs on sub-communicators compare through files).
inline void save_state(const std::vector<double>& s, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(s.data()), (std::streamsize)(s.size() * sizeof(double)));
}
inline std::vector<double> load_state(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  std::vector<double> s((std::size_t)f.tellg() / sizeof(double));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(s.data()), (std::streamsize)(s.size() * sizeof(double)));
  return s;
}

/// The first `n` world ranks as a communicator (MPI_COMM_NULL on the others).
inline MPI_Comm first_ranks(int n) {
  MPI_Comm c;
  MPI_Comm_split(PETSC_COMM_WORLD, world_rank() < n ? 0 : MPI_UNDEFINED, world_rank(), &c);
  return c;
}

/// The rank counts a launch of P ranks compares: 1, P, and P/2 when P >= 4.
inline std::vector<int> rank_counts() {
  const int P = world_size();
  std::vector<int> sizes = {1};
  if (P > 1) sizes.push_back(P);
  if (P >= 4) sizes.push_back(P / 2);
  return sizes;
}

/// gather_state plus every wall's position, velocity and contact force (9 doubles per wall).
inline std::vector<double> state_with_walls(const Simulation& sim) {
  auto st = gather_state(sim);
  for (const Wall& w : sim.walls())
    for (const Vec3* v : {&w.x, &w.v, &w.force}) st.insert(st.end(), {v->x(), v->y(), v->z()});
  return st;
}

/// A small track section for tests: 2 sleepers 0.3 m apart, 0.2 x 0.4 x 0.06 m, underside 0.06 m
/// above the floor, crest flush with their top and 0.1 m shoulders, slopes 1.5:1 (0.6 m long).
inline shapes::TrackProfile small_track_profile() {
  shapes::TrackProfile p;
  p.sleepers = 2;
  p.spacing = 0.3;
  p.sleeper_size = Vec3(0.2, 0.4, 0.06);
  p.sleeper_bottom = 0.06;
  p.crest_height = 0.12;
  p.crest_halfwidth = 0.3;
  p.slope = 1.5;
  p.centre_y = p.toe_halfwidth();
  return p;
}

inline std::string tmp_dir(const std::string& name) {
  return std::string("test_out/") + name;
}

}  // namespace dem::test
