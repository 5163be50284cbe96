// Stone shapes: mesh mass properties against closed forms (cube, box, icosahedron, a moved box),
// mesh validation, STL import (ASCII and binary files written here by hand) and its errors, and
// convex hulls. No MPI, no PETSc. (The generator, sphere filling and template files: test_stone_templates.)
#include "shape_fixtures.hpp"

#include <gtest/gtest.h>

using namespace dem;
using namespace dem::shapes;
using namespace dem::test::shape_fixtures;
using dem::test::TmpDir;


// ---- mesh mass properties ---------------------------------------------------------------------

TEST(MeshMassProperties, UnitCube) {
  const TriangleMesh cube = box_mesh(1, 1, 1);
  ASSERT_EQ(cube.triangles.size(), 12u);
  std::string why;
  ASSERT_TRUE(validate_mesh(cube, why)) << why;
  const double rho = 2650.0;
  const MassProperties mp = mass_properties(cube, rho);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  EXPECT_NEAR(mp.mass, rho, 1e-12 * rho);
  EXPECT_NEAR((mp.centroid - Vec3(0.5, 0.5, 0.5)).norm(), 0.0, 1e-12);
  // Cube of side 1 and mass m about a centroidal axis: m (1 + 1) / 12 = rho / 6; no products.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(mp.inertia(i, j), i == j ? rho / 6.0 : 0.0, 1e-12 * rho) << i << j;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.principal_moments[k], rho / 6.0, 1e-12 * rho);
  EXPECT_EQ(mp.principal_axes.coeffs(), Quat::Identity().coeffs());  // isotropic: identity by convention
  const PrincipalDimensions d = principal_dimensions(cube, mp);
  EXPECT_NEAR(d.L, 1.0, 1e-12);
  EXPECT_NEAR(d.S, 1.0, 1e-12);
  // Wadell sphericity of a cube: pi^(1/3) 6^(2/3) / 6; of a sphere: 1.
  EXPECT_NEAR(sphericity(mp.volume, mp.area), std::cbrt(M_PI) * std::pow(6.0, 2.0 / 3.0) / 6.0, 1e-12);
  EXPECT_NEAR(sphericity(4.0 / 3.0 * M_PI * 8.0, 4.0 * M_PI * 4.0), 1.0, 1e-14);
}

TEST(MeshMassProperties, BoxClosedForms) {
  const double a = 0.3, b = 0.5, c = 0.7, rho = 2.5;
  const MassProperties mp = mass_properties(box_mesh(a, b, c), rho);
  const double m = rho * a * b * c;
  EXPECT_NEAR(mp.volume, a * b * c, 1e-12 * a * b * c);
  EXPECT_NEAR(mp.area, 2.0 * (a * b + b * c + a * c), 1e-12);
  EXPECT_NEAR((mp.centroid - Vec3(a / 2, b / 2, c / 2)).norm(), 0.0, 1e-12);
  const Vec3 closed(m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(rel(mp.inertia(i, i), closed[i]), 1e-12) << i;
    for (int j = 0; j < 3; ++j)
      if (i != j) {
        EXPECT_NEAR(mp.inertia(i, j), 0.0, 1e-12 * closed.maxCoeff());
      }
  }
  // Ascending moments: the long edge (z, smallest moment) first.
  EXPECT_LE(rel(mp.principal_moments[0], closed[2]), 1e-12);
  EXPECT_LE(rel(mp.principal_moments[1], closed[1]), 1e-12);
  EXPECT_LE(rel(mp.principal_moments[2], closed[0]), 1e-12);
}

TEST(MeshMassProperties, RegularIcosahedron) {
  const TriangleMesh ico = icosahedron(1.0);
  ASSERT_EQ(ico.vertices.size(), 12u);
  ASSERT_EQ(ico.triangles.size(), 20u);
  std::string why;
  ASSERT_TRUE(validate_mesh(ico, why)) << why;
  const double rho = 3.0;
  const MassProperties mp = mass_properties(ico, rho);
  EXPECT_LE(rel(mp.volume, kIcoVolume), 1e-12);
  EXPECT_LE(rel(mp.area, kIcoArea), 1e-12);
  EXPECT_NEAR(mp.centroid.norm(), 0.0, 1e-14);
  const double I = ico_inertia(rho * kIcoVolume);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], I), 1e-12) << k;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(mp.inertia(i, j), i == j ? I : 0.0, 1e-12 * I);
  // The angularity measure used for the generator: circumradius over inradius for an isotropic solid.
  const double inradius = kPhi * kPhi * kIcoEdge / (2.0 * std::sqrt(3.0));
  EXPECT_NEAR(angularity(ico), 1.0 / inradius, 1e-12);
  EXPECT_NEAR(ellipsoid_deviation(ico, mp), 1.0 / inradius, 1e-12);
}

