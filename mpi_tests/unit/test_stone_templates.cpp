// Stone templates: the synthetic stone generator (class rules, sphericity window, angularity,
// determinism), sphere filling (volume against the mesh, convergence with the sphere count) and
// template files (bit-exact round trip, errors with file and line, scaling laws). No MPI, no PETSc.
#include "shape_fixtures.hpp"

#include <gtest/gtest.h>

using namespace dem;
using namespace dem::shapes;
using namespace dem::test::shape_fixtures;
using dem::test::TmpDir;

TEST(StoneGenerator, TwentySeedsPerClassMeetTheClassRuleSphericityAndAngularity) {
  for (StoneClass cls : {StoneClass::Cubic, StoneClass::Long, StoneClass::Flat}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      GeneratedStone st;
      std::string why;
      ASSERT_TRUE(generate_stone(cls, seed, st, why)) << why;
      const TriangleMesh& m = st.mesh;
      SCOPED_TRACE(std::string(stone_class_name(cls)) + " seed " + std::to_string(seed));
      ASSERT_TRUE(validate_mesh(m, why)) << why;
      const MassProperties mp = mass_properties(m, 1.0);
      const PrincipalDimensions d = principal_dimensions(m, mp);
      EXPECT_LE(max_convexity_violation(m), 1e-12 * d.L);
      // Principal frame, centroid at the origin, intermediate dimension 1.
      EXPECT_NEAR(mp.centroid.norm(), 0.0, 1e-12);
      EXPECT_NEAR(d.I, 1.0, 1e-12);
      // Class rules of spec §7 with d_m = I, written out here.
      const double long_ratio = d.L / d.I, short_ratio = d.S / d.I;
      if (cls == StoneClass::Long) {
        EXPECT_GT(long_ratio, 1.8);
      } else {
        EXPECT_LE(long_ratio, 1.8);
      }
      if (cls == StoneClass::Flat) {
        EXPECT_LT(short_ratio, 0.6);
      } else {
        EXPECT_GE(short_ratio, 0.6);
      }
      const double psi = std::cbrt(M_PI) * std::pow(6.0 * mp.volume, 2.0 / 3.0) / mp.area;
      EXPECT_GE(psi, 0.67);
      EXPECT_LE(psi, 0.81);
      // Not an ellipsoid: at least 12 planar facets, and more angular than a regular icosahedron,
      // the roundest regular solid (angularity 1.258); an ellipsoid has 1.
      EXPECT_GE(count_facets(m), 12);
      EXPECT_GE(angularity(m), 1.3);
      EXPECT_EQ(st.shape_class, cls);
      EXPECT_NEAR(st.sphericity, psi, 1e-12);
    }
  }
}

TEST(StoneGenerator, SameSeedSameBitsDifferentSeedsDiffer) {
  GeneratedStone a, b, c;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 42, a, why)) << why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 42, b, why)) << why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 43, c, why)) << why;
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles, b.mesh.triangles);
  const std::size_t bytes = a.mesh.vertices.size() * sizeof(Vec3);
  EXPECT_EQ(std::memcmp(a.mesh.vertices.data(), b.mesh.vertices.data(), bytes), 0);
  const bool same = a.mesh.vertices.size() == c.mesh.vertices.size() &&
                    std::memcmp(a.mesh.vertices.data(), c.mesh.vertices.data(), bytes) == 0;
  EXPECT_FALSE(same);
  EXPECT_NE(a.mass.volume, c.mass.volume);
  // The class is part of the stream: the same seed in another class is another stone.
  GeneratedStone f;
  ASSERT_TRUE(generate_stone(StoneClass::Flat, 42, f, why)) << why;
  EXPECT_NE(a.mass.volume, f.mass.volume);
}

// ---- sphere filling ---------------------------------------------------------------------------

TEST(SphereFill, UnionVolumeClosedForms) {
  const double r = 0.7;
  const std::vector<Sphere> one = {{Vec3(1, 2, 3), r}};
  EXPECT_LE(rel(sphere_union_volume(one), 4.0 / 3.0 * M_PI * r * r * r), 1e-4);
  // Two equal spheres at distance d < 2r: 2 (4/3 pi r^3) - pi (4r + d)(2r - d)^2 / 12.
  const double d = 0.5;
  const std::vector<Sphere> two = {{Vec3(0, 0, 0), r}, {Vec3(d, 0, 0), r}};
  const double lens = M_PI * (4.0 * r + d) * (2.0 * r - d) * (2.0 * r - d) / 12.0;
  EXPECT_LE(rel(sphere_union_volume(two), 8.0 / 3.0 * M_PI * r * r * r - lens), 1e-4);
  // The library's quadrature against this file's Monte Carlo.
  EXPECT_LE(rel(sphere_union_volume(two), monte_carlo_union_volume(two, 400000, 5)), 5e-3);
}

