// Numerical stability at the extremes (issue 6): every run either stays finite with a bounded
// energy residual or stops with a clear error (the diverging and refused cases are in
// regression/test_bad_input.sh, since a detected divergence aborts the job).
//  - time step from 0.1 to 0.99 of the closed-form critical step of a permanently engaged spring
//    (a bonded pair, spec T12): bounded energy;
//  - bond-to-contact stiffness ratios of 1e-4 and 1e4 with the automatic step;
//  - friction 0 and 10 (the release term keeps the balance closed);
//  - glue from 0 to the largest accepted amount;
//  - radii from 1 mm to 100 mm in one scene.
// Serial physics: the np1 instance runs them.
#include "../test_util.hpp"

#include "dem/physics/bond_geometry.hpp"

#include <cmath>
#include <algorithm>
#include <fstream>

using namespace dem;

namespace {

class Extremes : public ::testing::Test {
 protected:
  void SetUp() override {
    if (test::world_size() > 1) GTEST_SKIP() << "serial test: run by the np1 instance";
  }
  MPI_Comm comm_ = PETSC_COMM_WORLD;
};

/// E_kin + E_strain + E_bond at every series row of `dir`.
std::vector<double> stored_energy_series(const std::string& dir) {
  std::ifstream f(dir + "/series.csv");
  std::string line;
  std::getline(f, line);
  std::vector<double> e;
  while (std::getline(f, line)) {
    double c[6];
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &c[0], &c[1], &c[2], &c[3], &c[4], &c[5]) == 6) e.push_back(c[3] + c[4] + c[5]);
  }
  return e;
}

const double R = 0.01;

}  // namespace

TEST_F(Extremes, TimeStepUpToNearlyTheCriticalOneStaysBounded) {
  // Two free spheres bonded at a 0.2 mm gap (BB-N), no linear contact, no damping, no gravity,
  // moving apart at 1 mm/s: an undamped axial spring K_n on m* = m/2, dt_c = 2 sqrt(m*/K_n).
  const std::string base = test::tmp_dir("extremes_dt");
  const double g = 0.0002, D = 0.0005, E = 39e6;
  test::write_particles(comm_, base + ".txt", {{0.04, 0.05, 0.05, R, -0.001, 0, 0}, {0.04 + 2 * R + g, 0.05, 0.05, R, 0.001, 0, 0}});
  const phys::BondGeometry b = phys::bond_geometry(R, R, g, D, E, 1.5, false);
  const double m = 2650.0 * 4.0 / 3.0 * M_PI * R * R * R;
  const double dt_c = 2.0 * std::sqrt(0.5 * m / b.Kn());
  for (double f : {0.1, 0.5, 0.9, 0.99}) {
    const double dt = f * dt_c;
    char dir[256], opts[768];
    std::snprintf(dir, sizeof dir, "%s_%g", base.c_str(), f);
    std::snprintf(opts, sizeof opts,
                  "-input_file %s.txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 -bond_model revised "
                  "-glue_critical_size %g -bond_modulus %g -contact_damping_ratio 0 -time_dt %.17g -time_force_dt "
                  "-time_steps 20000 -output_series_every 50 -output_snapshots false -checkpoint_at_end false -output_dir %s",
                  base.c_str(), D, E, dt, dir);
    auto sim = test::make_sim(comm_, opts);
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0) << "f = " << f;
    const std::vector<double> e = stored_energy_series(dir);
    ASSERT_GT(e.size(), 300u);
    // Below dt_c velocity Verlet is stable: the energy measured with full-step velocities only
    // oscillates, between E and E / (1 - (omega dt / 2)^2) = E / (1 - f^2) (5.3 at f = 0.9, 50 at
    // 0.99: the closed form of the scheme's shadow energy), and does not grow.
    const std::size_t half = e.size() / 2;
    const double lo = *std::min_element(e.begin(), e.end());
    const double hi_first = *std::max_element(e.begin(), e.begin() + half);
    const double hi_last = *std::max_element(e.begin() + half, e.end());
    const double hi = std::max(hi_first, hi_last);
    EXPECT_TRUE(std::isfinite(hi)) << "f = " << f;
    EXPECT_LT(hi, 1.05 / (1.0 - f * f) * lo) << "f = " << f << ": energy between " << lo << " and " << hi;
    EXPECT_LT(hi_last, 1.01 * hi_first) << "f = " << f << ": the energy grows";
  }
}

TEST_F(Extremes, BondToContactStiffnessRatiosFrom1em4To1e4) {
  // A bonded cube falling on the floor (contacts with the floor and between the spheres) with the
  // automatic step: the step follows the stiffest spring, the run stays finite and balanced.
  const std::string base = test::tmp_dir("extremes_ratio");
  std::vector<std::vector<double>> rows;
  const double edge = 2 * R - 2e-6;
  for (int k = 0; k < 8; ++k)
    rows.push_back({0.05 + ((k & 1) - 0.5) * edge, 0.05 + (((k >> 1) & 1) - 0.5) * edge, 0.0102 + R + ((k >> 2) & 1) * edge, R,
                    0.1 * std::sin(k + 1.0), 0.1 * std::cos(2.0 * k), 0.0});
  test::write_particles(comm_, base + ".txt", rows);
  // K_n of a BB-C bond here is about 4 pi E* R* = 0.0628 E* [N/m]; k_n = 5e6 N/m.
  for (const char* modulus : {"8e3", "8e11"}) {
    auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -contact_kn 5e6 -contact_ks 3.3e6 "
                                     "-bond_model revised -glue_critical_size 0.0005 -contact_damping_ratio 0.1 -bond_modulus " +
                                         std::string(modulus) +
                                         " -time_steps 4000 -output_snapshots false -checkpoint_at_end false -output_dir " + base);
    ASSERT_TRUE(sim);
    const double ratio = sim->bonds().pairs.bond(0).Kn() / 5e6;
    EXPECT_TRUE(ratio < 2e-4 || ratio > 5e3) << "stiffness ratio " << ratio;
    ASSERT_EQ(sim->run(), 0) << "E* " << modulus;
    EnergyReport r;
    ASSERT_EQ(sim->energy_report(r), 0);
    EXPECT_TRUE(std::isfinite(r.stored.kinetic) && std::isfinite(r.stored.bond_strain));
    EXPECT_LT(r.relative_residual, 1e-2) << "E* " << modulus << " (bond/contact " << ratio << ")";
  }
}

