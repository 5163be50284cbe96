// Glue bonds in the engine: a bonded cube of 8 spheres under a bonded, loaded sleeper is bitwise
// identical on 1, 2, 4 (and 8) ranks and through a restart on another rank count, with every bond
// owned once; bonds conserve energy (T8) and the budget closes with dissipation and breakage; the
// automatic time step includes the bond stiffness (T12); the glue layer gives the spec §6 D; glue 0
// means no bond data; the extremes (tiny glue, E* from 1 kPa to 10 GPa, damping 0 and 1) stay finite.
// Runs use sub-communicators of MPI_COMM_WORLD, so one launch compares several rank counts.
#include "../test_util.hpp"

#include "dem/physics/bond_geometry.hpp"

#include <cmath>
#include <fstream>

using namespace dem;

namespace {

using test::load_state;
using test::save_state;
using test::world_rank;
using test::world_size;
using test::first_ranks;
using test::state_with_walls;

int comm_size(MPI_Comm c) {
  int s;
  MPI_Comm_size(c, &s);
  return s;
}

const double R = 0.01;  // sphere radius [m]
// Cube edge with a 2 um overlap: BB-C bonds and live linear contacts without a violent start.
const double kEdgeOverlap = 2 * R - 2e-6;
// Glue strength [Pa] at which the loaded cube loses some of its bonds, not all.
const std::string kWeakGlue = "7.5e5";

/// 8 spheres on the corners of a cube of edge `edge` centred at (0.05, 0.05, zc), with small
/// random-looking (but fixed) velocities so that every bond mode is loaded.
std::vector<std::vector<double>> cube_rows(double edge, double zc, double speed) {
  std::vector<std::vector<double>> rows;
  int k = 0;
  for (int iz = 0; iz < 2; ++iz)
    for (int iy = 0; iy < 2; ++iy)
      for (int ix = 0; ix < 2; ++ix, ++k) {
        const double s[3] = {std::sin(1.3 * k + 0.2), std::cos(2.1 * k + 0.5), std::sin(0.7 * k + 1.1)};
        rows.push_back({0.05 + (ix - 0.5) * edge, 0.05 + (iy - 0.5) * edge, zc + (iz - 0.5) * edge, R, speed * s[0],
                        speed * s[1], speed * s[2]});
      }
  return rows;
}

std::string grid_for(int P) {
  switch (P) {
    case 1: return "1,1,1";
    case 2: return "2,1,1";
    case 4: return "2,2,1";
    default: return "2,2,2";
  }
}

/// The bonded cube (slight overlaps: BB-C bonds on the 12 edges, live linear contacts too) under
/// a dynamic sleeper bonded to its top face by 4 BS-N groups and loaded by an oscillating force.
std::string cube_opts(const std::string& file, const std::string& dir, int P, int steps) {
  const double top = 0.05 + 0.5 * kEdgeOverlap + R;  // top of the upper spheres
  const double sleeper_z = top + 0.0002 + 0.01;  // 0.2 mm gap below a 20 mm thick sleeper
  return "-input_file " + file + " -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 "
         "-bond_model revised -glue_critical_size 0.0005 -bond_modulus 39e6 -contact_damping_ratio 0.15 "
         "-sleeper_enable -sleeper_center 0.05,0.05," + std::to_string(sleeper_z) + " -sleeper_size 0.06,0.06,0.02 "
         "-sleeper_mass 0.5 -sleeper_free z -sleeper_force 0,0,-20 -sleeper_force_amplitude 0,0,-10 "
         "-sleeper_force_frequency 200 -domain_partition grid -domain_grid " + grid_for(P) +
         " -time_steps " + std::to_string(steps) +
         " -output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir;
}


/// Does a rank list a sphere-sphere bond with a ghost end (with `every`: are all listed bonds so)?
bool bonds_cross_ranks(const Simulation& sim, bool every) {
  int crossing = 0, listed = (int)sim.bonds().pairs.size();
  for (std::size_t k = 0; k < sim.bonds().pairs.size(); ++k)
    crossing += (std::size_t)sim.bonds().pairs.b[k] >= sim.bodies().n_owned || (std::size_t)sim.bonds().pairs.a[k] >= sim.bodies().n_owned;
  int loc[2] = {crossing, listed}, glob[2];
  MPI_Allreduce(loc, glob, 2, MPI_INT, MPI_SUM, sim.comm());
  return every ? glob[0] == glob[1] : glob[0] > 0;
}

/// The runs a rank-count test compares: rank 0 alone (the reference), the whole world (P ranks),
/// and half of it.
std::vector<int> rank_counts_to_compare(int P) {
  std::vector<int> sizes = {1};
  if (P > 1) sizes.push_back(P);
  if (P >= 4) sizes.push_back(P / 2);
  return sizes;
}

/// Save the run on n ranks for expect_bitwise_on_every_size (collective; rank 0 writes).
void save_for_comparison(const Simulation& sim, const std::string& base, int n) {
  const auto st = state_with_walls(sim);
  if (world_rank() == 0) save_state(st, base + "_p" + std::to_string(n) + ".bin");
}

/// On rank 0: the state saved as <base>_p<n>.bin by every run in `sizes` is bit for bit that of
/// the 1-rank run.
void expect_bitwise_on_every_size(const std::string& base, const std::vector<int>& sizes) {
  if (world_rank() != 0) return;
  const auto ref = load_state(base + "_p1.bin");
  for (int n : sizes) {
    long long first = -1;
    EXPECT_EQ(test::bit_differences(ref, load_state(base + "_p" + std::to_string(n) + ".bin"), &first), 0)
        << n << " ranks: first difference at " << first;
  }
}

}  // namespace

