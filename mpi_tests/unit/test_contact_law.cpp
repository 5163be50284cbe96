// Closed-form checks of the linear contact law through the whole engine (physics spec §9):
// T6 restitution, T7 sliding, T12 stability limit, T8 energy conservation, the energy balance.
#include "../test_util.hpp"

#include "dem/physics/timestep.hpp"

#include <cmath>

using namespace dem;
using dem::test::make_sim;

namespace {

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

const double kRho = 2650.0, kR = 0.01;
const double kMass = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;
const double kKn = 5.0e7, kKs = 3.3e7;

std::string base_opts(const std::string& dir) {
  return "-input_density 2650 -box_lo -0.05,-0.05,0 -box_hi 0.05,0.05,0.1 -contact_kn 5e7 -contact_ks 3.3e7 "
         "-output_snapshots false -checkpoint_at_end false -output_dir " + dir;
}

// A sphere hits the floor at v0: e = exp(-pi beta / sqrt(1 - beta^2)) (T6).
double restitution(double beta, double& dashpot_energy) {
  const std::string dir = test::tmp_dir("t6");
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", {{0, 0, kR + 1e-4, kR, 0, 0, -1.0}});
  const double omega = std::sqrt(kKn / kMass);
  const double tc = M_PI / (omega * std::sqrt(1 - beta * beta));
  const double dt = tc / 400.0;
  auto sim = make_sim(PETSC_COMM_WORLD, base_opts(dir) + " -input_file " + dir + ".txt -time_gravity 0,0,0 -contact_friction 0.5" +
                                            " -contact_damping_ratio " + num(beta) + " -time_dt " + num(dt) +
                                            " -time_steps 2000");
  if (!sim) return -1;
  EXPECT_EQ(sim->run(), 0);
  EnergyReport r;
  EXPECT_EQ(sim->energy_report(r), 0);
  dashpot_energy = r.acc.dashpot;
  return sim->bodies().v[0].z() / 1.0;
}

}  // namespace

TEST(ContactLaw, T6RestitutionMatchesClosedForm) {
  for (double beta : {0.01, 0.10, 0.15}) {
    double e_dash = 0;
    const double e = restitution(beta, e_dash);
    const double expected = std::exp(-M_PI * beta / std::sqrt(1 - beta * beta));
    EXPECT_NEAR(e / expected, 1.0, 0.005) << "beta " << beta;
    const double dash_expected = 0.5 * kMass * 1.0 * (1 - expected * expected);
    EXPECT_NEAR(e_dash / dash_expected, 1.0, 0.01) << "beta " << beta;
  }
}

TEST(ContactLaw, T7SlidingStopsAtClosedFormDistance) {
  const std::string dir = test::tmp_dir("t7");
  const double mu = 0.5, g = 9.81, v0 = 0.5;
  const double z0 = kR - kMass * g / kKn;  // resting overlap: no normal oscillation
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", {{-0.04, 0, z0, kR, v0, 0, 0}});
  const double dt = 0.02 * std::sqrt(kMass / kKn);
  const double t_stop = v0 / (mu * g);
  const int steps = (int)(1.2 * t_stop / dt);
  auto sim = make_sim(PETSC_COMM_WORLD, base_opts(dir) + " -input_file " + dir + ".txt -input_lock_rotation -contact_damping_ratio 0" +
                                            " -contact_friction 0.5 -time_dt " + num(dt) + " -time_steps " + num(steps) +
                                            " -output_series_every 1000");
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  const double dist = sim->bodies().x[0].x() + 0.04;
  EXPECT_NEAR(dist / (v0 * v0 / (2 * mu * g)), 1.0, 0.005);
  EXPECT_LT(std::abs(sim->bodies().v[0].x()), 1e-3 * v0);
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  EXPECT_NEAR(r.acc.slip / (0.5 * kMass * v0 * v0), 1.0, 0.005);
  EXPECT_LT(r.relative_residual, 1e-3);
}

namespace {
// A sphere squeezed between floor and ceiling (two springs k_n, permanently engaged: the preload
// overlap is 10^4 times the oscillation amplitude), kicked. Energy of the oscillation about the
// static state, E_osc = E_kin + E_strain - E_static, over `steps` steps.
std::vector<double> squeezed_oscillation(double dt_factor, double beta, int steps) {
  const std::string dir = test::tmp_dir("t12");
  const double delta0 = 2e-5;
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", {{0, 0, kR - delta0, kR, 0, 0, 1e-4}});
  const double k = 2 * kKn;
  const double dt = dt_factor * phys::critical_step_spring(kMass, k, beta);
  auto sim = make_sim(PETSC_COMM_WORLD, "-input_density 2650 -box_lo -0.05,-0.05,0 -box_hi 0.05,0.05," + num(2 * (kR - delta0)) +
                                            " -contact_kn 5e7 -contact_ks 3.3e7 -output_snapshots false -checkpoint_at_end false -output_dir " + dir +
                                            " -input_file " + dir + ".txt -time_gravity 0,0,0 -contact_damping_ratio " + num(beta) +
                                            " -time_force_dt -time_dt " + num(dt) + " -time_steps " + num(steps));
  std::vector<double> e;
  if (!sim) return e;
  const double e_static = kKn * delta0 * delta0;  // two springs at delta0
  for (int s = 0; s < steps; ++s) {
    sim->step();
    EnergyReport r;
    sim->energy_report(r);
    e.push_back(r.stored.kinetic + r.stored.strain - e_static);
    if (std::abs(sim->bodies().x[0].z() - (kR - delta0)) > 0.5 * delta0) break;  // would separate
  }
  return e;
}
double max_of(const std::vector<double>& e, std::size_t b, std::size_t n) {
  double m = 0;
  for (std::size_t k = b; k < std::min(e.size(), b + n); ++k) m = std::max(m, std::abs(e[k]));
  return m;
}
}  // namespace