TEST(SphereFill, OneSphereInACubeIsTheInscribedSphere) {
  SphereFillOptions o;
  o.spheres = 1;
  o.div = 40;
  o.match_volume = false;
  SphereFill f;
  std::string why;
  ASSERT_TRUE(fill_with_spheres(box_mesh(1, 1, 1), o, f, why)) << why;
  ASSERT_EQ(f.spheres.size(), 1u);
  EXPECT_EQ(f.inside_voxels, 40L * 40L * 40L);  // voxel centres (i + 1/2)/40: all inside, none on faces
  // The EDT radius is the distance to the nearest outside voxel centre. 40 voxels across: the
  // deepest centres are at 19.5 h from a face, the outside centres beyond it at -0.5 h: r = 20 h.
  const double h = 1.0 / 40.0;
  EXPECT_NEAR(f.voxel_size, h, 1e-15);
  EXPECT_NEAR(f.spheres[0].radius, 20.0 * h, 1e-12);
  EXPECT_NEAR((f.spheres[0].centre - Vec3(0.5, 0.5, 0.5)).cwiseAbs().maxCoeff(), 0.5 * h, 1e-12);
}

TEST(SphereFill, GeneratedCubicStoneVolumeAndConvergence) {
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 1, st, why)) << why;
  const double V = st.mass.volume;
  const SphereFillOptions defaults;
  ASSERT_EQ(defaults.spheres, 10);
  std::printf("  cubic stone seed 1: V = %.6f, psi = %.3f, L:I:S = %.3f:1:%.3f\n", V, st.sphericity, st.dims.L,
              st.dims.S);
  std::printf("  %8s %12s %12s %12s %12s\n", "spheres", "inscribed", "vol. error", "MC error", "shape error");
  double last_inscribed_error = INFINITY, last_shape_error = INFINITY;
  for (int n : {5, 10, 15, 20, 40}) {
    SphereFillOptions o = defaults;
    o.spheres = n;
    SphereFill f;
    ASSERT_TRUE(fill_with_spheres(st.mesh, o, f, why)) << why;
    ASSERT_EQ(static_cast<int>(f.spheres.size()), n);
    // Before dilation every sphere is inscribed, to within the voxel resolution.
    for (const Sphere& s : f.spheres)
      EXPECT_LE(s.radius - f.dilation + convex_distance(st.mesh, s.centre), 2.0 * f.voxel_size);
    const double inscribed_error = 1.0 - f.inscribed_volume / V;
    const FillComparison c = compare_fill(f.spheres, st.mesh, 400);
    const double mc_error = monte_carlo_union_volume(f.spheres, 300000, 99) / V - 1.0;
    std::printf("  %8d %11.2f%% %+11.3f%% %+11.3f%% %11.2f%%\n", n, 100.0 * (1.0 - inscribed_error),
                100.0 * (c.union_volume / V - 1.0), 100.0 * mc_error, 100.0 * c.shape_error());
    // The inscribed union grows with the sphere count (the greedy sequence only adds spheres).
    EXPECT_LE(inscribed_error, last_inscribed_error) << n;
    // Volume-matched clump: its volume is the stone's, by the row quadrature and by Monte Carlo.
    EXPECT_LT(std::abs(c.union_volume / V - 1.0), 1e-3) << n;
    EXPECT_LT(std::abs(mc_error), 0.03) << n;
    // And its shape converges: the symmetric difference with the stone shrinks.
    EXPECT_LT(c.shape_error(), last_shape_error) << n;
    last_inscribed_error = inscribed_error;
    last_shape_error = c.shape_error();
    if (n == defaults.spheres) {
      EXPECT_LT(std::abs(mc_error), 0.03);
      EXPECT_LT(c.shape_error(), 0.25);  // measured 0.19
    }
  }
  EXPECT_LT(last_shape_error, 0.16);  // 40 spheres: measured 0.13
  // Deterministic.
  SphereFill a, b;
  ASSERT_TRUE(fill_with_spheres(st.mesh, defaults, a, why));
  ASSERT_TRUE(fill_with_spheres(st.mesh, defaults, b, why));
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  for (std::size_t i = 0; i < a.spheres.size(); ++i) {
    EXPECT_EQ(a.spheres[i].centre, b.spheres[i].centre);
    EXPECT_EQ(a.spheres[i].radius, b.spheres[i].radius);
  }
}

// ---- templates --------------------------------------------------------------------------------