TEST(Bonds, BondedCubeIsBitwiseIdenticalOnAnyRankCount) {
  const int P = world_size();
  const std::string base = test::tmp_dir("bonds_cube_np" + std::to_string(P));
  const std::string file = base + "_cube.txt";
  test::write_particles(PETSC_COMM_WORLD, file, cube_rows(kEdgeOverlap, 0.05, 0.05));
  const int steps = 3000;
  const std::vector<int> sizes = rank_counts_to_compare(P);
  for (int n : sizes) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      auto sim = test::make_sim(c, cube_opts(file, base + "_p" + std::to_string(n), n, steps));
      ASSERT_TRUE(sim);
      BondCensus census;
      long long broken = -1;
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      // 12 cube edges (BB-C, overlap 2 um); 4 BS-N groups of 7 under the sleeper; face
      // diagonals are 8 mm apart: no bond. Each bond counted once whatever the rank count.
      EXPECT_EQ(census.by_type[0], 12);
      EXPECT_EQ(census.by_type[1], 0);
      EXPECT_EQ(census.by_type[2], 0);
      EXPECT_EQ(census.by_type[3], 4);
      EXPECT_EQ(census.entries, 12 + 4 * 7);
      if (n > 1) {
        EXPECT_TRUE(bonds_cross_ranks(*sim, n == 8)) << (n == 8 ? "with one sphere per rank every bond joins two ranks" : "");
      }
      ASSERT_EQ(sim->run(), 0);
      EXPECT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_EQ(census.entries, 40);
      EnergyReport r;
      ASSERT_EQ(sim->energy_report(r), 0);
      EXPECT_GT(r.stored.bond_strain, 1e-6) << "the bonds must be loaded for the comparison to mean anything";
      // Contacts that open while loaded freeze velocity Verlet's energy fluctuation, about
      // (omega dt)^2/8 of their energy at f = 0.2 (measured 2.5e-3 here, 4e-3 without glue):
      // this bound guards against a missing term, BudgetClosesWithDissipationAndBreakage
      // against an inexact one.
      EXPECT_LT(r.relative_residual, 1e-2);
      save_for_comparison(*sim, base, n);
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  if (world_rank() == 0) {
    const auto ref = load_state(base + "_p1.bin");
    ASSERT_EQ(ref.size(), 16u * 8 + 9u * 7);  // 8 bodies; 6 box walls and the sleeper
    EXPECT_GT(std::abs(ref[ref.size() - 1]), 1.0) << "the sleeper must press on the cube";
  }
  expect_bitwise_on_every_size(base, sizes);
}

