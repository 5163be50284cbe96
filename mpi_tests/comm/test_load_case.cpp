// The load-case protocol (issue 5; docs/options.md "train_"): a prepared bed restarted with the
// train load ramps to f(0), holds it, bonds the bed when the cycles start (-bond_create cycles),
// restarts the energy budget and the settlement reference there (-train_reset), and writes a
// series row at every cycle boundary. Checks, on a small glued bed of spheres under a dynamic
// sleeper for three (scaled-down) cycles, ended by -train_stop_at_end: the budget restarts at exactly zero, it closes over the
// cycles (relative residual < 1e-3) and within every cycle (the stored and dissipated increments
// add up to that cycle's load and gravity work, to 1e-4 of the cycle's energy turnover), the settlement column is the sleeper's sinking
// since the cycles started, and 1 and P ranks give bitwise the same state.
#include "../test_util.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

using namespace dem;

namespace {

using test::world_rank;
using test::world_size;

/// series.csv of `dir` as columns by name.
std::map<std::string, std::vector<double>> read_series(const std::string& path) {
  std::ifstream f(path);
  std::string line, name;
  std::getline(f, line);
  std::vector<std::string> names;
  std::stringstream h(line);
  while (std::getline(h, name, ',')) names.push_back(name);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(f, line)) {
    std::stringstream r(line);
    std::string v;
    for (std::size_t c = 0; c < names.size() && std::getline(r, v, ','); ++c) cols[names[c]].push_back(std::stod(v));
  }
  return cols;
}

// 432 spheres (r 3.5-5 mm) rain into a 126 x 63 mm box; a 1 kg sleeper (40 mm wide, the box's
// depth, 30 mm high), free in z and pushed by 10 N, follows them down.
std::string bed_scene(const std::string& dir) {
  return "-input_generate lattice -input_lattice 12,6,6 -input_spacing 0.0105 -input_origin 0.00525,0.00525,0.006 "
         "-input_radius_min 0.0035 -input_radius_max 0.005 -input_jitter 0.0003 -input_seed 3 -input_density 2650 "
         "-box_lo 0,0,0 -box_hi 0.126,0.063,0.2 -contact_kn 5e5 -contact_ks 3.3e5 -contact_friction 0.5 "
         "-sleeper_enable -sleeper_center 0.063,0.0315,0.085 -sleeper_size 0.04,0.063,0.03 -sleeper_mass 1 -sleeper_free z "
         "-output_snapshots false -output_series_every 500 -output_dir " + dir;
}

// The case: the train load scaled to the small sleeper (P0 = 2000 N, f_const = 100 N: f(0) = 106 N,
// peaks 460 N) and sped up (250 m/s: cycles of T = 24.4 ms), ramp 10 ms, hold 20 ms, three cycles,
// glue 48 kg/m^3 bonded when the cycles start, damping ratio 0.15 (the 48 kg/m^3 case of inputs/).
const double kPeriod = 6.1 / 250.0;
const std::string kCase = " -sleeper_force 0,0,0 -train_load -train_axle_load 2000 -train_fconst 100 -train_speed 250 -train_ramp 0.01 -train_hold 0.02 "
                          "-train_cycles 3 -bond_model revised -glue_amount 48 -bond_modulus 39e6 -bond_create cycles "
                          "-contact_damping_ratio 0.15 -checkpoint_at_end false";

}  // namespace