TEST(StoneTemplate, BoxTemplatesCarryMeshPropertiesAndClass) {
  struct Case {
    double a, b, c;
    StoneClass cls;
  };
  for (const Case& k : {Case{1.2, 1.0, 0.8, StoneClass::Cubic}, Case{2.0, 1.0, 0.8, StoneClass::Long},
                        Case{1.5, 1.0, 0.5, StoneClass::Flat}}) {
    // A box placed and turned arbitrarily: the template is in its principal frame regardless.
    const Quat q = Quat(Eigen::AngleAxisd(2.1, Vec3(0.3, 1.0, -0.4).normalized()));
    const TriangleMesh mesh = moved(box_mesh(k.a, k.b, k.c), q, Vec3(-5, 7, 1));
    SphereFillOptions o;
    o.spheres = 8;
    o.div = 24;
    StoneTemplate t;
    std::string why;
    TriangleMesh body;
    ASSERT_TRUE(build_template(mesh, o, "box", "test", t, why, &body)) << why;
    EXPECT_EQ(t.shape_class, k.cls);
    EXPECT_LE(rel(t.volume, k.a * k.b * k.c), 1e-12);
    EXPECT_LE(rel(t.area, 2.0 * (k.a * k.b + k.b * k.c + k.a * k.c)), 1e-12);
    EXPECT_NEAR(t.L, k.a, 1e-12);
    EXPECT_NEAR(t.I, k.b, 1e-12);
    EXPECT_NEAR(t.S, k.c, 1e-12);
    // Per unit mass about the body axes, ascending: (b^2 + c^2)/12, (a^2 + c^2)/12, (a^2 + b^2)/12.
    EXPECT_LE(rel(t.inertia_per_mass[0], (k.b * k.b + k.c * k.c) / 12.0), 1e-12);
    EXPECT_LE(rel(t.inertia_per_mass[1], (k.a * k.a + k.c * k.c) / 12.0), 1e-12);
    EXPECT_LE(rel(t.inertia_per_mass[2], (k.a * k.a + k.b * k.b) / 12.0), 1e-12);
    // The spheres sit in the principal frame: inside the centred box (up to the dilation).
    for (const Sphere& s : t.spheres) {
      EXPECT_LE(std::abs(s.centre[0]), k.a / 2);
      EXPECT_LE(std::abs(s.centre[1]), k.b / 2);
      EXPECT_LE(std::abs(s.centre[2]), k.c / 2);
    }
    EXPECT_NEAR(mass_properties(body, 1.0).centroid.norm(), 0.0, 1e-12);
  }
}

TEST(StoneTemplate, SaveLoadRoundTripIsBitExact) {
  const TmpDir tmp("shapes_template");
  const std::string& dir = tmp.path;
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Flat, 3, st, why)) << why;
  SphereFillOptions o;
  o.div = 30;
  StoneTemplate t, back;
  ASSERT_TRUE(build_template(st.mesh, o, "flat stone 3", "generator flat seed 3", t, why)) << why;
  EXPECT_EQ(t.shape_class, StoneClass::Flat);
  const std::string path = dir + "/flat3.txt";
  ASSERT_TRUE(save_template(path, t, why)) << why;
  ASSERT_TRUE(load_template(path, back, why)) << why;
  EXPECT_EQ(back.name, t.name);
  EXPECT_EQ(back.source, t.source);
  EXPECT_EQ(back.shape_class, t.shape_class);
  EXPECT_EQ(back.volume, t.volume);
  EXPECT_EQ(back.area, t.area);
  EXPECT_EQ(back.sphericity, t.sphericity);
  EXPECT_EQ(back.L, t.L);
  EXPECT_EQ(back.I, t.I);
  EXPECT_EQ(back.S, t.S);
  EXPECT_EQ(back.inertia_per_mass, t.inertia_per_mass);
  EXPECT_EQ(back.fill.spheres, t.fill.spheres);
  EXPECT_EQ(back.fill.div, t.fill.div);
  EXPECT_EQ(back.fill.overlap, t.fill.overlap);
  EXPECT_EQ(back.fill.r_min_fraction, t.fill.r_min_fraction);
  EXPECT_EQ(back.fill.match_volume, t.fill.match_volume);
  EXPECT_EQ(back.dilation, t.dilation);
  EXPECT_EQ(back.inscribed_volume, t.inscribed_volume);
  ASSERT_EQ(back.spheres.size(), t.spheres.size());
  for (std::size_t i = 0; i < t.spheres.size(); ++i) {
    EXPECT_EQ(back.spheres[i].centre, t.spheres[i].centre) << i;
    EXPECT_EQ(back.spheres[i].radius, t.spheres[i].radius) << i;
  }
  // Saving the loaded template gives the same file.
  ASSERT_TRUE(save_template(dir + "/again.txt", back, why)) << why;
  EXPECT_EQ(read_file(dir + "/again.txt"), read_file(path));
}