TEST(Bonds, BreakingCubeIsBitwiseIdenticalOnAnyRankCount) {
  // The loaded cube with weak glue: some bonds break while the rest keep working. A block of the
  // hot state with a broken bond is advanced through a copy of its active lanes, the others in
  // place (BondList); which bonds share a block differs with the rank count, so this compares both
  // paths with each other, bit for bit.
  const int P = world_size();
  const std::string base = test::tmp_dir("bonds_break_np" + std::to_string(P));
  const std::string file = base + "_cube.txt";
  test::write_particles(PETSC_COMM_WORLD, file, cube_rows(kEdgeOverlap, 0.05, 0.05));
  const std::vector<int> sizes = rank_counts_to_compare(P);
  for (int n : sizes) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      auto sim = test::make_sim(c, cube_opts(file, base + "_p" + std::to_string(n), n, 3000) +
                                       " -bond_tensile_strength " + kWeakGlue + " -bond_cohesion " + kWeakGlue);
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0);
      BondCensus census;
      long long broken = -1;
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_EQ(census.entries + broken, 40);
      EXPECT_GT(broken, 0) << "weak bonds must break in this scene";
      EXPECT_GT(census.by_type[0], 0) << "and some cube edges must hold";
      EXPECT_LT(census.by_type[0], 12) << "and some must break";
      if (world_rank() == 0) std::printf("%d ranks: %lld of 40 bond entries broken, %lld cube edges hold\n", n, broken, census.by_type[0]);
      save_for_comparison(*sim, base, n);
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  expect_bitwise_on_every_size(base, sizes);
}