TEST(LoadCase, ProtocolBondsAtTheCyclesStartAndEveryCycleClosesItsBudget) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("load_case_np" + std::to_string(P));
  if (world_rank() == 0) {  // a restarted run keeps the old series rows up to its step: start clean
    std::filesystem::remove_all(dir);
    mkdir(dir.c_str(), 0755);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  const long long bed_steps = 40000;
  {
    // Bed preparation, short and damped (the cycles' load is ten times the seating force).
    auto bed = test::make_sim(PETSC_COMM_WORLD, bed_scene(dir + "/bed") + " -sleeper_force 0,0,-10 -contact_damping_ratio 0.3 "
                                                    "-time_local_damping 0.3 -time_steps " + std::to_string(bed_steps) +
                                                    " -checkpoint_at_end true -checkpoint_file " + dir + "/bed.h5");
    ASSERT_TRUE(bed);
    ASSERT_EQ(bed->run(), 0);
  }
  const std::string restart = " -checkpoint_restart " + dir + "/bed.h5";
  auto run_case = [&](MPI_Comm comm, const std::string& out, std::vector<double>& state, double& t_bed, double& dt) {
    auto probe = test::make_sim(comm, bed_scene(out) + kCase + restart + " -time_steps " + std::to_string(bed_steps));
    ASSERT_TRUE(probe);
    t_bed = probe->time();
    dt = probe->dt();
    EXPECT_FALSE(probe->cycles_started());
    EXPECT_FALSE(probe->bonds_created()) << "-bond_create cycles: no bonds during ramp and hold";
    probe.reset();
    // The bonds stiffen the bed (the time step halves): the run ends by -train_stop_at_end.
    const long long bound = bed_steps + 10000000;
    auto sim = test::make_sim(comm, bed_scene(out) + kCase + restart + " -train_stop_at_end -time_steps " + std::to_string(bound));
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    EXPECT_LT(sim->step_index(), bound);
    EXPECT_GE(sim->time(), t_bed + 0.03 + 3 * kPeriod) << "three cycles after ramp and hold";
    EXPECT_LT(sim->time(), t_bed + 0.03 + 3 * kPeriod + 2 * sim->dt()) << "and stopped at the first step after them";
    EXPECT_TRUE(sim->cycles_started());
    EXPECT_TRUE(sim->bonds_created());
    EXPECT_NEAR(sim->train_origin(), t_bed, 0.0);
    state = test::gather_state(*sim);
    const double z = sim->walls().back().x.z();
    state.push_back(sim->settlement_reference());
    state.push_back(z);
  };
  std::vector<double> world;
  double t_bed = 0.0, dt = 0.0;
  run_case(PETSC_COMM_WORLD, dir + "/case", world, t_bed, dt);
  if (HasFatalFailure()) return;

  if (world_rank() == 0) {
    auto s = read_series(dir + "/case/series.csv");
    const std::vector<double>& cyc = s["train_cycle"];
    ASSERT_FALSE(cyc.empty());
    // Rows at the cycle boundaries: the first row of cycles 0, 1, 2 and of the rest after them.
    std::vector<std::size_t> start;
    for (std::size_t k = 0; k < cyc.size(); ++k)
      if (cyc[k] >= 0 && (k == 0 || cyc[k] != cyc[k - 1])) start.push_back(k);
    ASSERT_EQ(start.size(), 4u) << "rows at the start of cycles 0, 1, 2 and after cycle 3";
    for (int c = 0; c < 4; ++c) EXPECT_EQ(cyc[start[c]], (double)c);
    // The budget restarts at zero at the first step of cycle 0 (the row is written after the reset).
    const std::size_t k0 = start[0];
    for (const char* term : {"slip", "dashpot", "local_damping", "release", "bond_break", "body_work", "boundary_work", "residual"})
      EXPECT_EQ(s[term][k0], 0.0) << term << " at the cycles' start";
    EXPECT_NEAR(s["time"][k0], t_bed + 0.03, dt) << "the cycles start after ramp and hold";
    EXPECT_GT(s["bonds"][k0], 0.0) << "the bed is bonded when the cycles start";
    EXPECT_EQ(s["bonds"][k0 - 1], 0.0) << "and not before";
    EXPECT_EQ(s["settlement"][k0], 0.0);
    EXPECT_TRUE(std::isnan(s["settlement"][k0 - 1])) << "no settlement before the cycles";
    // Every cycle closes its own budget: d(input) = d(stored) + d(dissipated), the input being the
    // load's and gravity's work on the sleeper and the spheres.
    auto stored = [&](std::size_t k) { return s["kinetic"][k] + s["strain"][k] + s["bond_strain"][k]; };
    auto dissipated = [&](std::size_t k) {
      return s["slip"][k] + s["dashpot"][k] + s["local_damping"][k] + s["release"][k] + s["bond_break"][k];
    };
    auto input = [&](std::size_t k) { return s["body_work"][k] + s["boundary_work"][k]; };
    for (int c = 0; c < 3; ++c) {
      const std::size_t a = start[c], b = start[c + 1];
      const double work = input(b) - input(a), out = stored(b) - stored(a) + dissipated(b) - dissipated(a);
      EXPECT_GT(work, 0.0) << "the load does net work on the bed in every cycle";
      // Scale: the cycle's energy turnover, the work in or the dissipation, whichever is larger
      // (in the first cycle the young bed still releases stored energy).
      const double turnover = std::max(work, dissipated(b) - dissipated(a));
      EXPECT_LT(std::abs(work - out), 1e-4 * turnover) << "cycle " << c << ": work in " << work << " J, out " << out << " J";
      EXPECT_GT(s["dashpot"][b] - s["dashpot"][a], 0.0) << "cycle " << c << " dissipates";
      std::printf("cycle %d: work in %.6e J, stored change %.6e J, dissipated %.6e J, mismatch %.2e of the turnover, settlement %.4e m\n", c,
                  work, stored(b) - stored(a), dissipated(b) - dissipated(a), std::abs(work - out) / std::max(work, dissipated(b) - dissipated(a)), s["settlement"][b]);
    }
    const std::size_t last = cyc.size() - 1;
    EXPECT_LT(s["relative_residual"][last], 1e-3);
    // Settlement: the reference minus the sleeper's height; the loaded sleeper sank.
    const double ref = world[world.size() - 2], z = world.back();
    EXPECT_EQ(s["settlement"][last], ref - z);
    EXPECT_NEAR(s["sleeper_z"][k0], ref, 0.0) << "the reference is the sleeper's height when the cycles started";
    EXPECT_GT(s["settlement"][last], 0.0);
  }

  // The same case on one rank: bitwise the same bodies, reference and sleeper height.
  if (P > 1) {
    int color;
    MPI_Comm one = test::group_of({1}, color);
    if (one != MPI_COMM_NULL) {
      std::vector<double> single;
      double t1 = 0.0, dt1 = 0.0;
      run_case(one, dir + "/case_one", single, t1, dt1);
      MPI_Comm_free(&one);
      long long first = -1;
      EXPECT_EQ(test::bit_differences(world, single, &first), 0) << "first difference at value " << first;
    }
    MPI_Barrier(PETSC_COMM_WORLD);
  }
}

