// Periodic axes (-domain_periodic; core/periodic.hpp): two spheres collide through the periodic
// face and swap velocities (elastic, head-on) with momentum kept; a glued, loaded periodic track
// section whose ballast drifts through its ends is bitwise identical on 1, P and P/2 ranks and
// across a restart on another rank count, keeps every body, and bonds across the ends; a box too
// short for three halo widths is refused.
#include "../test_util.hpp"
#include "dem/shapes/track_profile.hpp"

#include <cmath>

using namespace dem;

namespace {

using test::load_state;
using test::save_state;
using test::world_rank;
using test::world_size;
using test::first_ranks;
using test::rank_counts;
using test::state_with_walls;

std::string section_opts(const shapes::TrackProfile& p, const std::string& file, const std::string& dir, int steps) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "-input_file %s -box_lo 0,0,0 -box_hi %.17g,%.17g,0.2 -domain_periodic x -track_sleepers 2 -track_spacing 0.3 "
                "-track_sleeper_size 0.2,0.4,0.06 -track_sleeper_bottom 0.06 -track_crest_halfwidth 0.3 -track_crest_height 0.12 "
                "-time_gravity 0,0,-200 -contact_kn 2e5 -contact_ks 1.4e5 -contact_damping_ratio 0.1 -contact_friction 0.5 "
                "-track_sleeper_mass 2 -train_load -train_axle_load 200 -train_fconst 20 -train_speed 400 -train_ramp 0.002 "
                "-train_hold 0.001 -bond_model revised -bond_modulus 1e6 -glue_critical_size 0.002 -track_glue_regions crib,shoulder "
                "-domain_max_imbalance 1.0 -domain_check_every 5 -time_steps %d -output_snapshots false -checkpoint_at_end false "
                "-output_series_every 1000000 -output_dir %s",
                file.c_str(), p.length(), 2.0 * p.toe_halfwidth(), steps, dir.c_str());
  return buf;
}

}  // namespace

TEST(Periodic, TwoSpheresCollideThroughThePeriodicFace) {
  const int P = world_size();
  const std::string base = test::tmp_dir("periodic_pair_np" + std::to_string(P));
  // A near x = 0 moving -x, B near x = L moving +x: they meet through the face x = 0 = L.
  const double L = 0.3, r = 0.01;
  test::write_particles(PETSC_COMM_WORLD, base + "_pair.txt", {{0.015, 0.05, 0.05, r, -1.0, 0.0, 0.0}, {L - 0.015, 0.05, 0.05, r, 1.0, 0.0, 0.0}});
  for (int n : rank_counts()) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      const std::string grid = n == 1 ? "1,1,1" : (n == 2 ? "2,1,1" : "2,2,1");
      auto sim = test::make_sim(c, "-input_file " + base + "_pair.txt -box_lo 0,0,0 -box_hi 0.3,0.1,0.1 -domain_periodic x "
                                   "-time_gravity 0,0,0 -contact_kn 1e5 -contact_ks 7e4 -contact_damping_ratio 0 -contact_friction 0 "
                                   "-domain_partition grid -domain_grid " + grid + " -time_steps 3000 -time_dt 1e-5 -output_snapshots false "
                                   "-checkpoint_at_end false -output_series_every 1000000 -output_dir " + base + "_p" + std::to_string(n));
      ASSERT_TRUE(sim);
      EXPECT_EQ(sim->walls().size(), 4u) << "no walls across the periodic axis";
      ASSERT_EQ(sim->run(), 0);
      const auto st = test::gather_state(*sim);  // id, x, v, w, f, t per body
      if (world_rank() == 0) {
        ASSERT_EQ(st.size(), 32u);
        // Elastic head-on collision of equal masses: the velocities swap (to the velocity-Verlet
        // error of order (omega dt)^2, omega dt = 0.04 here); momentum stays 0.
        EXPECT_NEAR(st[4], 1.0, 1e-4) << "A bounced back";
        EXPECT_NEAR(st[16 + 4], -1.0, 1e-4) << "B bounced back";
        EXPECT_NEAR(st[4] + st[16 + 4], 0.0, 1e-12);
        // 30 ms: each moved 10 mm to the contact and 20 mm back: A at 0.015 + 0.01 + ..., inside the period.
        EXPECT_GT(st[1], 0.0);
        EXPECT_LT(st[1], L);
        EXPECT_NEAR(st[1], 0.015 - 0.005 + 0.025, 2e-3);
        save_state(st, base + "_p" + std::to_string(n) + ".bin");
      }
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  if (world_rank() == 0)
    for (int n : rank_counts()) {
      long long first = -1;
      EXPECT_EQ(test::bit_differences(load_state(base + "_p1.bin"), load_state(base + "_p" + std::to_string(n) + ".bin"), &first), 0)
          << n << " ranks: first difference at " << first;
    }
}