TEST(Bonds, SleeperSubBondsBreakingInStagesAreBitwiseIdenticalOnAnyRankCount) {
  // The cube under the sleeper, the sleeper pulled up and the glue weak: the BS-N sub-bonds fail a
  // few at a time, so blocks of the wall bonds' lanes are advanced both in place and through a copy
  // of their active lanes (glue_bond_forces.cpp), and the budget books every failure.
  const int P = world_size();
  const std::string base = test::tmp_dir("bonds_sleeper_break_np" + std::to_string(P));
  const std::string file = base + "_cube.txt";
  test::write_particles(PETSC_COMM_WORLD, file, cube_rows(kEdgeOverlap, 0.05, 0.0));
  const std::vector<int> sizes = rank_counts_to_compare(P);
  for (int n : sizes) {
    MPI_Comm c = first_ranks(n);
    if (c != MPI_COMM_NULL) {
      const std::string pulled = " -sleeper_force 0,0,40 -sleeper_force_amplitude 0,0,0 -bond_tensile_strength 4e5 -bond_cohesion 4e5";
      long long broken_mid = -1, broken = -1;
      BondCensus census;
      {  // the same run stopped early
        auto early = test::make_sim(c, cube_opts(file, base + "_early_p" + std::to_string(n), n, 400) + pulled);
        ASSERT_TRUE(early);
        ASSERT_EQ(early->run(), 0);
        ASSERT_EQ(early->count_bonds(census, broken_mid), 0);
      }
      auto sim = test::make_sim(c, cube_opts(file, base + "_p" + std::to_string(n), n, 1000) + pulled);
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0);
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_EQ(census.entries + broken, 40);
      EXPECT_GT(broken, broken_mid) << "sub-bonds must go on failing after the first ones";
      EXPECT_GT(broken_mid, 0) << "and the first must fail early";
      EnergyReport r;
      ASSERT_EQ(sim->energy_report(r), 0);
      EXPECT_GT(r.acc.bond_break, 0.0);
      // Each failure is booked to second order in dt (the mean of the strain energy before and
      // after the step's increment): 1.1e-3 of the work here at f = 0.2, with all 40 entries failing
      // within 750 steps; without the sub-bonds' share of that booking it is 6.6e-3 (checked by hand).
      EXPECT_LT(r.relative_residual, 2e-3) << "residual " << r.residual << " of " << r.work_scale;
      if (world_rank() == 0) std::printf("%d ranks: %lld then %lld of 40 bond entries broken\n", n, broken_mid, broken);
      save_for_comparison(*sim, base, n);
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  expect_bitwise_on_every_size(base, sizes);
}

TEST(Bonds, RestartOnAnotherRankCountKeepsBondsBitwise) {
  const int P = world_size();
  const std::string base = test::tmp_dir("bonds_restart_np" + std::to_string(P));
  const std::string file = base + "_cube.txt";
  test::write_particles(PETSC_COMM_WORLD, file, cube_rows(kEdgeOverlap, 0.05, 0.05));
  const int steps = 2000;
  // Uninterrupted on rank 0.
  {
    MPI_Comm c = first_ranks(1);
    if (c != MPI_COMM_NULL) {
      auto sim = test::make_sim(c, cube_opts(file, base + "_full", 1, steps));
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0);
      const auto st = state_with_walls(*sim);
      save_state(st, base + "_full.bin");
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  // Half the steps on all ranks, then the rest on another count (1 if P > 1, else 1 as well).
  const int second = P > 1 ? (P >= 4 ? P / 2 : 1) : 1;
  const std::string ckpt = base + "_half/checkpoint.h5";
  {
    auto sim = test::make_sim(PETSC_COMM_WORLD, cube_opts(file, base + "_half", P, steps / 2) + " -checkpoint_at_end true");
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  {
    MPI_Comm c = first_ranks(second);
    if (c != MPI_COMM_NULL) {
      // The restart keeps the bonds it reads: -bond_create start must not glue the bed again.
      auto sim = test::make_sim(c, cube_opts(file, base + "_rest", comm_size(c), steps) + " -checkpoint_restart " + ckpt);
      ASSERT_TRUE(sim);
      BondCensus census;
      long long broken = -1;
      ASSERT_EQ(sim->count_bonds(census, broken), 0);
      EXPECT_EQ(census.entries, 40);
      ASSERT_EQ(sim->run(), 0);
      const auto st = state_with_walls(*sim);
      if (world_rank() == 0) save_state(st, base + "_rest.bin");
      MPI_Comm_free(&c);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
  if (world_rank() == 0) {
    long long first = -1;
    EXPECT_EQ(test::bit_differences(load_state(base + "_full.bin"), load_state(base + "_rest.bin"), &first), 0)
        << "restart " << P << " -> " << second << " ranks: first difference at " << first;
  }
}

// The remaining tests are serial physics checks of the engine: rank 0 runs them alone.
class BondsSerial : public ::testing::Test {
 protected:
  void SetUp() override {
    // Serial physics: the 1-rank instance of this test binary runs them.
    if (world_size() > 1) GTEST_SKIP() << "serial test: run by the np1 instance";
    comm_ = PETSC_COMM_WORLD;
  }
  MPI_Comm comm_ = MPI_COMM_NULL;
};

TEST_F(BondsSerial, EnergyIsConservedWithBondsT8) {
  // beta = 0, no gravity, gaps of 0.1 mm (BB-N bonds, no linear contact): E_kin + E_bond only
  // fluctuates. Drift: means over the first and the last 1 % of 1e5 steps (spec T8), < 1e-4.
  const std::string base = test::tmp_dir("bonds_t8");
  test::write_particles(comm_, base + ".txt", cube_rows(0.0201, 0.05, 0.02));
  const int steps = 100000;
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 "
                                   "-bond_model revised -glue_critical_size 0.0005 -contact_damping_ratio 0 "
                                   "-output_snapshots false -checkpoint_at_end false -output_series_every 100 -time_steps " +
                                       std::to_string(steps) + " -output_dir " + base);
  ASSERT_TRUE(sim);
  BondCensus census;
  long long broken = 0;
  ASSERT_EQ(sim->count_bonds(census, broken), 0);
  ASSERT_EQ(census.by_type[1], 12);
  ASSERT_EQ(sim->run(), 0);
  // Series rows: step, time, dt, kinetic, strain, bond_strain, ...
  std::ifstream f(base + "/series.csv");
  std::string line;
  std::getline(f, line);
  std::vector<double> total;
  double peak_bond = 0.0;
  while (std::getline(f, line)) {
    double c[6];
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &c[0], &c[1], &c[2], &c[3], &c[4], &c[5]), 6);
    EXPECT_EQ(c[4], 0.0) << "no linear contact may engage in this scene";
    total.push_back(c[3] + c[5]);
    peak_bond = std::max(peak_bond, c[5]);
  }
  ASSERT_GT(total.size(), 900u);
  EXPECT_GT(peak_bond, 0.05 * total[0]) << "the bonds must store a real share of the energy";
  const std::size_t w = total.size() / 100;
  double first = 0.0, last = 0.0;
  for (std::size_t k = 0; k < w; ++k) {
    first += total[1 + k] / w;
    last += total[total.size() - 1 - k] / w;
  }
  EXPECT_LT(std::abs(last - first) / first, 1e-4) << "first " << first << " last " << last;
}

TEST_F(BondsSerial, BudgetClosesWithDissipationAndBreakage) {
  // The cube falls under gravity onto the floor (contacts, friction, dashpots on bonded gaps), and
  // weak bonds break: the bond-break counter and every other term close the balance.
  const std::string base = test::tmp_dir("bonds_break");
  test::write_particles(comm_, base + ".txt", cube_rows(0.0201, 0.0102 + 0.5 * 0.0201 + R, 0.3));
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,-9.81 "
                                   "-bond_model revised -glue_critical_size 0.0005 -contact_damping_ratio 0.15 "
                                   "-bond_tensile_strength 2e5 -bond_cohesion 2e5 "
                                   "-output_snapshots false -checkpoint_at_end false -output_series_every 500 -time_steps 8000 "
                                   "-output_dir " + base);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  BondCensus census;
  long long broken = 0;
  ASSERT_EQ(sim->count_bonds(census, broken), 0);
  EXPECT_GT(broken, 0) << "weak bonds must break in this scene";
  EXPECT_EQ(census.entries + broken, 12);
  EXPECT_GT(r.acc.bond_break, 0.0);
  EXPECT_GT(r.acc.dashpot, 0.0);
  EXPECT_LT(r.relative_residual, 1e-3) << "residual " << r.residual << " of " << r.work_scale;
}

TEST_F(BondsSerial, AutomaticTimeStepIncludesTheBondT12) {
  // Two spheres bonded at a 0.2 mm gap (BB-N): a bonded pair is an active contact (spec §1), so the
  // production estimate with f = 0.2 is dt = 0.2 min(sqrt(m / (k_n + K_n)),
  // sqrt(I / ((k_s + K_s) r_c^2 + max(kbar_n I_b, kbar_s J_b)))), r_c = R + g/2.
  const std::string base = test::tmp_dir("bonds_dt");
  const double g = 0.0002, D = 0.0009, E = 3.9e9;  // a stiff glue, so that the bond decides
  test::write_particles(comm_, base + ".txt", {{0.04, 0.05, 0.05, R}, {0.04 + 2 * R + g, 0.05, 0.05, R}});
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 "
                                   "-bond_model revised -glue_critical_size 0.0009 -bond_modulus 3.9e9 "
                                   "-output_snapshots false -checkpoint_at_end false -time_steps 1 -output_dir " + base);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);  // the step after bonding uses the new estimate
  const phys::BondGeometry b = phys::bond_geometry(R, R, g, D, E, 1.5, false);
  const double m = 2650.0 * 4.0 / 3.0 * M_PI * R * R * R, I = 0.4 * m * R * R;
  const double rc = R + 0.5 * g;
  const double kn = 5e7, ks = 3.3e7;  // the linear law's defaults
  const double want = 0.2 * std::min(std::sqrt(m / (kn + b.Kn())),
                                     std::sqrt(I / ((ks + b.Ks()) * rc * rc + std::max(b.Kbend(), b.Ktwist()))));
  EXPECT_NEAR(sim->dt() / want, 1.0, 1e-6) << "dt " << sim->dt() << " want " << want;
}

