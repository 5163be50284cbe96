// Sleeper contacts by face and the fixed energy bins on its faces (app/sleeper_faces.hpp; spec §10,
// A29): classification of face and edge contacts, the slip energy of a sliding sphere landing in
// the bins it crossed and equal to the budget's, energy kept when a contact opens and across a
// checkpoint restart, and the same per-face totals on 1 and 2 ranks.
#include "../test_util.hpp"

#include "dem/app/sleeper_faces.hpp"

#include <hdf5.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sys/stat.h>

using namespace dem;

namespace {

using test::world_rank;
using test::world_size;
using test::group_of;

// A kinematic (fixed) sleeper 0.3 x 0.35 x 0.2 m centred at (0.3, 0.175, 0.3): x in [0.15, 0.45],
// y in [0, 0.35], z in [0.2, 0.4]. Bins 12 x 6: u = y (0.35/12 m), v = x on the bottom (0.05 m).
const Vec3 kCentre(0.3, 0.175, 0.3), kHalf(0.15, 0.175, 0.1);

std::string sleeper_scene(const std::string& dir, const std::string& file) {
  return "-input_file " + file +
         " -box_walls false -box_lo 0,0,0 -box_hi 0.6,0.35,0.6 -domain_margin 0.05 -input_density 2650 -input_lock_rotation "
         "-contact_kn 1e5 -contact_ks 1e5 -contact_friction 0.5 -contact_damping_ratio 0.3 "
         "-sleeper_enable -sleeper_mass 0 -sleeper_center 0.3,0.175,0.3 -sleeper_size 0.3,0.35,0.2 -sleeper_bins 12,6 "
         "-output_snapshots false -checkpoint_at_end false -output_series_every 1000000 -output_dir " + dir;
}

double total(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

/// x of body `id` (any rank owns it), on every rank.
double body_x(const Simulation& sim, GlobalId id) {
  double x = -std::numeric_limits<double>::infinity(), g;
  for (std::size_t i = 0; i < sim.bodies().n_owned; ++i)
    if (sim.bodies().gid[i] == id) x = sim.bodies().x[i].x();
  MPI_Allreduce(&x, &g, 1, MPI_DOUBLE, MPI_MAX, sim.comm());
  return g;
}


}  // namespace

TEST(SleeperFaces, FaceAndEdgeContactsAreClassifiedOnTheirFaces) {
  const std::string dir = test::tmp_dir("sleeper_faces_classify_np" + std::to_string(world_size()));
  const std::string file = dir + "_particles.txt";
  const double r = 0.01, d = 0.009;  // touching with 1 mm overlap
  const double xl = kCentre.x() - kHalf.x(), xr = kCentre.x() + kHalf.x(), zb = kCentre.z() - kHalf.z();
  test::write_particles(PETSC_COMM_WORLD, file,
                        {{xl - d, 0.10, 0.30, r},                  // left (-x face)
                         {xr + d, 0.20, 0.30, r},                  // right (+x face)
                         {0.30, 0.10, zb - d, r},                  // bottom
                         {0.40, 0.25, zb - d, r},                  // bottom
                         {xl - 0.003, 0.30, zb - 0.008, r},        // -x/-z edge, mostly below: bottom
                         {xr + 0.007, 0.05, zb - 0.004, r},        // +x/-z edge, mostly beside: right
                         {0.30, 0.35 + d, 0.30, r},                // +y end: other
                         {0.30, 0.175, 0.10, r}});                 // far from the sleeper
  auto sim = test::make_sim(PETSC_COMM_WORLD, sleeper_scene(dir, file) + " -time_gravity 0,0,0 -time_dt 1e-7 -time_steps 1");
  ASSERT_TRUE(sim);
  // The set-up evaluation leaves no force in the history (as LAMMPS's setup): one tiny step sets it.
  ASSERT_EQ(sim->step(), 0);
  SleeperFaceTable t;
  ASSERT_EQ(sim->sleeper_face_table(t), 0);
  EXPECT_EQ(t.census.contacts[kSleeperLeft], 1);
  EXPECT_EQ(t.census.contacts[kSleeperRight], 2);
  EXPECT_EQ(t.census.contacts[kSleeperBottom], 3);
  EXPECT_EQ(t.census.contacts[kSleeperOther], 1);
  for (int g = 0; g < kSleeperFaceGroups; ++g) {
    EXPECT_EQ(t.census.bonds[g], 0);
    EXPECT_EQ(t.census.contacts_a29[g], t.census.contacts[g]) << "no bonds: A29 counts are the touching contacts";
    EXPECT_GT(t.census.force_max[g], 0.0);
    // The sum is exact in fixed point (its bits do not depend on the partition): each term is
    // truncated to 2^-40 N, so a face with one contact may sum that much below its maximum.
    EXPECT_LE(t.census.force_max[g], t.census.force_sum[g] + (double)t.census.contacts[g] / kFixedScale);
    EXPECT_GE(t.census.force_max[g] * (double)t.census.contacts[g], t.census.force_sum[g]);
  }
  // A face contact with 1 mm overlap: |F_n| = k_n * 1e-3 = 100 N, to the dashpot of the first
  // 1e-7 s (about 0.02 N).
  EXPECT_NEAR(t.census.force_max[kSleeperLeft], 100.0, 0.1);
  const double edge_force = 1e5 * (r - std::hypot(0.003, 0.008));  // the -x/-z edge contact, deeper than 1 mm
  EXPECT_NEAR(t.census.force_max[kSleeperBottom], edge_force, 0.1);
  EXPECT_NEAR(t.census.force_sum[kSleeperBottom], 200.0 + edge_force, 0.3);

  // The snapshot carries the table.
  ASSERT_EQ(sim->write_snapshot(), 0);
  if (world_rank() == 0) {
    hid_t f = H5Fopen((dir + "/snap_000000001.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    hid_t ds = H5Dopen2(f, "/sleeper_faces/slip_energy", H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    hid_t sp = H5Dget_space(ds);
    hsize_t dims[3] = {0, 0, 0};
    EXPECT_EQ(H5Sget_simple_extent_ndims(sp), 3);
    H5Sget_simple_extent_dims(sp, dims, nullptr);
    EXPECT_EQ(dims[0], 3u);
    EXPECT_EQ(dims[1], 12u);
    EXPECT_EQ(dims[2], 6u);
    H5Sclose(sp);
    H5Dclose(ds);
    std::int64_t counts[4] = {0, 0, 0, 0};
    ds = H5Dopen2(f, "/sleeper_faces/contacts", H5P_DEFAULT);
    H5Dread(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, counts);
    H5Dclose(ds);
    EXPECT_EQ(counts[0], 1);
    EXPECT_EQ(counts[1], 2);
    EXPECT_EQ(counts[2], 3);
    EXPECT_EQ(counts[3], 1);
    H5Fclose(f);
  }
}

TEST(SleeperFaces, SlidingSphereSlipLandsInTheBinsItCrossed) {
  const std::string dir = test::tmp_dir("sleeper_faces_slide_np" + std::to_string(world_size()));
  const std::string file = dir + "_particles.txt";
  // Gravity upwards presses the sphere onto the bottom face; it slides in +x from local x = -0.09
  // (bin 1) and stops after v^2/(2 mu g) = 0.10 m (rotation locked and no shear dashpot, which the
  // Coulomb limit does not cap: pure sliding).
  const double r = 0.01, m = 2650 * 4.0 / 3.0 * M_PI * r * r * r, g = 9.81, kn = 1e5;
  const double zb = kCentre.z() - kHalf.z();
  const double x0 = 0.21, y0 = 0.10;
  test::write_particles(PETSC_COMM_WORLD, file, {{x0, y0, zb - r + m * g / kn, r, 1.0, 0.0, 0.0}});
  auto sim = test::make_sim(PETSC_COMM_WORLD, sleeper_scene(dir, file) + " -time_gravity 0,0,9.81 -time_dt 5e-5 -time_steps 5000 -contact_damping_shear 0");
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  EnergyReport rep;
  ASSERT_EQ(sim->energy_report(rep), 0);
  SleeperFaceTable t;
  ASSERT_EQ(sim->sleeper_face_table(t), 0);
  const double x1 = body_x(*sim, 1);
  EXPECT_GT(x1 - x0, 0.08) << "the sphere must slide across several bins";
  EXPECT_GT(rep.acc.slip, 0.8 * 0.5 * m) << "most of the kinetic energy goes into friction";
  const double binned = total(t.slip);
  EXPECT_NEAR(binned, rep.acc.slip, 1e-12 * rep.acc.slip);
  EXPECT_NEAR(t.slip_total[kSleeperBottom], rep.acc.slip, 1e-12 * rep.acc.slip);
  EXPECT_NEAR(total(t.dashpot), rep.acc.dashpot, 1e-12 * rep.acc.dashpot + 1e-300);
  // Bins: u from y, v from x, on the bottom face only; energy exactly in the bins crossed.
  const SleeperFaceGrid& grid = t.grid;
  const int iu = (int)std::floor((y0 - kCentre.y() + kHalf.y()) / (2 * kHalf.y()) * grid.nu);
  const int v_first = (int)std::floor((x0 - kCentre.x() + kHalf.x()) / (2 * kHalf.x()) * grid.nv);
  const int v_last = (int)std::floor((x1 - kCentre.x() + kHalf.x()) / (2 * kHalf.x()) * grid.nv);
  EXPECT_LT(v_first, v_last);
  for (std::size_t k = 0; k < grid.slots(); ++k) {
    const bool bottom = k / grid.bins_per_face() == kSleeperBottom && k != grid.other_slot();
    const int b = (int)(k % grid.bins_per_face()), bu = b / grid.nv, bv = b % grid.nv;
    const bool crossed = bottom && bu == iu && bv >= v_first && bv <= v_last;
    if (crossed) EXPECT_GT(t.slip[k], 0.0) << "bin u " << bu << " v " << bv;
    else EXPECT_EQ(t.slip[k], 0.0) << "slot " << k;
  }
  if (world_rank() == 0)
    std::printf("sliding: slip %.15e J (budget %.15e J), bins v %d..%d, x %.4f -> %.4f m\n", binned, rep.acc.slip, v_first,
                v_last, x0, x1);
}

TEST(SleeperFaces, EnergySurvivesContactOpeningAndRestart) {
  const std::string dir = test::tmp_dir("sleeper_faces_bounce_np" + std::to_string(world_size()));
  const std::string file = dir + "_particles.txt";
  const double r = 0.01, m = 2650 * 4.0 / 3.0 * M_PI * r * r * r, g = 9.81, kn = 1e5;
  const double zb = kCentre.z() - kHalf.z();
  // Moving away from the bottom face and pushed back by gravity: it bounces on the face (contacts
  // open and reopen) while it slides.
  test::write_particles(PETSC_COMM_WORLD, file, {{0.21, 0.10, zb - r + m * g / kn, r, 1.0, 0.0, -0.2}});
  const std::string opts = sleeper_scene(dir, file) + " -time_gravity 0,0,9.81 -time_dt 5e-5 -time_steps 3000";
  auto sim = test::make_sim(PETSC_COMM_WORLD, opts);
  ASSERT_TRUE(sim);
  bool was_touching = false;
  int openings_with_energy = 0;
  const std::string ckpt = dir + "_ckpt.h5";
  while (sim->step_index() < 1500) {
    ASSERT_EQ(sim->step(), 0);
    SleeperFaceTable t;
    ASSERT_EQ(sim->sleeper_face_table(t), 0);
    const bool touching = t.census.contacts[kSleeperBottom] > 0;
    if (was_touching && !touching && total(t.slip) > 0.0) {
      ++openings_with_energy;
      EnergyReport rep;
      ASSERT_EQ(sim->energy_report(rep), 0);
      EXPECT_NEAR(total(t.slip), rep.acc.slip, 1e-12 * rep.acc.slip) << "step " << sim->step_index();
      EXPECT_NEAR(total(t.dashpot), rep.acc.dashpot, 1e-12 * rep.acc.dashpot) << "step " << sim->step_index();
    }
    was_touching = touching;
  }
  EXPECT_GE(openings_with_energy, 2) << "the sphere must bounce (contacts open after dissipating)";
  ASSERT_EQ(sim->write_checkpoint(ckpt), 0);
  while (sim->step_index() < 2500) ASSERT_EQ(sim->step(), 0);
  SleeperFaceTable full;
  ASSERT_EQ(sim->sleeper_face_table(full), 0);
  EnergyReport rep;
  ASSERT_EQ(sim->energy_report(rep), 0);
  EXPECT_NEAR(total(full.slip), rep.acc.slip, 1e-12 * rep.acc.slip);

  auto rest = test::make_sim(PETSC_COMM_WORLD, opts + " -checkpoint_restart " + ckpt + " -checkpoint_file " + dir + "_ckpt2.h5");
  ASSERT_TRUE(rest);
  EXPECT_EQ(rest->step_index(), 1500);
  SleeperFaceTable at_restart;
  ASSERT_EQ(rest->sleeper_face_table(at_restart), 0);
  EXPECT_GT(total(at_restart.slip), 0.0) << "the bins come back from the checkpoint";
  while (rest->step_index() < 2500) ASSERT_EQ(rest->step(), 0);
  SleeperFaceTable again;
  ASSERT_EQ(rest->sleeper_face_table(again), 0);
  ASSERT_EQ(again.slip.size(), full.slip.size());
  const double scale = total(full.slip) + total(full.dashpot);
  for (std::size_t k = 0; k < full.slip.size(); ++k) {
    EXPECT_NEAR(again.slip[k], full.slip[k], 1e-12 * scale) << "slot " << k;
    EXPECT_NEAR(again.dashpot[k], full.dashpot[k], 1e-12 * scale) << "slot " << k;
  }
  EXPECT_EQ(test::bit_differences(test::gather_state(*sim), test::gather_state(*rest)), 0) << "the physics continues bit for bit";
  if (world_rank() == 0)
    std::printf("bounce: %d openings with energy; slip %.15e / %.15e J after the restart\n", openings_with_energy,
                total(again.slip), total(full.slip));
}

namespace {

/// A bed around and below a dynamic sleeper pressed into it: contacts on every face.
std::string bed_scene(MPI_Comm comm, const std::string& dir) {
  const std::string file = dir + "_bed.txt";
  const Vec3 c(0.06, 0.04, 0.07), h(0.02, 0.025, 0.012);
  const double r = 0.004, s = 0.0092;
  std::vector<std::vector<double>> rows;
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int iz = 0; iz < 9; ++iz)
    for (int iy = 0; iy < 8; ++iy)
      for (int ix = 0; ix < 13; ++ix) {
        const Vec3 x(0.005 + ix * s, 0.005 + iy * s, 0.005 + iz * s);
        const Vec3 local = x - c;
        // Keep the sites clear of the sleeper (a sphere must not start inside it).
        const Vec3 out = (local.cwiseAbs() - h).cwiseMax(0.0);
        if (out.norm() < r + 0.0005) continue;
        rows.push_back({x.x(), x.y(), x.z(), r, u(gen), u(gen), u(gen)});
      }
  test::write_particles(comm, file, rows);
  return "-input_file " + file +
         " -box_lo 0,0,0 -box_hi 0.12,0.08,0.12 -contact_kn 5e4 -contact_ks 3.3e4 -contact_damping_ratio 0.2 "
         "-time_gravity 0,0,-40 -time_dt 1e-5 -time_steps 4000 -sleeper_enable -sleeper_center 0.06,0.04,0.07 "
         "-sleeper_size 0.04,0.05,0.024 -sleeper_mass 0.3 -sleeper_free z -sleeper_force 0,0,-6 -sleeper_bins 4,3 "
         "-output_snapshots false -checkpoint_at_end false -output_series_every 1000 -output_dir " + dir;
}

}  // namespace

TEST(SleeperFaces, OneAndTwoRanksGiveTheSamePerFaceTotals) {
  const int P = world_size();
  const std::string dir = test::tmp_dir("sleeper_faces_bed_np" + std::to_string(P));
  SleeperFaceTable world;
  {
    auto sim = test::make_sim(PETSC_COMM_WORLD, bed_scene(PETSC_COMM_WORLD, dir + "_world"));
    ASSERT_TRUE(sim);
    ASSERT_EQ(sim->run(), 0);
    ASSERT_EQ(sim->sleeper_face_table(world), 0);
  }
  int color;
  MPI_Comm one = group_of({1}, color);
  if (one != MPI_COMM_NULL) {
    SleeperFaceTable single;
    {
      auto sim = test::make_sim(one, bed_scene(one, dir + "_one"));
      ASSERT_TRUE(sim);
      ASSERT_EQ(sim->run(), 0);
      ASSERT_EQ(sim->sleeper_face_table(single), 0);
    }
    MPI_Comm_free(&one);
    for (int g = 0; g < kSleeperFaceGroups; ++g) {
      EXPECT_EQ(world.census.contacts[g], single.census.contacts[g]) << sleeper_face_name(g);
      EXPECT_EQ(world.census.bonds[g], single.census.bonds[g]) << sleeper_face_name(g);
      EXPECT_EQ(world.census.force_max[g], single.census.force_max[g]) << sleeper_face_name(g);
      EXPECT_NEAR(world.census.force_sum[g], single.census.force_sum[g], 1e-12 * single.census.force_sum[g]);
      EXPECT_NEAR(world.slip_total[g], single.slip_total[g], 1e-12 * single.slip_total[g]) << sleeper_face_name(g);
      EXPECT_NEAR(world.dashpot_total[g], single.dashpot_total[g], 1e-12 * single.dashpot_total[g]) << sleeper_face_name(g);
    }
    for (std::size_t k = 0; k < world.slip.size(); ++k) {
      EXPECT_NEAR(world.slip[k], single.slip[k], 1e-12 * total(single.slip)) << "slot " << k;
      EXPECT_NEAR(world.dashpot[k], single.dashpot[k], 1e-12 * total(single.dashpot)) << "slot " << k;
    }
    // The scene must exercise the three binned faces.
    for (int g : {kSleeperLeft, kSleeperRight, kSleeperBottom})
      EXPECT_GT(single.slip_total[g] + single.dashpot_total[g], 0.0) << sleeper_face_name(g);
    std::printf("bed (%d ranks vs 1):", P);
    for (int g = 0; g < kSleeperFaceGroups; ++g)
      std::printf(" %s %lld contacts, slip %.6e J, dashpot %.6e J;", sleeper_face_name(g), world.census.contacts[g],
                  world.slip_total[g], world.dashpot_total[g]);
    std::printf("\n");
  }
  MPI_Barrier(PETSC_COMM_WORLD);
}

TEST(SleeperFaces, TrainLoadCountsFromTheStartOfTheLoadCase) {
  // A prepared bed (run A, no train load) is restarted as a load case at t0 = 200 dt: its ramp
  // starts there (the applied force at t is -f(0) (t - t0) / ramp), not at t = 0, and a restart
  // of the case itself (run C from B's checkpoint) keeps the origin t0.
  const int P = world_size();
  const std::string dir = test::tmp_dir("sleeper_train_origin_np" + std::to_string(P));
  if (world_rank() == 0) mkdir(dir.c_str(), 0755);
  if (world_rank() == 0) std::ofstream(dir + "/one.txt") << "0.3 0.175 0.185 0.012\n";
  MPI_Barrier(PETSC_COMM_WORLD);
  const std::string scene = "-input_file " + dir + "/one.txt -box_lo 0,0,0 -box_hi 0.6,0.35,0.6 -contact_kn 1e5 -contact_ks 1e5 "
                            "-sleeper_enable -sleeper_center 0.3,0.175,0.3 -sleeper_size 0.3,0.35,0.2 -sleeper_free z "
                            "-time_dt 1e-5 -output_snapshots false -checkpoint_at_end true -output_series_every 1000000 -output_dir " + dir;
  const std::string load = " -train_load -train_ramp 0.01 -train_hold 0.005";
  {
    auto a = test::make_sim(PETSC_COMM_WORLD, scene + " -sleeper_mass 0 -time_steps 200 -checkpoint_file " + dir + "/bed.h5");
    ASSERT_TRUE(a);
    ASSERT_EQ(a->run(), 0);
  }
  const double t0 = 200 * 1e-5;
  phys::TrainLoad L;
  L.ramp = 0.01;
  L.hold = 0.005;
  const double f0 = L.cycle_force(0.0);
  {
    auto b = test::make_sim(PETSC_COMM_WORLD, scene + " -sleeper_mass 46 -time_steps 500 -checkpoint_restart " + dir +
                                                  "/bed.h5 -checkpoint_file " + dir + "/case.h5" + load);
    ASSERT_TRUE(b);
    EXPECT_NEAR(b->train_origin(), t0, 1e-15) << "the case starts at the prepared bed's time";
    const std::size_t s = b->walls().size() - 1;  // the sleeper
    EXPECT_EQ(b->applied_force(s, t0).z(), 0.0);
    EXPECT_NEAR(b->applied_force(s, t0 + 0.005).z(), -0.5 * f0, 1e-9 * f0) << "half way up the ramp, 0.005 s into the case";
    ASSERT_EQ(b->run(), 0);
  }
  {
    auto c = test::make_sim(PETSC_COMM_WORLD, scene + " -sleeper_mass 46 -time_steps 600 -checkpoint_restart " + dir +
                                                  "/case.h5 -checkpoint_file " + dir + "/case2.h5" + load);
    ASSERT_TRUE(c);
    EXPECT_NEAR(c->train_origin(), t0, 1e-15) << "a restarted case keeps its origin";
  }
  {
    auto d = test::make_sim(PETSC_COMM_WORLD, scene + " -sleeper_mass 46 -time_steps 600 -checkpoint_restart " + dir +
                                                  "/case.h5 -checkpoint_file " + dir + "/case3.h5 -train_start 0.5" + load);
    ASSERT_TRUE(d);
    EXPECT_EQ(d->train_origin(), 0.5) << "-train_start wins";
  }
}