TEST_F(Extremes, FrictionZeroAndTenKeepTheBalance) {
  // ~500 spheres rain onto the floor and pile up: slip dominates at mu = 0.5, vanishes at 0, and
  // at 10 the shear springs store much energy that contacts release when they open.
  const std::string base = test::tmp_dir("extremes_friction");
  for (const char* mu : {"0", "10"}) {
    auto sim = test::make_sim(comm_, std::string("-input_generate lattice -input_lattice 10,8,6 -input_spacing 0.0101 "
                                                 "-input_origin 0.00505,0.00505,0.0051 -input_radius_min 0.0035 -input_radius_max 0.005 "
                                                 "-input_jitter 0.0003 -input_velocity_noise 0.3 -box_lo 0,0,0 -box_hi 0.101,0.0808,0.1 "
                                                 "-contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2 -time_gravity 0,0,-40 "
                                                 "-time_steps 6000 -output_snapshots false -checkpoint_at_end false -contact_friction ") +
                                         mu + " -output_dir " + base);
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0) << "mu " << mu;
    EnergyReport r;
    ASSERT_EQ(sim->energy_report(r), 0);
    if (std::string(mu) == "0") EXPECT_EQ(r.acc.slip, 0.0);
    else EXPECT_GT(r.acc.release, 0.0) << "high friction: opening contacts release shear energy";
    EXPECT_LT(r.relative_residual, 1e-2) << "mu " << mu << ": residual " << r.residual;
  }
}

TEST_F(Extremes, GlueFromNoneToTheLargestAccepted) {
  // -glue_critical_size up to -glue_max_relative_size x the smallest radius (accepted; above it
  // the run stops with a message naming the option, regression/test_bad_input.sh).
  const std::string base = test::tmp_dir("extremes_glue");
  std::vector<std::vector<double>> rows;
  for (int k = 0; k < 8; ++k)
    rows.push_back({0.05 + ((k & 1) - 0.5) * 0.0201, 0.05 + (((k >> 1) & 1) - 0.5) * 0.0201, 0.05 + (((k >> 2) & 1) - 0.5) * 0.0201, R,
                    0.05 * std::sin(k + 1.0), 0.0, 0.05 * std::cos(k + 2.0)});
  test::write_particles(comm_, base + ".txt", rows);
  long long previous = -1;
  for (double D : {0.0, 1e-9, 1e-4, 5e-4, 0.25 * R}) {
    char opts[400];
    std::snprintf(opts, sizeof opts, "-input_file %s.txt -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 -bond_model revised "
                                     "-glue_critical_size %g -time_steps 2000 -output_snapshots false -checkpoint_at_end false -output_dir %s",
                  base.c_str(), D, base.c_str());
    auto sim = test::make_sim(comm_, opts);
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0) << "D " << D;
    BondCensus c;
    long long broken = 0;
    ASSERT_EQ(sim->count_bonds(c, broken), 0);
    const long long n = c.by_type[0] + c.by_type[1];
    // Gaps of 0.1 mm on the edges, 8.4 mm on the face diagonals: no glue, no bonds; from D > 0.1 mm
    // the 12 edges; at D = 2.5 mm still not the diagonals.
    EXPECT_EQ(n, D > 1e-4 ? 12 : 0) << "D " << D;
    EXPECT_GE(n, previous);
    previous = n;
    EnergyReport r;
    ASSERT_EQ(sim->energy_report(r), 0);
    EXPECT_TRUE(std::isfinite(r.residual));
    EXPECT_LT(r.relative_residual, 1e-2) << "D " << D;
  }
}

TEST_F(Extremes, RadiiFrom1mmTo100mmInOneScene) {
  // One 100 mm boulder resting on the floor among 1 mm grains raining down: the multi-level
  // neighbour grid keeps the search local (the uniform grid would test every grain against every
  // grain in 200 mm cells), and the run is finite and balanced.
  const std::string base = test::tmp_dir("extremes_radii");
  std::vector<std::vector<double>> rows = {{0.15, 0.15, 0.1, 0.1}};
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      for (int k = 0; k < 3; ++k) rows.push_back({0.01 + 0.0025 * i, 0.01 + 0.0025 * j, 0.002 + 0.0025 * k, 0.001});
  test::write_particles(comm_, base + ".txt", rows);
  auto sim = test::make_sim(comm_, "-input_file " + base + ".txt -box_lo 0,0,0 -box_hi 0.3,0.3,0.3 -contact_kn 1e4 -contact_ks 6.6e3 "
                                   "-contact_damping_ratio 0.3 -time_steps 1500 -output_snapshots false -checkpoint_at_end false "
                                   "-output_dir " + base);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  long long n = 0;
  Vec3 p;
  ASSERT_EQ(sim->totals(n, p), 0);
  EXPECT_EQ(n, (long long)rows.size());
  EnergyReport r;
  ASSERT_EQ(sim->energy_report(r), 0);
  EXPECT_TRUE(std::isfinite(r.stored.kinetic));
  EXPECT_LT(r.relative_residual, 1e-2);
}
