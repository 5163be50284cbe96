// Parallel correctness: the same scene on 1, 2 and 4 ranks gives bitwise identical states; a
// restart on another rank count continues bit for bit; migration and repartition conserve bodies
// and momentum; contact history survives crossing a rank boundary and a corner shared by 4 ranks.
// Runs use sub-communicators of MPI_COMM_WORLD, so one launch compares several rank counts.
#include "../test_util.hpp"

#include "dem/parallel/halo.hpp"

#include <cmath>
#include <cstring>
#include <fstream>

using namespace dem;

namespace {

using test::load_state;
using test::save_state;
using test::world_rank;
using test::world_size;
using test::group_of;




/// Run `opts` on a communicator, save the final state to `path` from its rank 0.
void run_and_save(MPI_Comm comm, const std::string& opts, const std::string& path, long long* rebuilds = nullptr,
                  long long* repartitions = nullptr, long long* contacts = nullptr, long long* start_step = nullptr) {
  auto sim = test::make_sim(comm, opts);
  ASSERT_TRUE(sim);
  if (start_step) *start_step = sim->step_index();
  ASSERT_EQ(sim->run(), 0);
  if (contacts) {
    long long np, nw;
    double fmax;
    ASSERT_EQ(sim->count_contacts(np, nw, fmax), 0);
    *contacts = np;
  }
  auto st = test::gather_state(*sim);
  for (const Wall& w : sim->walls())
    for (const Vec3* v : {&w.x, &w.v, &w.force}) st.insert(st.end(), {v->x(), v->y(), v->z()});
  int r;
  MPI_Comm_rank(comm, &r);
  if (r == 0) save_state(st, path);
  if (rebuilds) *rebuilds = sim->rebuilds();
  if (repartitions) *repartitions = sim->repartitions();
}

std::string settle_opts(const std::string& dir, int steps) {
  // ~2000 spheres rain into a box and collide: many contacts cross rank boundaries.
  return "-input_generate lattice -input_lattice 16,10,13 -input_spacing 0.0101 -input_origin 0.00505,0.00505,0.0051 "
         "-input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_velocity_noise 0.3 "
         "-box_lo 0,0,0 -box_hi 0.1616,0.101,0.2 -contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2 "
         "-time_gravity 0,0,-40 -time_dt 1e-5 "
         // A dynamic sleeper pressed onto the bed: its motion depends on contact forces summed over
         // ranks (exact fixed-point reduction), so it is part of what must be bitwise identical.
         "-sleeper_enable -sleeper_center 0.08,0.05,0.15 -sleeper_size 0.06,0.101,0.02 -sleeper_mass 0.3 -sleeper_free z "
         "-sleeper_force 0,0,-9 -sleeper_force_amplitude 0,0,-2 -sleeper_force_frequency 30 -time_steps " + std::to_string(steps) +
         " -domain_check_every 3 -domain_max_imbalance 1.0 -output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir;
}

}  // namespace

TEST(Parallel, SettleIsBitwiseIdenticalOnAnyRankCount) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("bitwise_np" + std::to_string(P));
  const int steps = 10000;
  long long rebuilds = 0, reparts = 0, contacts = 0;
  run_and_save(PETSC_COMM_WORLD, settle_opts(dir + "_world", steps), dir + "_world.bin", &rebuilds, &reparts, &contacts);
  EXPECT_GT(rebuilds, 20);
  EXPECT_GT(contacts, 500) << "the scene must be contact-rich to test anything";
  // The same scene on smaller groups: {0} alone, and {1,2} when there are 4 ranks.
  int color;
  MPI_Comm sub = group_of(P >= 3 ? std::vector<int>{1, 2} : std::vector<int>{1}, color);
  if (sub != MPI_COMM_NULL) {
    run_and_save(sub, settle_opts(dir + "_g" + std::to_string(color), steps), dir + "_g" + std::to_string(color) + ".bin");
    MPI_Comm_free(&sub);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  if (world_rank() == 0) {
    const auto ref = load_state(dir + "_world.bin");
    ASSERT_GT(ref.size(), 16u * 2000);
    EXPECT_GT(ref.back(), 0.1) << "the sleeper must be pressed on the bed (contact force z)";
    for (int g = 0; g < (P >= 3 ? 2 : 1); ++g) {
      long long first = -1;
      const auto other = load_state(dir + "_g" + std::to_string(g) + ".bin");
      EXPECT_EQ(test::bit_differences(ref, other, &first), 0) << "group " << g << " first difference at " << first;
    }
    if (P > 1) {
      EXPECT_GT(reparts, 0) << "the imbalance threshold should have triggered a repartition";
    }
  }
}

