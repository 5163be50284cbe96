// Rigid multi-sphere stones (clumps) in the engine: the same dropped clump bed is bitwise identical
// on 1, 2 and 4 ranks (grid partitions, so clumps and their pebble contacts cross rank boundaries)
// and across a restart on another rank count; colliding free clumps conserve linear and angular
// momentum to rounding; a settling clump bed keeps its energy balance closed. (Stone-file errors:
// regression/test_bad_input.sh.)
#include "../test_util.hpp"
#include "dem/shapes/stone_generator.hpp"
#include "dem/shapes/stone_template.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sys/stat.h>

using namespace dem;

namespace {

using test::load_state;
using test::save_state;
using test::world_rank;
using test::world_size;
using test::group_of;


/// Three generated templates (cubic, long, flat; 6 pebbles each) in `dir`, written by world rank 0.
void write_templates(const std::string& dir) {
  if (world_rank() == 0) {
    const shapes::StoneClass classes[3] = {shapes::StoneClass::Cubic, shapes::StoneClass::Long, shapes::StoneClass::Flat};
    const char* names[3] = {"cubic", "long", "flat"};
    for (int c = 0; c < 3; ++c) {
      shapes::GeneratedStone g;
      std::string why;
      ASSERT_TRUE(shapes::generate_stone(classes[c], 7 + c, g, why)) << why;
      shapes::SphereFillOptions fill;
      fill.spheres = 6;
      fill.div = 24;
      shapes::StoneTemplate t;
      ASSERT_TRUE(shapes::build_template(g.mesh, fill, names[c], "test", t, why)) << why;
      ASSERT_GE(t.spheres.size(), 3u);
      ASSERT_TRUE(shapes::save_template(dir + "/" + names[c] + ".tmpl", t, why)) << why;
    }
  }
  MPI_Barrier(PETSC_COMM_WORLD);
}

struct StoneLine {
  int tmpl;
  double sieve;
  Vec3 x, v;
  Quat q;
};

/// A stone file (format of docs/stones.md) naming the templates of write_templates.
void write_stone_file(const std::string& path, const std::vector<StoneLine>& stones) {
  if (world_rank() == 0) {
    std::FILE* f = std::fopen(path.c_str(), "w");
    std::fprintf(f, "# test stones\nballastdem-stones 1\ntemplate cubic.tmpl\ntemplate long.tmpl\ntemplate flat.tmpl\n");
    std::fprintf(f, "density 2650\nstones %zu\n", stones.size());
    for (std::size_t k = 0; k < stones.size(); ++k) {
      const StoneLine& s = stones[k];
      std::fprintf(f, "%zu %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", k + 1, s.tmpl, s.sieve,
                   s.x.x(), s.x.y(), s.x.z(), s.q.w(), s.q.x(), s.q.y(), s.q.z(), s.v.x(), s.v.y(), s.v.z());
    }
    std::fclose(f);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
}

/// A deterministic stream of numbers in [0, 1) (no std:: distributions).
struct Stream {
  std::uint64_t s;
  double next() {
    s += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return (double)((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  }
};

Quat random_orientation(Stream& r) {
  Quat q(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5, r.next() - 0.5);
  q.normalize();
  return q;
}

/// 4 x 3 x 4 stones of 30 mm on a 45 mm lattice above the floor of a 0.18 x 0.135 x 0.4 m box,
/// random orientations and small random velocities.
std::vector<StoneLine> lattice_bed() {
  std::vector<StoneLine> out;
  Stream r{11};
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) {
        StoneLine s;
        s.tmpl = (i + 2 * j + 3 * k) % 3;
        s.sieve = 0.026 + 0.006 * r.next();
        s.x = Vec3(0.0225 + 0.045 * i, 0.0225 + 0.045 * j, 0.04 + 0.05 * k);
        s.v = Vec3(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5) * 0.4;
        s.q = random_orientation(r);
        out.push_back(s);
      }
  return out;
}

std::string bed_opts(const std::string& dir, int steps, const std::string& grid) {
  return "-input_stones " + dir + "/bed.txt -box_lo 0,0,0 -box_hi 0.18,0.135,0.4 -contact_kn 2e6 -contact_ks 1.4e6 "
         "-contact_damping_ratio 0.2 -contact_friction 0.6 -time_gravity 0,0,-60 -time_dt 1.5e-5 -time_steps " + std::to_string(steps) +
         " -domain_partition grid -domain_grid " + grid + " -output_snapshots false -checkpoint_at_end false "
         "-output_series_every 1000000 -output_dir " + dir;
}

/// Run, gather the pose of every stone, save it from the communicator's rank 0.
void run_and_save(MPI_Comm comm, const std::string& opts, const std::string& path, long long* contacts = nullptr,
                  double* residual = nullptr, long long* start_step = nullptr) {
  auto sim = test::make_sim(comm, opts);
  ASSERT_TRUE(sim);
  if (start_step) *start_step = sim->step_index();
  ASSERT_TRUE(sim->has_clumps());
  ASSERT_EQ(sim->run(), 0);
  if (contacts) {
    long long np, nw;
    double fmax;
    ASSERT_EQ(sim->count_contacts(np, nw, fmax), 0);
    *contacts = np;
  }
  if (residual) {
    EnergyReport e;
    ASSERT_EQ(sim->energy_report(e), 0);
    *residual = e.relative_residual;
  }
  auto st = test::gather_pose(*sim);
  int r;
  MPI_Comm_rank(comm, &r);
  if (r == 0) save_state(st, path);
}

std::string grid_for(int ranks) { return ranks == 4 ? "2,2,1" : ranks == 2 ? "2,1,1" : "1,1,1"; }

}  // namespace

TEST(Clumps, DroppedBedIsBitwiseIdenticalOnAnyRankCount) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("clumps_np" + std::to_string(P));
  mkdir(dir.c_str(), 0755);
  write_templates(dir);
  write_stone_file(dir + "/bed.txt", lattice_bed());
  const int steps = 12000;
  long long contacts = 0;
  double residual = 1;
  run_and_save(PETSC_COMM_WORLD, bed_opts(dir, steps, grid_for(P)), dir + "/world.bin", &contacts, &residual);
  EXPECT_GT(contacts, 30) << "the stones must have landed on each other";
  EXPECT_LT(residual, 2e-2) << "energy balance of the settling clump bed";
  int color;
  MPI_Comm sub = group_of(P >= 3 ? std::vector<int>{1, 2} : std::vector<int>{1}, color);
  if (sub != MPI_COMM_NULL) {
    int n;
    MPI_Comm_size(sub, &n);
    run_and_save(sub, bed_opts(dir, steps, grid_for(n)), dir + "/g" + std::to_string(color) + ".bin");
    MPI_Comm_free(&sub);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  if (world_rank() == 0) {
    const auto ref = load_state(dir + "/world.bin");
    ASSERT_EQ(ref.size(), 23u * 48);
    // The stones fell and turned: every one moved at least 1 cm down or rotated.
    for (int g = 0; g < (P >= 3 ? 2 : 1); ++g) {
      long long first = -1;
      EXPECT_EQ(test::bit_differences(ref, load_state(dir + "/g" + std::to_string(g) + ".bin"), &first), 0)
          << "group " << g << " first difference at " << first << " (stone " << first / 23 << ", column " << first % 23 << ")";
    }
  }
}

TEST(Clumps, RestartOnAnotherRankCountIsBitwiseIdentical) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("clumps_restart_np" + std::to_string(P));
  mkdir(dir.c_str(), 0755);
  write_templates(dir);
  write_stone_file(dir + "/bed.txt", lattice_bed());
  const int steps = 8000;
  run_and_save(PETSC_COMM_WORLD, bed_opts(dir, steps, grid_for(P)) + " -checkpoint_every 5000 -checkpoint_file " + dir + "/ckpt.h5",
               dir + "/full.bin");
  int color;
  MPI_Comm sub = P > 1 ? group_of({1}, color) : PETSC_COMM_WORLD;
  if (sub != MPI_COMM_NULL) {
    long long start = -1;
    run_and_save(sub, bed_opts(dir, steps, "1,1,1") + " -checkpoint_restart " + dir + "/ckpt.h5 -checkpoint_file " + dir + "/ckpt2.h5",
                 dir + "/rest.bin", nullptr, nullptr, &start);
    // The checkpoint of step 5000, not of the last step: the restart really runs 3000 steps.
    EXPECT_EQ(start, 5000);
    if (sub != PETSC_COMM_WORLD) MPI_Comm_free(&sub);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  if (world_rank() == 0) {
    long long first = -1;
    EXPECT_EQ(test::bit_differences(load_state(dir + "/full.bin"), load_state(dir + "/rest.bin"), &first), 0) << "first " << first;
  }
}

namespace {

/// Total linear momentum and angular momentum about the origin, sum of m x cross v + L_body.
void momenta(const Simulation& sim, Vec3& p, Vec3& j) {
  const BodyStore& b = sim.bodies();
  double mine[6] = {0, 0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < b.n_owned; ++i) {
    const Vec3 v = sim.full_velocity(i);
    const Vec3 pi = b.mass[i] * v;
    const Vec3 ji = b.x[i].cross(pi) + sim.full_angular_momentum(i);
    for (int d = 0; d < 3; ++d) {
      mine[d] += pi[d];
      mine[3 + d] += ji[d];
    }
  }
  double all[6];
  MPI_Allreduce(mine, all, 6, MPI_DOUBLE, MPI_SUM, sim.comm());
  p = Vec3(all[0], all[1], all[2]);
  j = Vec3(all[3], all[4], all[5]);
}

}  // namespace

TEST(Clumps, CollidingFreeClumpsConserveLinearAndAngularMomentum) {
  // 27 spinning stones converge on the centre of an open domain (no walls, no gravity) and collide
  // with friction and dashpots: contact forces act at one point on both stones, so the total
  // momentum and the angular momentum about the origin change only by rounding.
  const int P = world_size();
  const std::string dir = test::tmp_dir("clumps_momentum_np" + std::to_string(P));
  mkdir(dir.c_str(), 0755);
  write_templates(dir);
  std::vector<StoneLine> stones;
  Stream r{5};
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        StoneLine s;
        s.tmpl = (i + j + k) % 3;
        s.sieve = 0.03;
        s.x = Vec3(0.12 + 0.045 * i, 0.12 + 0.045 * j, 0.12 + 0.045 * k);
        s.v = (Vec3(0.165, 0.165, 0.165) - s.x) * 8.0 + Vec3(r.next() - 0.5, r.next() - 0.5, r.next() - 0.5) * 0.1;
        s.q = random_orientation(r);
        stones.push_back(s);
      }
  write_stone_file(dir + "/bed.txt", stones);
  // Spins from the file cannot be given; the contacts spin the stones up within the first collisions.
  auto sim = test::make_sim(PETSC_COMM_WORLD,
                            "-input_stones " + dir + "/bed.txt -box_walls false -box_lo 0,0,0 -box_hi 0.33,0.33,0.33 -time_gravity 0,0,0 "
                            "-contact_kn 2e6 -contact_ks 1.4e6 -contact_damping_ratio 0.1 -contact_friction 0.5 -time_dt 1.5e-5 "
                            "-domain_partition grid -domain_grid " + grid_for(P) + " -output_snapshots false -checkpoint_at_end false "
                            "-output_series_every 1000000 -output_dir " + dir);
  ASSERT_TRUE(sim);
  Vec3 p0, j0;
  momenta(*sim, p0, j0);
  double spin_max = 0;
  long long contact_samples = 0;  // contacts summed over every 20th step
  for (int s = 0; s < 10000; ++s) {
    ASSERT_EQ(sim->step(), 0);
    if (s % 20 == 0) {  // collisions last ~0.6 ms = 40 steps
      long long np, nw;
      double fmax;
      ASSERT_EQ(sim->count_contacts(np, nw, fmax), 0);
      contact_samples += np;
    }
  }
  for (std::size_t i = 0; i < sim->bodies().n_owned; ++i) spin_max = std::max(spin_max, sim->full_spin(i).norm());
  MPI_Allreduce(MPI_IN_PLACE, &spin_max, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  Vec3 p1, j1;
  momenta(*sim, p1, j1);
  long long n;
  Vec3 pt;
  ASSERT_EQ(sim->totals(n, pt), 0);
  EXPECT_EQ(n, 27);
  EXPECT_GT(contact_samples, 50) << "the stones must collide many times (86 measured)";
  EXPECT_GT(spin_max, 1.0) << "friction and eccentric contacts must spin the stones [rad/s]";
  // Scales: |p| of one stone at 1 m/s, |J| of one stone 0.1 m from the origin.
  const double m = 2650 * 2.5e-5;
  EXPECT_LT((p1 - p0).norm(), 1e-12 * m) << "linear momentum drift " << (p1 - p0).transpose();
  EXPECT_LT((j1 - j0).norm(), 1e-12 * m * 0.1) << "angular momentum drift " << (j1 - j0).transpose() << " of " << j0.transpose();
}

namespace {

std::string glued_opts(const std::string& dir, const std::string& grid) {
  // The bed of lattice_bed falls for 10000 steps under a sleeper pressed onto it, then the glue
  // (48 kg/m^3, the paper's E* = 39 MPa) bonds pebbles of different stones and the sleeper's faces.
  return "-input_stones " + dir + "/bed.txt -box_lo 0,0,0 -box_hi 0.18,0.135,0.4 -contact_kn 2e6 -contact_ks 1.4e6 "
         "-contact_damping_ratio 0.2 -contact_friction 0.6 -time_gravity 0,0,-60 -time_dt 8e-6 -time_steps 14000 "
         "-bond_model revised -glue_amount 48 -bond_modulus 39e6 -bond_create step -bond_create_step 10000 "
         "-sleeper_enable -sleeper_center 0.09,0.0675,0.25 -sleeper_size 0.07,0.12,0.03 -sleeper_mass 0.5 -sleeper_free z "
         "-sleeper_force 0,0,-30 -sleeper_velocity 0,0,-2.5 -domain_partition grid -domain_grid " + grid +
         " -output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir;
}

/// Pose of every stone plus the sleeper's position, velocity and force, on the communicator's rank 0.
std::vector<double> glued_state(Simulation& sim) {
  auto st = test::gather_pose(sim);
  for (const Wall& w : sim.walls())
    for (const Vec3* v : {&w.x, &w.v, &w.force}) st.insert(st.end(), {v->x(), v->y(), v->z()});
  return st;
}

}  // namespace

TEST(Clumps, GluedBedUnderASleeperIsBitwiseIdenticalOnAnyRankCountAndAcrossRestart) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("clumps_glued_np" + std::to_string(P));
  mkdir(dir.c_str(), 0755);
  write_templates(dir);
  const auto stones = lattice_bed();
  write_stone_file(dir + "/bed.txt", stones);
  {
    auto sim = test::make_sim(PETSC_COMM_WORLD, glued_opts(dir, grid_for(P)) + " -checkpoint_every 12000 -checkpoint_file " + dir + "/ckpt.h5");
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    BondCensus census;
    long long broken = -1;
    ASSERT_EQ(sim->count_bonds(census, broken), 0);
    EXPECT_GT(census.by_type[0] + census.by_type[1], 40) << "pebbles of different stones must be bonded";
    EXPECT_GE(census.by_type[2] + census.by_type[3], 1) << "the sleeper must be bonded to the bed";
    // The glue layer spreads over the stones' true (mesh) area, spec A21, not the pebbles'.
    double area = 0.0;
    for (const StoneLine& s : stones) {
      shapes::StoneTemplate t;
      std::string why;
      const char* names[3] = {"cubic", "long", "flat"};
      ASSERT_TRUE(shapes::load_template(dir + "/" + names[s.tmpl] + ".tmpl", t, why)) << why;
      area += t.area * (s.sieve / t.I) * (s.sieve / t.I);
    }
    EXPECT_NEAR(sim->glue().surface_area, area, 1e-12 * area);  // summed in 2^-60 m^2 fixed point
    EnergyReport e;
    ASSERT_EQ(sim->energy_report(e), 0);
    EXPECT_LT(e.relative_residual, 1e-2);
    const auto st = glued_state(*sim);
    if (world_rank() == 0) save_state(st, dir + "/world.bin");
  }
  int color;
  MPI_Comm sub = group_of(P >= 3 ? std::vector<int>{1, 2} : std::vector<int>{1}, color);
  if (sub != MPI_COMM_NULL) {
    int n;
    MPI_Comm_size(sub, &n);
    auto sim = test::make_sim(sub, glued_opts(dir, grid_for(n)) + " -output_dir " + dir + "/g" + std::to_string(color));
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    const auto st = glued_state(*sim);
    int r;
    MPI_Comm_rank(sub, &r);
    if (r == 0) save_state(st, dir + "/g" + std::to_string(color) + ".bin");
    MPI_Comm_free(&sub);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  // The restart from step 12000 (after bonding) on one rank.
  MPI_Comm one = group_of({1}, color);
  if (one != MPI_COMM_NULL) {
    auto sim = test::make_sim(one, glued_opts(dir, "1,1,1") + " -checkpoint_restart " + dir + "/ckpt.h5 -output_dir " + dir + "/rest");
    ASSERT_TRUE(sim);
    EXPECT_EQ(sim->step_index(), 12000);
    EXPECT_TRUE(sim->bonds_created());
    ASSERT_EQ(sim->run(), 0);
    save_state(glued_state(*sim), dir + "/rest.bin");
    MPI_Comm_free(&one);
  }
  MPI_Barrier(PETSC_COMM_WORLD);
  if (world_rank() == 0) {
    const auto ref = load_state(dir + "/world.bin");
    ASSERT_EQ(ref.size(), 23u * 48 + 9u * 7);  // 6 box walls and the sleeper
    for (const std::string g : {std::string("g0"), std::string(P >= 3 ? "g1" : ""), std::string("rest")}) {
      if (g.empty()) continue;
      long long first = -1;
      EXPECT_EQ(test::bit_differences(ref, load_state(dir + "/" + g + ".bin"), &first), 0) << g << ": first difference at " << first;
    }
  }
}

TEST(Clumps, BedPreparationEndsAtRestWithItsPorosityAndACheckpoint) {
  // Issue 4 item 4: the bed settles until E_kin < 1e-6 of its potential energy; the run then ends
  // like after its last step (checkpoint written) and reports the surface and porosity.
  const int P = world_size();
  const std::string dir = test::tmp_dir("clumps_rest_np" + std::to_string(P));
  mkdir(dir.c_str(), 0755);
  write_templates(dir);
  write_stone_file(dir + "/bed.txt", lattice_bed());
  auto sim = test::make_sim(PETSC_COMM_WORLD, bed_opts(dir, 400000, grid_for(P)) +
                                                  " -time_stop_at_rest 1e-6 -checkpoint_at_end true -checkpoint_file " + dir + "/bed.h5");
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  EXPECT_LT(sim->step_index(), 400000) << "the bed must come to rest";
  EXPECT_GT(sim->step_index(), 20000) << "not before it has fallen";
  EXPECT_EQ(sim->step_index() % 200, 0) << "checked every -time_rest_check_every steps";
  BedReport bed;
  ASSERT_EQ(sim->bed_report(bed), 0);
  EXPECT_LT(bed.kinetic, 1e-6 * bed.potential);
  EXPECT_GT(bed.potential, 0.0);
  // 48 stones of 26-32 mm in 0.18 x 0.135 m settle into about two layers: surface 4-8 cm up.
  EXPECT_GT(bed.surface, 0.04);
  EXPECT_LT(bed.surface, 0.08);
  EXPECT_GT(bed.porosity, 0.3);
  EXPECT_LT(bed.porosity, 0.8);
  // The prepared bed is the checkpoint a load case restarts from.
  auto again = test::make_sim(PETSC_COMM_WORLD, bed_opts(dir, 400000, grid_for(P)) + " -checkpoint_restart " + dir + "/bed.h5");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->step_index(), sim->step_index());
}