TEST(MeshMassProperties, RotatedTranslatedBoxKeepsMomentsAndAxesFollowEdges) {
  const double a = 0.3, b = 0.5, c = 0.7;
  const TriangleMesh box = box_mesh(a, b, c);
  const Quat q = Quat(Eigen::AngleAxisd(0.9, Vec3(1.0, -2.0, 0.5).normalized())).normalized();
  const Vec3 t(12.5, -3.25, 40.0);
  const MassProperties ref = mass_properties(box, 1.0);
  const MassProperties mp = mass_properties(moved(box, q, t), 1.0);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], ref.principal_moments[k]), 1e-12) << k;
  EXPECT_NEAR((mp.centroid - (q * Vec3(a / 2, b / 2, c / 2) + t)).norm(), 0.0, 1e-12);
  // Principal axis k (ascending moments) is the box edge of the k-th smallest moment: z, y, x.
  const Eigen::Matrix3d R = mp.principal_axes.toRotationMatrix();
  const Vec3 edges[3] = {q * Vec3::UnitZ(), q * Vec3::UnitY(), q * Vec3::UnitX()};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::abs(R.col(k).dot(edges[k])), 1.0, 1e-12) << k;
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);  // right-handed
  const PrincipalDimensions d = principal_dimensions(moved(box, q, t), mp);
  EXPECT_NEAR(d.L, c, 1e-12);
  EXPECT_NEAR(d.I, b, 1e-12);
  EXPECT_NEAR(d.S, a, 1e-12);
  // In the principal frame the tensor is diagonal.
  const MassProperties body = mass_properties(to_principal_frame(moved(box, q, t), mp), 1.0);
  EXPECT_NEAR(body.centroid.norm(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(body.inertia(0, 1)) + std::abs(body.inertia(0, 2)) + std::abs(body.inertia(1, 2)), 0.0,
              1e-12 * ref.principal_moments[2]);
}

TEST(MeshValidation, ReportsOpenMisorientedInsideOutAndDegenerate) {
  std::string why;
  TriangleMesh open = box_mesh(1, 1, 1);
  open.triangles.pop_back();
  EXPECT_FALSE(validate_mesh(open, why));
  EXPECT_NE(why.find("mesh is not closed: edge ("), std::string::npos) << why;
  EXPECT_NE(why.find("has 1 triangle"), std::string::npos) << why;

  TriangleMesh flipped = box_mesh(1, 1, 1);
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  EXPECT_FALSE(validate_mesh(flipped, why));
  EXPECT_NE(why.find("not consistently oriented"), std::string::npos) << why;

  TriangleMesh inside_out = box_mesh(1, 1, 1);
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(validate_mesh(inside_out, why));
  EXPECT_NE(why.find("inside out"), std::string::npos) << why;

  TriangleMesh degenerate = box_mesh(1, 1, 1);
  degenerate.triangles[0][1] = degenerate.triangles[0][0];
  EXPECT_FALSE(validate_mesh(degenerate, why));
  EXPECT_NE(why.find("degenerate"), std::string::npos) << why;

  TriangleMesh bad_index = box_mesh(1, 1, 1);
  bad_index.triangles[5][2] = 8;
  EXPECT_FALSE(validate_mesh(bad_index, why));
  EXPECT_NE(why.find("out of range"), std::string::npos) << why;
}

TEST(ShapeClass, RulesOfSpec7) {
  EXPECT_EQ(classify_stone(1.81, 0.9, 1.0), StoneClass::Long);
  EXPECT_EQ(classify_stone(1.80, 0.9, 1.0), StoneClass::Cubic);  // strict inequalities
  EXPECT_EQ(classify_stone(1.5, 0.59, 1.0), StoneClass::Flat);
  EXPECT_EQ(classify_stone(1.5, 0.60, 1.0), StoneClass::Cubic);
  EXPECT_EQ(classify_stone(2.0, 0.5, 1.0), StoneClass::Long);  // both: long, the first rule
  // With a sieve fraction 31.5-40 mm (d_m = 35.75 mm): L = 65 mm is long.
  EXPECT_EQ(classify_stone(0.065, 0.025, 0.03575), StoneClass::Long);
  StoneClass c;
  EXPECT_TRUE(parse_stone_class("flat", c));
  EXPECT_EQ(c, StoneClass::Flat);
  EXPECT_FALSE(parse_stone_class("round", c));
}

// ---- STL --------------------------------------------------------------------------------------

