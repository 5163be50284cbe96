// Walls: closest-feature geometry of a box (face, edge, vertex), a dynamic sleeper that comes to
// rest on spheres with its applied load balanced by the contact forces, and one contact per
// sphere on an edge.
#include "../test_util.hpp"

#include "dem/physics/wall_geometry.hpp"

#include <cmath>

using namespace dem;

namespace {
std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
}  // namespace

TEST(WallGeometry, BoxClosestFeatureIsFaceEdgeOrVertex) {
  const Vec3 c(0, 0, 0), h(1, 2, 3);
  const Quat q = Quat::Identity();
  auto f = phys::closest_on_box(c, q, h, Vec3(0.5, 0.5, 4));
  EXPECT_EQ(f.kind, phys::FeatureKind::Face);
  EXPECT_EQ(f.face, 5);
  EXPECT_NEAR(f.distance, 1.0, 1e-15);
  EXPECT_NEAR((f.normal - Vec3(0, 0, -1)).norm(), 0.0, 1e-15);
  f = phys::closest_on_box(c, q, h, Vec3(2, 0, 4));  // beyond the x and z faces: the edge
  EXPECT_EQ(f.kind, phys::FeatureKind::Edge);
  EXPECT_NEAR(f.distance, std::sqrt(2.0), 1e-14);
  EXPECT_NEAR((f.normal - Vec3(-1, 0, -1).normalized()).norm(), 0.0, 1e-14);
  EXPECT_NEAR((f.point - Vec3(1, 0, 3)).norm(), 0.0, 1e-14);
  f = phys::closest_on_box(c, q, h, Vec3(2, 3, 4));
  EXPECT_EQ(f.kind, phys::FeatureKind::Vertex);
  EXPECT_NEAR(f.distance, std::sqrt(3.0), 1e-14);
  f = phys::closest_on_box(c, q, h, Vec3(0.9, 0, 0));  // inside, nearest the +x face
  EXPECT_EQ(f.kind, phys::FeatureKind::Inside);
  EXPECT_EQ(f.face, 1);
  EXPECT_NEAR(f.distance, -0.1, 1e-15);
  // A rotated box: the same point in the box frame gives the same distance.
  const Quat r(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  const Vec3 p = r * Vec3(2, 0, 4);
  f = phys::closest_on_box(c, r, h, p);
  EXPECT_EQ(f.kind, phys::FeatureKind::Edge);
  EXPECT_NEAR(f.distance, std::sqrt(2.0), 1e-13);
}

TEST(WallGeometry, PlaneSignedDistance) {
  auto f = phys::closest_on_plane(Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(3, 4, 0.5));
  EXPECT_NEAR(f.distance, -0.5, 1e-15);
  EXPECT_NEAR((f.point - Vec3(3, 4, 1)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((f.normal - Vec3(0, 0, -1)).norm(), 0.0, 1e-15);
}

TEST(Sleeper, LoadedSleeperComesToRestWithLoadBalancedByContacts) {
  // Nine spheres on the floor, a 1 kg sleeper (vertical DOF only, no gravity on it) pressed on them
  // by 50 N. At rest the contact force on the sleeper equals the applied load.
  const std::string dir = test::tmp_dir("sleeper");
  const double r = 0.01;
  std::vector<std::vector<double>> rows;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) rows.push_back({0.02 + 0.025 * i, 0.02 + 0.025 * j, r, r});
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", rows);
  const double F = 50.0;
  auto sim = test::make_sim(PETSC_COMM_WORLD,
                            "-input_file " + dir + ".txt -box_lo 0,0,0 -box_hi 0.09,0.09,0.1 -contact_kn 1e6 -contact_ks 6.6e5 "
                            "-contact_damping_ratio 0.5 -sleeper_enable -sleeper_center 0.045,0.045,0.031 -sleeper_size 0.08,0.08,0.02 "
                            "-sleeper_mass 1 -sleeper_free z -sleeper_force 0,0,-" + num(F) +
                            " -time_steps 60000 -output_snapshots false -checkpoint_at_end false -output_series_every 10000 -output_dir " + dir);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  const Wall& s = sim->walls().back();
  ASSERT_EQ(s.name, "sleeper");
  EXPECT_LT(std::abs(s.v.z()), 1e-4);
  EXPECT_NEAR(s.force.z() / F, 1.0, 1e-3) << "contact force on the sleeper " << s.force.transpose();
  EXPECT_LT(std::abs(s.force.x()) + std::abs(s.force.y()), 1e-3 * F);
  EXPECT_DOUBLE_EQ(s.x.x(), 0.045);  // locked directions do not move
  long long np, nw;
  double fmax;
  ASSERT_EQ(sim->count_contacts(np, nw, fmax), 0);
  EXPECT_EQ(nw, 18);  // nine on the floor, nine under the sleeper
  EnergyReport e;
  ASSERT_EQ(sim->energy_report(e), 0);
  EXPECT_GT(e.acc.body_work, 0.0);  // the load did work on the bed
  EXPECT_LT(e.relative_residual, 1e-3);
}

TEST(Sleeper, SphereOnAnEdgeMakesOneContactAlongTheEdgeNormal) {
  // A sphere falls onto the top x-edge of a fixed sleeper at 45 degrees: one contact, pushed back
  // along (-1, 0, 1)/sqrt(2) ... (the edge normal), never two face contacts.
  const std::string dir = test::tmp_dir("edge");
  const double r = 0.01, off = (r + 0.001) / std::sqrt(2.0);
  test::write_particles(PETSC_COMM_WORLD, dir + ".txt", {{0.05 - off, 0.05, 0.06 + off, r, 0.5, 0, -0.5}});
  auto sim = test::make_sim(PETSC_COMM_WORLD,
                            "-input_file " + dir + ".txt -box_walls false -box_lo 0,0,0 -box_hi 0.1,0.1,0.1 -time_gravity 0,0,0 "
                            "-contact_kn 1e6 -contact_ks 6.6e5 -contact_damping_ratio 0 -contact_friction 0 -sleeper_enable "
                            "-sleeper_center 0.07,0.05,0.04 -sleeper_size 0.04,0.1,0.04 -sleeper_mass 0 -time_steps 3000 "
                            "-output_snapshots false -checkpoint_at_end false -output_dir " + dir);
  ASSERT_TRUE(sim);
  ASSERT_EQ(sim->run(), 0);
  // Elastic, frictionless impact along the edge normal: the velocity reverses along it.
  const Vec3 v = sim->bodies().v[0];
  EXPECT_NEAR(v.x(), -0.5, 1e-3);
  EXPECT_NEAR(v.z(), 0.5, 1e-3);
  EXPECT_NEAR(v.y(), 0.0, 1e-12);
  EXPECT_LE(sim->wall_pairs().size(), 1u);
}