TEST_F(BondsSerial, GlueLayerGivesTheSpecCriticalSize) {
  // Spec §6: D = 2 c_g V_bed / (rho_g sum S_i), V_bed = footprint x (bed top - floor).
  const std::string base = test::tmp_dir("bonds_glue");
  const auto rows = cube_rows(0.0201, 0.0102 + 0.5 * 0.0201 + R, 0.0);
  test::write_particles(comm_, base + ".txt", rows);
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -bond_model revised "
                                   "-glue_amount 48 -glue_density 1100 -glue_max_relative_size 1 -output_snapshots false "
                                   "-checkpoint_at_end false -time_steps 0 -output_dir " + base);
  ASSERT_TRUE(sim);
  double top = 0.0;
  for (const auto& r : rows) top = std::max(top, r[2] + r[3]);
  const double v_bed = 0.1 * 0.1 * top, area = 8 * 4 * M_PI * R * R;
  const double D = 2.0 * 48.0 * v_bed / (1100.0 * area);
  EXPECT_NEAR(sim->critical_size() / D, 1.0, 1e-12);
  EXPECT_NEAR(sim->glue().bed_volume / v_bed, 1.0, 1e-12);
  // The box floor is 0.2 mm below the lower spheres (gap < D) but box walls never bond (A12).
  EXPECT_EQ(sim->bonds().walls.size(), 0u);
}