TEST(Parallel, RestartOnAnotherRankCountIsBitwiseIdentical) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("restart_np" + std::to_string(P));
  const int steps = 6000;
  // Uninterrupted run on the world, writing a checkpoint half way.
  run_and_save(PETSC_COMM_WORLD, settle_opts(dir + "_full", steps) + " -checkpoint_every 3500 -checkpoint_file " + dir + "_ckpt.h5",
               dir + "_full.bin");
  // Restart from it on a different rank count: 1 rank when P > 1, else the world.
  int color;
  MPI_Comm sub = P > 1 ? group_of({1}, color) : PETSC_COMM_WORLD;
  if (sub != MPI_COMM_NULL) {
    long long start = -1;
    run_and_save(sub, settle_opts(dir + "_rest", steps) + " -checkpoint_restart " + dir + "_ckpt.h5 -checkpoint_file " + dir + "_ckpt2.h5",
                 dir + "_rest.bin", nullptr, nullptr, nullptr, &start);
    // The checkpoint is the one of step 3500 (not the last step): the restart really runs 2500 steps.
    EXPECT_EQ(start, 3500);
    if (sub != PETSC_COMM_WORLD) MPI_Comm_free(&sub);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  if (world_rank() == 0) {
    long long first = -1;
    EXPECT_EQ(test::bit_differences(load_state(dir + "_full.bin"), load_state(dir + "_rest.bin"), &first), 0) << "first " << first;
  }
}