TEST(Periodic, DriftingGluedTrackIsBitwiseOnAnyRankCountAndAcrossRestarts) {
  const int P = world_size();
  const std::string base = test::tmp_dir("periodic_track_np" + std::to_string(P));
  // The small section (0.6 m long), its spheres drifting at 3 m/s along the track.
  const shapes::TrackProfile p = test::small_track_profile();
  shapes::TrackSphereOptions so;
  so.r_min = 0.012;
  so.r_max = 0.015;
  so.fill_top = p.crest_height;
  so.periodic_x = true;
  std::vector<std::vector<double>> rows;
  int near_end = 0;
  for (const auto& s : shapes::track_spheres(p, so)) {
    rows.push_back({s.centre.x(), s.centre.y(), s.centre.z(), s.radius, 3.0, 0.0, 0.0});
    near_end += s.centre.x() > p.length() - 0.1;
  }
  ASSERT_GT(near_end, 10);
  const std::string file = base + "_spheres.txt";
  test::write_particles(PETSC_COMM_WORLD, file, rows);
  const int steps = 2000;
  for (int n : rank_counts()) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      const std::string dir = base + "_p" + std::to_string(n);
      auto sim = test::make_sim(c, section_opts(p, file, dir, steps) + " -checkpoint_every 1200 -checkpoint_file " + dir + "_ckpt.h5");
      ASSERT_TRUE(sim);
      BondCensus census;
      long long broken = -1;
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_GT(census.entries, 100);
      // Bonds across the ends exist: an end with its partner's image (code != 0).
      int across = 0;
      for (std::size_t k = 0; k < sim->bonds().pairs.size(); ++k) across += sim->bonds().pairs.image[k] != 0;
      int across_all = 0;
      MPI_Allreduce(&across, &across_all, 1, MPI_INT, MPI_SUM, c);
      EXPECT_GT(across_all, 0) << "the glue must bond through the periodic ends";
      ASSERT_EQ(sim->run(), 0);
      long long mine = (long long)sim->bodies().n_owned, all = 0;
      MPI_Allreduce(&mine, &all, 1, MPI_LONG_LONG, MPI_SUM, c);
      EXPECT_EQ(all, (long long)rows.size()) << "no body lost through the periodic ends";
      EnergyReport r;
      ASSERT_EQ(sim->energy_report(r), 0);
      EXPECT_LT(r.relative_residual, 1e-2);
      const auto st = state_with_walls(*sim);
      if (world_rank() == 0) {
        // Bodies went through the end x = L and came back in at x = 0: all inside the period.
        int wrapped = 0;
        for (std::size_t i = 0; i < rows.size(); ++i) {
          const double x0 = rows[(std::size_t)st[16 * i] - 1][0], x = st[16 * i + 1];
          EXPECT_GT(x, -0.01);
          EXPECT_LT(x, p.length() + 0.01);
          wrapped += x < x0 - 0.3;
        }
        EXPECT_GT(wrapped, 10);
        save_state(st, dir + ".bin");
      }
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  // The second half again from the checkpoint of step 1200, on another rank count.
  const int second = P > 1 ? (P >= 4 ? P / 2 : 1) : 1;
  {
    MPI_Comm c = first_ranks(second);
    if (c != MPI_COMM_NULL) {
      const std::string dir = base + "_restart";
      auto sim = test::make_sim(c, section_opts(p, file, dir, steps) + " -checkpoint_restart " + base + "_p" + std::to_string(P) +
                                       "_ckpt.h5 -checkpoint_file " + dir + "_ckpt.h5");
      ASSERT_TRUE(sim);
      EXPECT_EQ(sim->step_index(), 1200);
      ASSERT_EQ(sim->run(), 0);
      const auto st = state_with_walls(*sim);
      if (world_rank() == 0) save_state(st, dir + ".bin");
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  if (world_rank() == 0) {
    const auto ref = load_state(base + "_p1.bin");
    ASSERT_EQ(ref.size(), 16u * rows.size() + 9u * 5u);  // floor, two slopes, two sleepers
    for (int n : rank_counts()) {
      long long first = -1;
      EXPECT_EQ(test::bit_differences(ref, load_state(base + "_p" + std::to_string(n) + ".bin"), &first), 0)
          << n << " ranks: first difference at " << first;
    }
    long long first = -1;
    EXPECT_EQ(test::bit_differences(ref, load_state(base + "_restart.bin"), &first), 0)
        << "restart " << P << " -> " << second << " ranks: first difference at " << first;
  }
}

TEST(Periodic, TooShortAPeriodIsRefused) {
  if (world_rank() == 0) {
    MPI_Comm self = MPI_COMM_SELF;
    test::set_options("-input_generate lattice -input_lattice 2,2,2 -input_spacing 0.011 -box_lo 0,0,0 -box_hi 0.025,0.1,0.1 "
                      "-domain_periodic x -output_dir " + test::tmp_dir("periodic_short"));
    io::RunOptions o;
    ASSERT_EQ(read_run_options(self, o), 0);
    Simulation sim;
    PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
    EXPECT_NE(sim.setup(self, o), 0) << "0.025 m is less than 3 halo widths (3 x 0.0105 m)";
    PetscPopErrorHandler();
  }
}