TEST(ContactLaw, T12StableBelowAndDivergentAboveCriticalStep) {
  for (double beta : {0.0, 0.10}) {
    const auto stable = squeezed_oscillation(0.95, beta, 1000);
    ASSERT_EQ(stable.size(), 1000u) << "beta " << beta << ": the spring must stay engaged";
    EXPECT_LT(max_of(stable, 900, 100), 1.5 * max_of(stable, 0, 100)) << "beta " << beta;
    const auto divergent = squeezed_oscillation(1.05, beta, 1000);
    EXPECT_GT(max_of(divergent, 0, 1000), 10.0 * max_of(divergent, 0, 3)) << "beta " << beta;
  }
}

TEST(ContactLaw, T12UserStepAboveEstimateIsRefused) {
  const std::string dir = test::tmp_dir("t12r");
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", {{0, 0, kR, kR}});
  test::set_options(base_opts(dir) + " -input_file " + dir + ".txt -time_dt 1e-3");
  io::RunOptions o;
  ASSERT_EQ(read_run_options(PETSC_COMM_WORLD, o), 0);
  Simulation sim;
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  const PetscErrorCode err = sim.setup(PETSC_COMM_WORLD, o);
  PetscPopErrorHandler();
  EXPECT_NE(err, 0);
}

TEST(ContactLaw, T8EnergyDriftOfConservativeClusterIsTiny) {
  // 27 spheres overlapping on a compressed lattice in a tight box; beta = 0, mu large (no slip).
  const std::string dir = test::tmp_dir("t8");
  std::vector<std::vector<double>> rows;
  const double s = 2 * kR * 0.999;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        const double jit = 1e-6 * ((i * 7 + j * 3 + k * 5) % 11 - 5);
        rows.push_back({kR * 0.999 + i * s + jit, kR * 0.999 + j * s - jit, kR * 0.999 + k * s + 0.5 * jit, kR, 1e-3 * ((i + 2 * j) % 3 - 1),
                        1e-3 * ((j + k) % 3 - 1), 1e-3 * ((i + k) % 3 - 1)});
      }
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", rows);
  const double L = 3 * s + 2 * kR * 0.999 - s;  // walls touch the outer spheres with the same overlap
  const double dt = 0.1 * std::sqrt(kMass / kKn) / 3;
  const int steps = 100000;
  auto sim = make_sim(PETSC_COMM_WORLD, "-input_density 2650 -box_lo 0,0,0 -box_hi " + num(L) + "," + num(L) + "," +
                                            num(L) + " -contact_kn 5e7 -contact_ks 3.3e7 -contact_friction 100 -contact_damping_ratio 0" +
                                            " -time_gravity 0,0,0 -input_file " + dir + ".txt -time_dt " + num(dt) +
                                            " -time_steps " + num(steps) + " -output_snapshots false -checkpoint_at_end false -output_dir " + dir);
  ASSERT_TRUE(sim);
  const int window = steps / 100;
  double first = 0, last = 0;
  for (int st = 0; st < steps; ++st) {
    ASSERT_EQ(sim->step(), 0);
    if (st < window || st >= steps - window) {
      EnergyReport r;
      sim->energy_report(r);
      const double e = r.stored.kinetic + r.stored.strain;
      (st < window ? first : last) += e / window;
      if (st == 0) {
        EXPECT_DOUBLE_EQ(r.acc.slip, 0.0);  // everything sticks
      }
    }
  }
  EXPECT_LT(std::abs(last - first) / first, 1e-4) << "first " << first << " last " << last;
}

TEST(EnergyBudget, SettlingBedClosesAndAMissingTermBreaksIt) {
  const std::string dir = test::tmp_dir("balance");
  const std::string opts = "-input_generate lattice -input_lattice 8,6,6 -input_spacing 0.011 -input_origin 0.0055,0.0055,0.0055 "
                           "-input_radius_min 0.004 -input_radius_max 0.005 -input_jitter 0.0004 -input_density 2650 "
                           "-box_lo 0,0,0 -box_hi 0.088,0.066,0.2 -contact_kn 1e6 -contact_ks 6.6e5 -contact_damping_ratio 0.1 "
                           "-time_steps 20000 -time_safety 0.1 -output_snapshots false -checkpoint_at_end false -output_series_every 5000 -output_dir " + dir;
  auto sim = make_sim(PETSC_COMM_WORLD, opts);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  EXPECT_GT(r.acc.body_work, 0.0);
  EXPECT_GT(r.acc.dashpot, 0.0);
  EXPECT_GT(r.acc.slip, 0.0);
  EXPECT_LT(r.relative_residual, 1e-3) << "residual " << r.residual << " of " << r.acc.body_work;
  for (const char* term : {"dashpot", "slip"}) {
    auto broken = make_sim(PETSC_COMM_WORLD, opts + " -energy_debug_skip " + term);
    ASSERT_TRUE(broken);
    ASSERT_EQ(broken->run(), 0);
    EnergyReport rb;
    ASSERT_EQ(broken->energy_report(rb), 0);
    EXPECT_GT(rb.relative_residual, 1e-3) << "without " << term;
  }
}