TEST(Stl, AsciiCubeAndIcosahedronExact) {
  const TmpDir tmp("shapes_stl_ascii");
  const std::string& dir = tmp.path;
  const double rho = 2650.0;
  struct Case {
    std::string name;
    TriangleMesh mesh;
    double V, A, I;  // closed forms; I about the centroid, for density rho
    std::size_t vertices;
  };
  const std::vector<Case> cases = {
      {"cube", box_mesh(1, 1, 1), 1.0, 6.0, rho / 6.0, 8},
      {"icosahedron", icosahedron(1.0), kIcoVolume, kIcoArea, ico_inertia(rho * kIcoVolume), 12}};
  for (const Case& c : cases) {
    const std::string path = dir + "/" + c.name + ".stl";
    write_file(path, ascii_stl(c.mesh, c.name));
    TriangleMesh m;
    std::string error;
    StlReadInfo info;
    ASSERT_TRUE(read_stl(path, m, error, {}, &info)) << error;
    EXPECT_FALSE(info.binary);
    EXPECT_EQ(info.header, c.name);
    EXPECT_EQ(m.vertices.size(), c.vertices) << c.name;  // welded
    EXPECT_EQ(m.triangles.size(), c.mesh.triangles.size());
    const MassProperties mp = mass_properties(m, rho);
    EXPECT_LE(rel(mp.volume, c.V), 1e-12) << c.name;
    EXPECT_LE(rel(mp.area, c.A), 1e-12) << c.name;
    for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], c.I), 1e-12) << c.name << k;
  }
}

TEST(Stl, BinaryCubeAndIcosahedron) {
  const TmpDir tmp("shapes_stl_binary");
  const std::string& dir = tmp.path;
  // The cube, packed by hand, with a header that begins with "solid" as some exporters write:
  // the size (84 + 50 n) still marks it as binary. Its coordinates are exact in float32.
  const std::string cube_path = dir + "/cube.stl";
  write_file(cube_path, binary_stl(box_mesh(1, 1, 1), "solid cube exported by a CAD tool"));
  TriangleMesh m;
  std::string error;
  StlReadInfo info;
  ASSERT_TRUE(read_stl(cube_path, m, error, {}, &info)) << error;
  EXPECT_TRUE(info.binary);
  EXPECT_EQ(m.vertices.size(), 8u);
  MassProperties mp = mass_properties(m, 6.0);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.principal_moments[k], 1.0, 1e-12);

  // The icosahedron through the library's writer: float32 coordinates, so the exact reference is
  // the icosahedron with float-rounded vertices, and the closed forms hold to float precision.
  const TriangleMesh ico = icosahedron(1.0);
  const std::string ico_path = dir + "/ico.stl";
  ASSERT_TRUE(write_stl_binary(ico_path, ico, error)) << error;
  EXPECT_EQ(read_file(ico_path).size(), 84u + 50u * 20u);
  ASSERT_TRUE(read_stl(ico_path, m, error, {}, &info)) << error;
  EXPECT_TRUE(info.binary);
  EXPECT_EQ(m.vertices.size(), 12u);
  TriangleMesh rounded = ico;
  for (Vec3& v : rounded.vertices)
    for (int i = 0; i < 3; ++i) v[i] = to_float32(v[i]);
  const MassProperties exact = mass_properties(rounded, 1.0);
  mp = mass_properties(m, 1.0);
  EXPECT_LE(rel(mp.volume, exact.volume), 1e-12);
  EXPECT_LE(rel(mp.area, exact.area), 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], exact.principal_moments[k]), 1e-12);
  EXPECT_LE(rel(mp.volume, kIcoVolume), 1e-6);
  EXPECT_LE(rel(mp.area, kIcoArea), 1e-6);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], ico_inertia(kIcoVolume)), 1e-6);
}