TEST(LoadCase, ContactCensusCountsBondedAndTouchingPairsOnceAsThePaperDoes) {
  // Spec A29 on five spheres (r = 10 mm, no gravity, D = 0.5 mm, bonds at start):
  //   A-B overlap 0.1 mm and bonded (BB-C): one contact, force k_n x 0.1 mm = 10 N (bond force 0 at creation)
  //   B-C gap 0.1 mm, bonded (BB-N): one contact
  //   S under the sleeper, gap 0.2 mm: a BS-N group of 7 sub-bonds, one sleeper-ballast contact
  //   E on the floor, overlap 0.1 mm: a box-wall contact, in neither category
  // On 1, 2 and 4 ranks the spheres spread over the ranks; each pair is counted once.
  const int P = world_size();
  const std::string dir = test::tmp_dir("load_case_census_np" + std::to_string(P));
  if (world_rank() == 0) {
    std::filesystem::remove_all(dir);
    mkdir(dir.c_str(), 0755);
    std::ofstream(dir + "/five.txt") << "0.1 0.1 0.1 0.01\n0.1199 0.1 0.1 0.01\n0.14 0.1 0.1 0.01\n0.3 0.1 0.2398 0.01\n0.5 0.1 0.0099 0.01\n";
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  auto sim = test::make_sim(PETSC_COMM_WORLD, "-input_file " + dir + "/five.txt -box_lo 0,0,0 -box_hi 0.6,0.2,0.4 -time_gravity 0,0,0 "
                                              "-contact_kn 1e5 -contact_ks 1e5 -sleeper_enable -sleeper_mass 0 -sleeper_center 0.3,0.1,0.3 "
                                              "-sleeper_size 0.1,0.2,0.1 -bond_model revised -glue_critical_size 0.0005 -time_dt 1e-8 -time_steps 1 "
                                              "-output_snapshots false -checkpoint_at_end false -output_dir " + dir);
  ASSERT_TRUE(sim);
  BondCensus bonds;
  long long broken = 0;
  ASSERT_EQ(sim->count_bonds(bonds, broken), 0);
  EXPECT_EQ(bonds.by_type[0] + bonds.by_type[1], 2) << "BB-C and BB-N";
  ASSERT_EQ(sim->run(), 0);
  if (world_rank() != 0) return;
  auto s = read_series(dir + "/series.csv");
  // One step of 1e-8 s (the contact forces are booked by a step; the bodies move ~1e-13 m).
  ASSERT_EQ(s["step"].size(), 2u) << "rows at steps 0 and 1";
  for (std::size_t k : {0, 1}) {
    EXPECT_EQ(s["contacts_ballast_ballast"][k], 2.0) << "A-B (touching and bonded) once, B-C (bonded)";
    EXPECT_EQ(s["stone_pairs_in_contact"][k], 2.0);
    EXPECT_EQ(s["contacts_sleeper_ballast"][k], 1.0) << "the BS-N group of 7 once";
    EXPECT_EQ(s["contacts_box_wall"][k], 1.0);
    EXPECT_EQ(s["contacts_pair"][k], 1.0) << "only A-B touches";
  }
  EXPECT_NEAR(s["max_force_ballast_ballast"][1], 10.0, 1e-5) << "k_n x overlap; the bonds have barely been strained";
  EXPECT_NEAR(s["max_force_sleeper_ballast"][1], 0.0, 1e-9) << "S and the sleeper do not move: its bonds carry no force";
}