TEST_F(BondsSerial, NoGlueMeansNoBondData) {
  const std::string base = test::tmp_dir("bonds_none");
  test::write_particles(comm_, base + ".txt", cube_rows(kEdgeOverlap, 0.05, 0.05));
  for (const char* opts : {"-bond_model revised -glue_amount 0", "-bond_model none"}) {
    auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 " + opts +
                                         " -output_snapshots false -checkpoint_at_end false -time_steps 10 -output_dir " + base);
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    EXPECT_FALSE(sim->bonds_created()) << opts;
    EXPECT_TRUE(sim->bonds().empty()) << opts;
    EXPECT_EQ(sim->bonds().bytes(), 0u) << opts;
  }
}

TEST_F(BondsSerial, TinyGlueKeepsTheAxialStiffness) {
  // D = 1 nm (spec §4.2): contact bonds keep K_n -> 4 pi E* R*, bending vanishes, nothing is NaN.
  const std::string base = test::tmp_dir("bonds_tiny");
  test::write_particles(comm_, base + ".txt", cube_rows(kEdgeOverlap, 0.05, 0.05));
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 "
                                   "-bond_model revised -glue_critical_size 1e-9 -bond_modulus 39e6 "
                                   "-output_snapshots false -checkpoint_at_end false -time_steps 2000 -output_dir " + base);
  ASSERT_TRUE(sim);
  const auto& bonds = sim->bonds().pairs;
  ASSERT_EQ(bonds.size(), 12u);
  const double Rstar = 0.5 * R;
  // Bending and twisting scale with D (kbar_n I = 2 pi E* R*^2 D for small D).
  const double kbend_thick = phys::bond_geometry(R, R, -2e-6, 0.0005, 39e6, 1.5, false).Kbend();
  for (std::size_t k = 0; k < bonds.size(); ++k) {
    const phys::BondState b = bonds.bond(k);
    EXPECT_NEAR(b.Kn() / (4.0 * M_PI * 39e6 * Rstar), 1.0, 1e-3);
    EXPECT_LT(b.Kbend() / kbend_thick, 1e-5);
    EXPECT_GT(b.Kbend(), 0.0);
  }
  ASSERT_EQ(sim->run(), 0);
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  EXPECT_TRUE(std::isfinite(r.stored.bond_strain) && std::isfinite(r.residual));
  EXPECT_LT(r.relative_residual, 1e-2);  // see BondedCubeIsBitwiseIdenticalOnAnyRankCount
}

TEST_F(BondsSerial, ExtremeModulusAndDampingStayStable) {
  // E* from 1 kPa to 10 GPa (a stiffness ratio of 1e7 in bonds, up to ~20x the linear k_n) and
  // damping 0 and 1, all with the automatic time step: finite and a bounded energy residual.
  const std::string base = test::tmp_dir("bonds_extremes");
  test::write_particles(comm_, base + ".txt", cube_rows(kEdgeOverlap, 0.0102 + 0.5 * kEdgeOverlap + R, 0.2));
  for (const char* modulus : {"1e3", "1e6", "39e6", "1e9", "1e10"})
    for (const char* beta : {"0", "1"}) {
      auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 "
                                           "-bond_model revised -glue_critical_size 0.0005 -bond_modulus " + std::string(modulus) +
                                           " -contact_damping_ratio " + beta +
                                           " -output_snapshots false -checkpoint_at_end false -time_steps 3000 -output_dir " + base);
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0) << "E* " << modulus << " beta " << beta;
      EnergyReport r;
      ASSERT_EQ(sim->energy_report(r), 0);
      EXPECT_TRUE(std::isfinite(r.stored.kinetic) && std::isfinite(r.stored.bond_strain)) << modulus << " " << beta;
      // Bounded: at damping ratio 1 the explicit dashpot costs accuracy (c dt / m_c = 0.56 at
      // f = 0.2: 7 % measured), second order in dt (below).
      EXPECT_LT(r.relative_residual, std::string(beta) == "1" ? 0.1 : 2e-2) << "E* " << modulus << " beta " << beta;
    }
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -bond_model revised "
                                   "-glue_critical_size 0.0005 -contact_damping_ratio 1 -time_safety 0.05 "
                                   "-output_snapshots false -checkpoint_at_end false -time_steps 12000 -output_dir " + base);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  EXPECT_LT(r.relative_residual, 1e-2) << "damping ratio 1 at f = 0.05 (a quarter of the step: 1/16 of the error)";
}