TEST(StoneTemplate, MalformedFilesNameFileAndLine) {
  const TmpDir tmp("shapes_template_errors");
  const std::string& dir = tmp.path;
  const std::string good =
      "ballastdem-stone-template 1\n"  // 1
      "# a comment\n"                  // 2
      "name t\n"                       // 3
      "source hand\n"                  // 4
      "class cubic\n"                  // 5
      "\n"                             // 6
      "volume 1\n"                     // 7
      "area 6\n"                       // 8
      "sphericity 0.806\n"             // 9
      "dimensions 1 1 1\n"             // 10
      "inertia_per_mass 0.16666666666666666 0.16666666666666666 0.16666666666666666\n"  // 11
      "fill 1 50 0.6 0 0 0 0.5\n"      // 12
      "spheres 2\n"                    // 13
      "0.5 0.5 0.5 0.5\n"              // 14
      "0.25 0.5 0.5 0.25\n"            // 15
      "end\n";                         // 16
  const std::string path = dir + "/t.txt";
  StoneTemplate t;
  std::string why;
  write_file(path, good);
  ASSERT_TRUE(load_template(path, t, why)) << why;
  EXPECT_EQ(t.spheres.size(), 2u);
  EXPECT_EQ(t.inertia_per_mass[0], 1.0 / 6.0);

  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& where) {
    std::string text = good;
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    write_file(path, text);
    EXPECT_FALSE(load_template(path, t, why)) << from << " -> " << to;
    EXPECT_NE(why.find(path + ": " + where), std::string::npos) << why;
  };
  expect_error("volume 1\n", "volume x\n", "line 7: expected 'volume <positive number>', found 'volume x'");
  expect_error("ballastdem-stone-template 1", "ballastdem-stone-template 2", "line 1: template format version 2");
  expect_error("ballastdem-stone-template 1", "stone 1", "line 1: expected 'ballastdem-stone-template <version>'");
  expect_error("class cubic", "class round", "line 5: expected 'class cubic|long|flat'");
  expect_error("area 6\n", "area 6\nvolume 2\n", "line 9: 'volume' given twice (first on line 7)");
  expect_error("dimensions 1 1 1", "dimensions 1 2 1", "line 10: expected 'dimensions <L> <I> <S>'");
  expect_error("0.25 0.5 0.5 0.25\n", "0.25 0.5 0.5\n", "line 15: expected sphere 'x y z r'");
  expect_error("0.25 0.5 0.5 0.25\nend\n", "", "line 14: file ends after 1 of 2 spheres");
  expect_error("sphericity 0.806\n", "", "line 12: 'spheres' before the required key 'sphericity'");
  expect_error("end\n", "end\nmore\n", "line 17: unexpected text after 'end'");
  expect_error("fill 1 50 0.6 0 0 0 0.5", "fill 1 50 0.6 0 2 0 0.5", "line 12: expected 'fill <N>");
  EXPECT_FALSE(load_template(dir + "/none.txt", t, why));
  EXPECT_NE(why.find(dir + "/none.txt: cannot open file"), std::string::npos) << why;
}

TEST(StoneTemplate, ScalingToSieveSize) {
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Long, 5, st, why)) << why;
  SphereFillOptions o;
  o.spheres = 6;
  o.div = 24;
  StoneTemplate t;
  ASSERT_TRUE(build_template(st.mesh, o, "long 5", "generator", t, why)) << why;
  const double size = 0.0405, rho = 2650.0;  // a 40.5 mm stone
  const StoneTemplate s = scaled_to_sieve_size(t, size);
  const double f = size / t.I;
  EXPECT_LE(rel(s.I, size), 1e-15);
  EXPECT_LE(rel(s.L, f * t.L), 1e-15);
  EXPECT_LE(rel(s.volume, f * f * f * t.volume), 1e-12);
  EXPECT_LE(rel(s.area, f * f * t.area), 1e-12);
  EXPECT_LE(rel(s.mass(rho), f * f * f * t.mass(rho)), 1e-12);
  const Vec3 m0 = t.principal_moments(rho), m1 = s.principal_moments(rho);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(m1[k], std::pow(f, 5) * m0[k]), 1e-12) << k;
  EXPECT_EQ(s.shape_class, t.shape_class);
  EXPECT_EQ(s.sphericity, t.sphericity);
  ASSERT_EQ(s.spheres.size(), t.spheres.size());
  for (std::size_t i = 0; i < t.spheres.size(); ++i) {
    EXPECT_LE(rel(s.spheres[i].radius, f * t.spheres[i].radius), 1e-15);
    EXPECT_LE((s.spheres[i].centre - f * t.spheres[i].centre).norm(), 1e-15 * size);
  }
  // The scaled clump's union volume scales like the stone's.
  EXPECT_LE(rel(sphere_union_volume(s.spheres), f * f * f * sphere_union_volume(t.spheres)), 1e-9);
}