TEST(Stl, ErrorsNameTheFileAndTheReason) {
  const TmpDir tmp("shapes_stl_errors");
  const std::string& dir = tmp.path;
  TriangleMesh m;
  std::string error;

  // Truncated binary: 12 triangles announced, 7 and a half present.
  const std::string cube_bin = binary_stl(box_mesh(1, 1, 1), "cube");
  const std::string trunc = dir + "/truncated.stl";
  write_file(trunc, cube_bin.substr(0, 84 + 50 * 7 + 20));
  EXPECT_FALSE(read_stl(trunc, m, error));
  EXPECT_NE(error.find(trunc + ": binary STL truncated: header says 12 triangles, file holds 7"), std::string::npos)
      << error;

  // ASCII with a misspelt keyword: line 1 "solid", then 7 lines per facet; break the second vertex
  // of the second facet, which is line 1 + 7 + 4 = 12.
  std::string text = ascii_stl(box_mesh(1, 1, 1), "cube");
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_NE(lines[11].find("vertex"), std::string::npos);
  lines[11].replace(lines[11].find("vertex"), 6, "vertx");
  std::string bad;
  for (const auto& l : lines) bad += l + "\n";
  const std::string bad_path = dir + "/bad_line.stl";
  write_file(bad_path, bad);
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line 12: expected 'vertex x y z', found 'vertx"), std::string::npos) << error;

  // A number that is not one.
  lines[11] = "      vertex 1 0 zero";
  bad.clear();
  for (const auto& l : lines) bad += l + "\n";
  write_file(bad_path, bad);
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line 12: expected 'vertex x y z'"), std::string::npos) << error;

  // Open mesh: one triangle removed (ASCII and binary).
  TriangleMesh open = box_mesh(1, 1, 1);
  open.triangles.erase(open.triangles.begin() + 4);
  const std::string open_path = dir + "/open.stl";
  write_file(open_path, ascii_stl(open, "open"));
  EXPECT_FALSE(read_stl(open_path, m, error));
  EXPECT_NE(error.find(open_path + ": mesh is not closed: edge ("), std::string::npos) << error;
  EXPECT_NE(error.find(") has 1 triangle"), std::string::npos) << error;
  write_file(open_path, binary_stl(open, "open"));
  EXPECT_FALSE(read_stl(open_path, m, error));
  EXPECT_NE(error.find(open_path + ": mesh is not closed"), std::string::npos) << error;

  // ASCII that stops in the middle of a facet; a missing file; an empty file.
  write_file(bad_path, text.substr(0, text.find("endloop")));
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line "), std::string::npos) << error;
  EXPECT_NE(error.find("file ends early; expected 'endloop'"), std::string::npos) << error;
  EXPECT_FALSE(read_stl(dir + "/missing.stl", m, error));
  EXPECT_NE(error.find(dir + "/missing.stl: cannot open file"), std::string::npos) << error;
  write_file(bad_path, "");
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": not an STL file"), std::string::npos) << error;
}

// ---- convex hull ------------------------------------------------------------------------------

TEST(ConvexHull, RandomPointsInCubePlusCornersGiveTheCube) {
  std::mt19937_64 g(7);
  std::vector<Vec3> pts;
  for (int i = 0; i < 600; ++i) pts.push_back(Vec3(uniform01(g), uniform01(g), uniform01(g)));
  // Corners spread through the list, so that earlier hulls of interior points get replaced.
  for (int k = 0; k < 8; ++k) pts.insert(pts.begin() + 75 * k, Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  TriangleMesh hull;
  std::string why;
  std::vector<int> used;
  ASSERT_TRUE(convex_hull(pts, hull, why, &used)) << why;
  ASSERT_TRUE(validate_mesh(hull, why)) << why;
  EXPECT_EQ(hull.vertices.size(), 8u);
  const MassProperties mp = mass_properties(hull, 1.0);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  EXPECT_EQ(count_facets(hull), 6);
  EXPECT_LE(max_convexity_violation(hull), 1e-12);
}

TEST(ConvexHull, PointsOnSphereAreAllOnOrInsideTheHull) {
  std::mt19937_64 g(11);
  std::vector<Vec3> pts;
  for (int i = 0; i < 400; ++i) {
    const double z = 2.0 * uniform01(g) - 1.0, phi = 2.0 * M_PI * uniform01(g), s = std::sqrt(1.0 - z * z);
    pts.push_back(Vec3(3.0 + s * std::cos(phi), -1.0 + s * std::sin(phi), 2.0 + z));
  }
  TriangleMesh hull;
  std::string why;
  std::vector<int> used;
  ASSERT_TRUE(convex_hull(pts, hull, why, &used)) << why;
  ASSERT_TRUE(validate_mesh(hull, why)) << why;
  EXPECT_EQ(used.size(), pts.size());  // every point of a sphere is extreme
  double worst = -INFINITY;
  for (const Vec3& p : pts) worst = std::max(worst, convex_distance(hull, p));
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(max_convexity_violation(hull), 1e-12);
  const MassProperties mp = mass_properties(hull, 1.0);
  EXPECT_LT(mp.volume, 4.0 / 3.0 * M_PI);  // inscribed in the unit sphere
  EXPECT_GT(mp.volume, 0.95 * 4.0 / 3.0 * M_PI);
}

TEST(ConvexHull, DegenerateInputIsReported) {
  std::vector<Vec3> flat = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(0.5, 0.2, 0)};
  TriangleMesh hull;
  std::string why;
  EXPECT_FALSE(convex_hull(flat, hull, why));
  EXPECT_NE(why.find("one plane"), std::string::npos) << why;
  EXPECT_FALSE(convex_hull({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, hull, why));
  EXPECT_NE(why.find("at least 4 points"), std::string::npos) << why;
}

// ---- stone generator --------------------------------------------------------------------------