TEST(Parallel, MigrationAndRepartitionConserveBodiesAndMomentum) {
  // A free gas (no walls, no gravity) drifting through the domain: repartition at every check.
  const std::string dir = test::tmp_dir("gas_np" + std::to_string(world_size()));
  auto sim = test::make_sim(PETSC_COMM_WORLD,
                            "-input_generate lattice -input_lattice 12,12,12 -input_spacing 0.01 -input_origin 0.07,0.07,0.07 "
                            "-input_radius_min 0.003 -input_radius_max 0.0045 -input_velocity 0.6,0.3,0.2 -input_velocity_noise 0.5 "
                            "-box_walls false -box_lo 0,0,0 -box_hi 0.25,0.25,0.25 -time_gravity 0,0,0 -contact_kn 1e5 -contact_ks 6.6e4 "
                            "-contact_damping_ratio 0.1 -time_dt 1e-5 -time_steps 3000 -domain_max_imbalance 1.0 -domain_check_every 2 "
                            "-output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir);
  ASSERT_TRUE(sim);
  long long n0;
  Vec3 p0;
  ASSERT_EQ(sim->totals(n0, p0), 0);
  for (int s = 0; s < 3000; ++s) ASSERT_EQ(sim->step(), 0);
  long long n1;
  Vec3 p1;
  ASSERT_EQ(sim->totals(n1, p1), 0);
  EXPECT_EQ(n0, 1728);
  EXPECT_EQ(n1, n0);
  EXPECT_LT((p1 - p0).norm(), 1e-12 * p0.norm() + 1e-15) << "momentum drift " << (p1 - p0).transpose();
  long long np, nw;
  double fmax;
  ASSERT_EQ(sim->count_contacts(np, nw, fmax), 0);
  EXPECT_GT(np, 0);  // the gas collides
  if (world_size() > 1) {
    EXPECT_GT(sim->repartitions(), 0);
  }
}

namespace {

// A tower of two spheres on the floor slides (the floor's friction decelerates A, so the A-B contact
// carries shear) across a rank boundary or a corner of four ranks.
std::vector<double> tower_state(MPI_Comm comm, const std::string& dir, const Vec3& x0, const Vec3& v0, const std::string& grid,
                                int& owner_before, int& owner_after, double& shear) {
  const double r = 0.01, m = 2650 * 4.0 / 3.0 * M_PI * r * r * r, kn = 5e6, g = 9.81;
  const double za = r - 2 * m * g / kn, zb = za + 2 * r - m * g / kn;
  test::write_particles(comm, dir + ".txt",
                        {{x0.x(), x0.y(), za, r, v0.x(), v0.y(), v0.z()}, {x0.x(), x0.y(), zb, r, v0.x() * 1.02, v0.y() * 0.98 + 0.02, v0.z()}});
  auto sim = test::make_sim(comm, "-input_file " + dir + ".txt -box_lo 0,0,0 -box_hi 0.6,0.6,0.2 -contact_kn 5e6 -contact_ks 3.3e6 "
                                  "-contact_damping_ratio 0.2 -contact_friction 0.5 -neighbor_skin 0.001 -time_dt 2e-6 -time_steps 30000 "
                                  "-domain_partition " + std::string(grid.empty() ? "metis" : "grid") + (grid.empty() ? "" : " -domain_grid " + grid) +
                                  " -output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir);
  if (!sim) return {};
  auto owner_of_first = [&]() {
    int mine = -1, r0;
    MPI_Comm_rank(comm, &r0);
    for (std::size_t i = 0; i < sim->bodies().n_owned; ++i)
      if (sim->bodies().gid[i] == 1) mine = r0;
    int o;
    MPI_Allreduce(&mine, &o, 1, MPI_INT, MPI_MAX, comm);
    return o;
  };
  owner_before = owner_of_first();
  sim->run();
  owner_after = owner_of_first();
  double s = 0;
  for (std::size_t k = 0; k < sim->pairs().size(); ++k) {
    const auto& h = sim->pairs().hist[k];
    if (h.active) s = std::max(s, std::sqrt(h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2]));
  }
  MPI_Allreduce(MPI_IN_PLACE, &s, 1, MPI_DOUBLE, MPI_MAX, comm);
  shear = s;
  return test::gather_state(*sim);
}

void tower_test(const Vec3& x0, const Vec3& v0, const std::string& grid, const std::string& name, int owner_start, int owner_end) {
  const std::string dir = test::tmp_dir(name);
  int before, after;
  double shear;
  const auto par = tower_state(PETSC_COMM_WORLD, dir + "_par", x0, v0, grid, before, after, shear);
  int color;
  MPI_Comm one = group_of({1}, color);
  std::vector<double> ser;
  if (one != MPI_COMM_NULL) {
    int b1, a1;
    double s1;
    ser = tower_state(one, dir + "_ser", x0, v0, "", b1, a1, s1);
    MPI_Comm_free(&one);
  }
  if (world_rank() == 0) {
    EXPECT_EQ(before, owner_start);
    EXPECT_EQ(after, owner_end) << "the tower must end on the rank across the boundary (corner)";
    EXPECT_GT(shear, 1e-3) << "the A-B contact must carry shear";
    long long first = -1;
    EXPECT_EQ(test::bit_differences(par, ser, &first), 0) << "first " << first;
  }
}

}  // namespace

TEST(Parallel, SlidingContactKeepsShearAcrossRankBoundaries) {
  // 28 blocks of 21.4 mm per axis: rank boundaries at x = 0.3 (and y = 0.3 with 4 ranks).
  if (world_size() == 4) {
    // The tower slides diagonally through the corner shared by ranks 0..3 and ends on rank 3.
    tower_test(Vec3(0.292, 0.292, 0), Vec3(0.5 / std::sqrt(2.0), 0.5 / std::sqrt(2.0), 0), "2,2,1", "tower_xy", 0, 3);
  } else if (world_size() == 2) {
    tower_test(Vec3(0.290, 0.3, 0), Vec3(0.5, 0.0, 0), "2,1,1", "tower_x", 0, 1);
  } else {
    // One rank: the same slide, which the parallel cases compare against, stays on rank 0.
    tower_test(Vec3(0.290, 0.3, 0), Vec3(0.5, 0.0, 0), "1,1,1", "tower_1", 0, 0);
  }
}

namespace {

/// The final state and the energy budget's columns of `opts` on the world communicator, and the
/// energy released by contacts that opened.
std::vector<double> state_and_energy(const std::string& opts, double* released) {
  auto sim = test::make_sim(PETSC_COMM_WORLD, opts);
  EXPECT_TRUE(sim);
  if (!sim) return {};
  EXPECT_EQ(sim->run(), 0);
  std::vector<double> st = test::gather_state(*sim);
  EnergyReport r;
  EXPECT_EQ(sim->energy_report(r), 0);
  for (double e : energy_columns(r)) st.push_back(e);
  *released = r.acc.release;
  return st;
}

}  // namespace

TEST(ContactLoop, BlockedPairTestGivesTheOnePassBits) {
  // -neighbor_pair_test only changes how the loop visits the pairs: the rain of spheres, with
  // contacts forming and opening at every step, must end in the same bits, energy terms included
  // (their sums keep the one pass's order). The spec's law runs in SIMD lanes; with a total-force
  // Coulomb limit the same scene runs the scalar kernel.
  const std::string dir = test::tmp_dir("pair_test_np" + std::to_string(world_size()));
  for (const std::string law : {"", " -contact_coulomb total"}) {
    double released_one = 0.0, released_blocks = 0.0;
    const auto one = state_and_energy(settle_opts(dir + "_one", 3000) + law + " -neighbor_pair_test one_pass", &released_one);
    const auto blocks = state_and_energy(settle_opts(dir + "_blocks", 3000) + law + " -neighbor_pair_test blocks", &released_blocks);
    EXPECT_GT(released_one, 0.0) << "contacts must open for the test to test the opening path";
    if (world_rank() != 0) continue;  // the states are gathered on rank 0
    ASSERT_GT(one.size(), 16u * 2000);
    long long first = -1;
    EXPECT_EQ(test::bit_differences(one, blocks, &first), 0) << "law '" << law << "': first difference at " << first;
  }
}

TEST(Integrator, SphereOrientationIsOutputOnly) {
  // -time_sphere_orientation false leaves every sphere's orientation as it was read and changes
  // nothing else: positions, velocities, spins, forces and torques keep their bits.
  const std::string dir = test::tmp_dir("sphere_turn_np" + std::to_string(world_size()));
  std::vector<double> pose[2];
  for (int turn = 0; turn < 2; ++turn) {
    auto sim = test::make_sim(PETSC_COMM_WORLD, settle_opts(dir + std::to_string(turn), 2000) +
                                                    " -time_sphere_orientation " + (turn ? "true" : "false"));
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    pose[turn] = test::gather_pose(*sim);
  }
  if (world_rank() != 0) return;  // gathered on rank 0
  ASSERT_GT(pose[0].size(), 23u * 2000);
  long long turned = 0;
  for (std::size_t row = 0; row < pose[0].size(); row += 23) {
    for (int c = 0; c < 23; ++c) {
      const bool orientation = c >= 10 && c < 14;
      if (orientation) {
        EXPECT_EQ(pose[0][row + c], c == 10 ? 1.0 : 0.0) << "a sphere's q must stay the identity it was read with";
        turned += pose[1][row + c] != pose[0][row + c];
      } else {
        EXPECT_EQ(std::memcmp(&pose[0][row + c], &pose[1][row + c], sizeof(double)), 0) << "body row " << row / 23 << " column " << c;
      }
    }
  }
  EXPECT_GT(turned, 1000) << "with the orientation on, the spinning spheres must turn";
}

TEST(Halo, PrunedForwardRefreshesOnlyTheGhostsTheListsRead) {
  // A row of blocks of edge 1, block r owned by rank r, four bodies each at r + 0.1 .. 0.9: with a
  // reach of 0.5 every body is a ghost of the neighbour on its side. The lists here "read" the
  // ghosts with an odd id; after prune_halo a forward must bring those their owner's new values
  // bit for bit, leave the others NaN, and send only those.
  const int size = world_size(), rank = world_rank();
  if (size < 2) GTEST_SKIP() << "a halo needs two ranks";
  const par::BlockGrid grid = par::BlockGrid::make(Vec3::Zero(), Vec3(size, 1, 1), 1.0, 1 << 20);
  ASSERT_EQ(grid.count(), size);
  std::vector<int> owner(size);
  for (int b = 0; b < size; ++b) owner[b] = b;
  const double at[4] = {0.1, 0.4, 0.6, 0.9};
  BodyStore bodies;
  bodies.resize(4);
  bodies.n_owned = 4;
  std::vector<std::int64_t> blocks(4, rank);
  std::vector<double> reach(4, 0.5);
  for (int j = 0; j < 4; ++j) {
    bodies.gid[j] = 4 * rank + j;
    bodies.x[j] = bodies.x_ref[j] = Vec3(rank + at[j], 0.5, 0.5);
    bodies.radius[j] = 0.05;
  }
  par::HaloPlan plan;
  ASSERT_EQ(par::build_halo(MPI_COMM_WORLD, grid, owner, blocks, reach, bodies, plan), PETSC_SUCCESS);
  const std::size_t expected_ghosts = (rank > 0 ? 2 : 0) + (rank < size - 1 ? 2 : 0);
  ASSERT_EQ(bodies.n_ghost(), expected_ghosts);
  std::vector<std::uint8_t> in_use(bodies.size(), 0);
  std::size_t odd = 0;
  for (std::size_t i = bodies.n_owned; i < bodies.size(); ++i)
    if (bodies.gid[i] % 2 == 1) in_use[i] = 1, ++odd;
  ASSERT_EQ(par::prune_halo(MPI_COMM_WORLD, plan, bodies, in_use, kForward), PETSC_SUCCESS);
  EXPECT_EQ(plan.refreshed.size(), odd);
  // Each neighbour reads one of the two bodies it gets from here (ids 4r+1 and 4r+3).
  EXPECT_EQ(plan.rows_forward, expected_ghosts / 2);
  // New values on the owners: a forward must deliver exactly these to the ghosts in use.
  const auto velocity_of = [](GlobalId g) { return Vec3(1.0 / 3.0 + (double)g, -std::sqrt((double)g + 2.0), 1e-300 * (double)g); };
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    bodies.x[i] += Vec3(1e-3, 0.0, 0.0);
    bodies.v[i] = velocity_of(bodies.gid[i]);
  }
  ASSERT_EQ(par::forward_halo(MPI_COMM_WORLD, plan, bodies, kForward), PETSC_SUCCESS);
  for (std::size_t i = bodies.n_owned; i < bodies.size(); ++i) {
    const GlobalId g = bodies.gid[i];
    if (in_use[i]) {
      const Vec3 x = Vec3((double)(g / 4) + at[g % 4], 0.5, 0.5) + Vec3(1e-3, 0.0, 0.0);
      EXPECT_EQ(std::memcmp(bodies.x[i].data(), x.data(), sizeof(Vec3)), 0) << "ghost " << g;
      const Vec3 v = velocity_of(g);
      EXPECT_EQ(std::memcmp(bodies.v[i].data(), v.data(), sizeof(Vec3)), 0) << "ghost " << g;
    } else {
      EXPECT_TRUE(std::isnan(bodies.x[i].x()) && std::isnan(bodies.v[i].y())) << "ghost " << g << " no list reads";
    }
  }
}
