// Bed insertion (bed_insertion.hpp): no two pebbles of different stones closer than r1 + r2 + gap and
// every pebble inside the column with the gap (brute force over all pairs, rebuilt through Eigen's
// quaternion, not the code under test); unit quaternions; larger stones first; the same seed gives
// the same file bit for bit, another seed another file; the mass within one largest stone of the
// target; the placed curve within 2 percentage points at every sieve for a box bed; the stone file
// round trip and its errors; a column too small counts the stones it could not place and gives the
// tool's message; invalid input; a class without a template. No MPI, no PETSc.
#include "../scratch_dir.hpp"
#include "dem/shapes/bed_insertion.hpp"
#include "dem/shapes/stone_generator.hpp"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace dem;
using namespace dem::shapes;

namespace {

const double mm = 1e-3;

using dem::test::TmpDir;

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::trunc) << text; }

// Three cubic, one long and one flat generated stone at a low resolution (10 spheres, div 20): fast
// to build, still clumps of several pebbles.
const std::vector<StoneTemplate>& templates() {
  static const std::vector<StoneTemplate> all = [] {
    std::vector<StoneTemplate> t;
    const StoneClass cls[5] = {StoneClass::Cubic, StoneClass::Cubic, StoneClass::Cubic, StoneClass::Long, StoneClass::Flat};
    const std::uint64_t seed[5] = {1, 2, 3, 1, 1};
    SphereFillOptions fill;
    fill.spheres = 10;
    fill.div = 20;
    fill.volume_rows = 96;
    for (int i = 0; i < 5; ++i) {
      GeneratedStone g;
      StoneTemplate x;
      std::string why;
      EXPECT_TRUE(generate_stone(cls[i], seed[i], g, why)) << why;
      EXPECT_TRUE(build_template(g.mesh, fill, "t" + std::to_string(i), "test", x, why)) << why;
      EXPECT_EQ(x.shape_class, cls[i]);
      t.push_back(x);
    }
    return t;
  }();
  return all;
}

// A small box, not at the origin, with a 0.15 m bed: about 150 stones.
BedInsertionOptions small_box(std::uint64_t seed = 1) {
  BedInsertionOptions o;
  o.lo = Vec3(-0.1, 0.05, 0.02);
  o.hi = Vec3(0.2, 0.25, 0.32);
  o.bed_height = 0.15;
  o.seed = seed;
  return o;
}

double heaviest_stone(double density) {
  double m = 0.0;
  for (const StoneTemplate& t : templates()) m = std::max(m, density * scaled_to_sieve_size(t, 63 * mm).volume);
  return m;
}

// Pebbles rebuilt independently of placed_pebbles: Eigen's quaternion, the template scaled by hand.
std::vector<Sphere> pebbles_via_eigen(const PlacedStone& st) {
  const StoneTemplate& t = templates()[st.template_index];
  const Eigen::Matrix3d R = Quat(st.q[0], st.q[1], st.q[2], st.q[3]).toRotationMatrix();
  const double f = st.sieve_size / t.I;
  std::vector<Sphere> out;
  for (const Sphere& p : t.spheres) out.push_back(Sphere{st.position + R * (f * p.centre), f * p.radius});
  return out;
}

void expect_valid_bed(const BedInsertionResult& r, const BedInsertionOptions& o) {
  ASSERT_TRUE(r.ok) << r.error;
  const Vec3 lo = o.lo, hi(o.hi[0], o.hi[1], o.lo[2] + (o.fill_height > 0 ? o.fill_height : o.hi[2] - o.lo[2]));
  const double tol = 1e-12;
  std::vector<Sphere> all;
  std::vector<std::size_t> owner;
  for (std::size_t s = 0; s < r.stones.size(); ++s) {
    const PlacedStone& st = r.stones[s];
    const double qn = std::sqrt(st.q[0] * st.q[0] + st.q[1] * st.q[1] + st.q[2] * st.q[2] + st.q[3] * st.q[3]);
    ASSERT_NEAR(qn, 1.0, 1e-15) << "stone " << s;
    const std::vector<Sphere> mine = placed_pebbles(templates()[st.template_index], st);
    const std::vector<Sphere> ref = pebbles_via_eigen(st);
    ASSERT_EQ(mine.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) {
      ASSERT_LE((mine[i].centre - ref[i].centre).norm(), 1e-15) << s;
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(ref[i].centre[k] - ref[i].radius, lo[k] + o.gap - tol) << "stone " << s << " axis " << k;
        ASSERT_LE(ref[i].centre[k] + ref[i].radius, hi[k] - o.gap + tol) << "stone " << s << " axis " << k;
      }
      all.push_back(ref[i]);
      owner.push_back(s);
    }
    if (s > 0) {
      ASSERT_LE(st.sieve_size, r.stones[s - 1].sieve_size) << "larger stones first";
    }
  }
  EXPECT_EQ(all.size(), r.pebbles);
  double closest = 1e300;
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      if (owner[i] == owner[j]) continue;
      const double clearance = (all[i].centre - all[j].centre).norm() - all[i].radius - all[j].radius;
      closest = std::min(closest, clearance);
      ASSERT_GE(clearance, o.gap - tol) << "stones " << owner[i] << " and " << owner[j];
    }
  std::cout << r.stones.size() << " stones, " << all.size() << " pebbles; smallest clearance " << closest / mm
            << " mm (gap " << o.gap / mm << " mm)\n";
}

}  // namespace

TEST(BedInsertion, NoOverlapInsideTheColumnUnitQuaternionsLargestFirst) {
  const BedInsertionOptions o = small_box();
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.failed, 0u);
  EXPECT_GT(r.placed, 50u);
  expect_valid_bed(r, o);
  // A larger gap is kept too.
  BedInsertionOptions wide = o;
  wide.gap = 3 * mm;
  expect_valid_bed(insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), wide), wide);
}

TEST(BedInsertion, KeepOutBoxStaysFreeAndLowersTheMassTarget) {
  // The sleeper's place and the space above it: a chimney 0.1 m wide across the full box depth,
  // from z = 0.17 to the column top. No pebble may come closer than the gap to it (distance from the
  // centre to the box, computed here by clamping), and the bed-height target loses its volume.
  BedInsertionOptions o = small_box();
  o.hi[2] = 0.42;  // a taller column: the chimney takes room
  const BedInsertionResult plain = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  KeepOutBox chimney;
  chimney.lo = Vec3(0.0, 0.05, 0.17);
  chimney.hi = Vec3(0.1, 0.25, 0.42);
  o.keep_out.push_back(chimney);
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.failed, 0u);
  expect_valid_bed(r, o);
  // Footprint 0.3 x 0.2, bed height 0.15 (to z = 0.17): the chimney takes none of it...
  EXPECT_DOUBLE_EQ(r.mass_target, plain.mass_target);
  // ...but a 0.2 m bed height reaches 0.05 m into it: 0.1 x 0.2 x 0.05 of 0.3 x 0.2 x 0.2.
  BedInsertionOptions taller = o;
  taller.bed_height = 0.2;
  BedInsertionOptions taller_plain = taller;
  taller_plain.keep_out.clear();
  EXPECT_NEAR(bed_target_mass(taller) / bed_target_mass(taller_plain), 1.0 - 0.001 / 0.012, 1e-12);
  std::size_t near_it = 0;
  double closest = 1e300;
  for (const PlacedStone& st : r.stones)
    for (const Sphere& p : pebbles_via_eigen(st)) {
      const Vec3 q = p.centre.cwiseMax(chimney.lo).cwiseMin(chimney.hi);
      const double clearance = (p.centre - q).norm() - p.radius;
      closest = std::min(closest, clearance);
      ASSERT_GE(clearance, o.gap - 1e-12) << "a pebble of a stone at " << st.position.transpose() << " enters the keep-out box";
      if (clearance < 10 * mm) ++near_it;
    }
  EXPECT_GT(near_it, 0u) << "stones must still fill up to the box, or the test shows nothing";
  // The column volume of the loose porosity excludes the chimney: 0.3 x 0.2 x 0.4 - 0.1 x 0.2 x 0.25.
  EXPECT_NEAR(r.column_volume, 0.024 - 0.005, 1e-12);
  // Invalid box.
  BedInsertionOptions bad = o;
  bad.keep_out[0].hi[2] = 0.1;
  const BedInsertionResult e = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), bad);
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.error.find("keep-out box 1"), std::string::npos) << e.error;
}

TEST(BedInsertion, KeepInHalfSpacesHoldEveryPebbleAndShrinkTheColumn) {
  // A track-like slope: the half-space above the plane through (y = 0.1, z = 0.02) rising 1:1
  // towards +y (inward normal (0, 1, -1)/sqrt 2), in the 0.3 x 0.2 x 0.28 column of small_box().
  // Every pebble stays inside it by the gap, stones still reach it, and the column loses the wedge
  // outside the plane.
  BedInsertionOptions o = small_box();
  o.target_mass = 0.1 * bed_target_mass(small_box());
  HalfSpace slope;
  slope.point = Vec3(0.0, 0.1, 0.02);
  slope.normal = Vec3(0.0, 1.0, -1.0).normalized();
  o.keep_in.push_back(slope);
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.failed, 0u);
  expect_valid_bed(r, o);
  std::size_t near_it = 0;
  for (const PlacedStone& st : r.stones)
    for (const Sphere& p : pebbles_via_eigen(st)) {
      const double clearance = slope.distance(p.centre) - p.radius;
      ASSERT_GE(clearance, o.gap - 1e-12) << "a pebble of a stone at " << st.position.transpose() << " crosses the slope";
      if (clearance < 10 * mm) ++near_it;
    }
  EXPECT_GT(near_it, 0u) << "stones must lie against the slope, or the test shows nothing";
  // Inside: y - 0.1 >= z - 0.02: of the cross-section y in [0.05, 0.25], z in [0.02, 0.30] the
  // triangle 0.15 x 0.15 / 2 = 0.01125 m^2 is left: volume 0.3 x 0.01125 (to 1 % on the grid).
  EXPECT_NEAR(r.column_volume / (0.3 * 0.01125), 1.0, 0.01);
  HalfSpace bad = slope;
  bad.normal = Vec3(0.0, 2.0, 0.0);
  o.keep_in.push_back(bad);
  const BedInsertionResult e = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.error.find("keep-in half-space 2"), std::string::npos) << e.error;
}

TEST(BedInsertion, MassWithinOneLargestStoneOfTheTarget) {
  for (std::uint64_t seed : {1, 2, 3}) {
    BedInsertionOptions o = small_box(seed);
    const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
    ASSERT_TRUE(r.ok) << r.error;
    const double target = 2650.0 * (1 - 0.45) * 0.3 * 0.2 * 0.15;
    EXPECT_NEAR(r.mass_target, target, 1e-12 * target);
    EXPECT_EQ(r.failed, 0u);
    EXPECT_NEAR(r.mass_placed, target, heaviest_stone(o.density)) << "seed " << seed;
    double sum = 0.0, volume = 0.0;
    for (const PlacedStone& st : r.stones) {
      sum += st.mass;
      volume += scaled_to_sieve_size(templates()[st.template_index], st.sieve_size).volume;
    }
    EXPECT_NEAR(sum, r.mass_placed, 1e-12 * sum);
    EXPECT_NEAR(volume * o.density, r.mass_placed, 1e-12 * sum);
    EXPECT_NEAR(r.porosity, 1.0 - volume / (0.3 * 0.2 * 0.3), 1e-12);
  }
  // A mass given directly wins over the bed height.
  BedInsertionOptions o = small_box();
  o.target_mass = 5.0;
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.mass_target, 5.0);
  EXPECT_NEAR(r.mass_placed, 5.0, heaviest_stone(o.density));
}

TEST(BedInsertion, DefaultBoxCurveWithinTwoPointsAtEverySieve) {
  // The default box 0.6 x 0.35 x 0.5 m with a 0.30 m bed, in a 0.6 m column: at the box height the
  // loose stones (solid fraction 0.33) come near the jamming limit of random sequential addition
  // and ~0.4 % of the mass finds no place (docs/stones.md); here every stone must be placed.
  BedInsertionOptions o;
  o.bed_height = 0.30;
  o.fill_height = 0.6;
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  std::cout << format_bed_report(r, o);
  EXPECT_EQ(r.failed, 0u);
  EXPECT_NEAR(r.mass_placed, r.mass_target, heaviest_stone(o.density));
  for (const SieveRow& row : r.placed_report.rows)
    EXPECT_LE(std::abs(row.sampled - row.target_truncated), 2.0) << row.size / mm << " mm";
  EXPECT_GE(r.placed_report.main_band_sampled, kMainBandMinimumShare);
  // The same through the gradation functions on the placed stones.
  std::vector<double> sieves;
  for (const SieveRow& row : r.placed_report.rows) sieves.push_back(row.size);
  const std::vector<double> placed = sampled_curve(r.placed_sample, sieves);
  const std::vector<double> target = truncated_passing(SieveCurve::tbt2140_special_mid_band(), o.smallest);
  for (std::size_t i = 0; i < sieves.size(); ++i) EXPECT_LE(std::abs(placed[i] - target[i]), 2.0) << i;
  // Orientations look uniform: the mean world direction of the body z axis is near 0.
  Vec3 mean = Vec3::Zero();
  for (const PlacedStone& st : r.stones) mean += rotation_of(st.q).col(2);
  mean /= (double)r.stones.size();
  EXPECT_LT(mean.norm(), 0.1) << mean.transpose();
  // No stone failed, so the placed report is the sampler's, bit for bit.
  EXPECT_EQ(format_gradation_report(r.placed_report), format_gradation_report(r.sampled_report));
  for (std::size_t i = 0; i < sieves.size(); ++i) EXPECT_EQ(r.placed_report.rows[i].sampled, r.sampled_report.rows[i].sampled);
  expect_valid_bed(r, o);
}

TEST(BedInsertion, SameSeedSameFileOtherSeedOtherFile) {
  const TmpDir tmp("bed_seed");
  auto file_of = [&](std::uint64_t seed, const std::string& name) {
    const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), small_box(seed));
    EXPECT_TRUE(r.ok) << r.error;
    StoneFile f;
    f.templates = {"a.tmpl", "b.tmpl", "c.tmpl", "d.tmpl", "e.tmpl"};
    f.density = 2650.0;
    f.stones = r.stones;
    std::string why;
    EXPECT_TRUE(write_stone_file(tmp.path + "/" + name, f, why, "seed " + std::to_string(seed))) << why;
    return read_file(tmp.path + "/" + name);
  };
  const std::string a = file_of(7, "a.txt"), b = file_of(7, "b.txt"), c = file_of(8, "c.txt");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a.substr(a.find("stones ")), c.substr(c.find("stones ")));
  EXPECT_FALSE(std::filesystem::exists(tmp.path + "/a.txt.tmp"));
  // Random template choice is reproducible too, and differs from round-robin.
  BedInsertionOptions o = small_box(7);
  o.choice = TemplateChoice::Random;
  const BedInsertionResult r1 = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  const BedInsertionResult r2 = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  const BedInsertionResult rr = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), small_box(7));
  ASSERT_EQ(r1.stones.size(), r2.stones.size());
  std::size_t same_template = 0;
  for (std::size_t i = 0; i < r1.stones.size(); ++i) {
    EXPECT_EQ(r1.stones[i].template_index, r2.stones[i].template_index);
    EXPECT_EQ(r1.stones[i].position, r2.stones[i].position);
    if (i < rr.stones.size()) same_template += r1.stones[i].template_index == rr.stones[i].template_index;
  }
  EXPECT_LT(same_template, r1.stones.size());
}

TEST(BedInsertion, StoneFileRoundTripIsExact) {
  const TmpDir tmp("bed_file");
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), small_box(3));
  ASSERT_TRUE(r.ok) << r.error;
  StoneFile f, back;
  f.templates = {"templates/cubic_0.tmpl", "/abs/long 0.tmpl", "x.txt", "y.txt", "z.txt"};
  f.density = 2650.0;
  f.stones = r.stones;
  const std::string path = tmp.path + "/bed.txt";
  std::string why;
  ASSERT_TRUE(write_stone_file(path, f, why, "line one\n\nline three")) << why;
  const std::string text = read_file(path);
  EXPECT_EQ(text.rfind("# line one\n#\n# line three\nballastdem-stones 1\n", 0), 0u) << text.substr(0, 80);
  EXPECT_NE(text.find("\nballastdem-stones 1\ntemplate templates/cubic_0.tmpl\ntemplate /abs/long 0.tmpl\n"),
            std::string::npos);
  EXPECT_NE(text.find("\ndensity 2650\nstones " + std::to_string(r.stones.size()) + "\n1 "), std::string::npos);
  ASSERT_TRUE(read_stone_file(path, back, why)) << why;
  EXPECT_EQ(back.templates, f.templates);
  EXPECT_EQ(back.density, f.density);
  ASSERT_EQ(back.stones.size(), f.stones.size());
  for (std::size_t i = 0; i < f.stones.size(); ++i) {
    EXPECT_EQ(back.stones[i].template_index, f.stones[i].template_index) << i;
    EXPECT_EQ(back.stones[i].sieve_size, f.stones[i].sieve_size) << i;  // bitwise
    EXPECT_EQ(back.stones[i].position, f.stones[i].position) << i;
    EXPECT_EQ(back.stones[i].q, f.stones[i].q) << i;
  }
  ASSERT_TRUE(write_stone_file(tmp.path + "/again.txt", back, why, "line one\n\nline three")) << why;
  EXPECT_EQ(read_file(tmp.path + "/again.txt"), text);
  EXPECT_EQ(resolve_template_path(path, "templates/cubic_0.tmpl"), tmp.path + "/templates/cubic_0.tmpl");
  EXPECT_EQ(resolve_template_path(path, "/abs/long 0.tmpl"), "/abs/long 0.tmpl");
  EXPECT_EQ(resolve_template_path("bed.txt", "t.tmpl"), "t.tmpl");

  // Writer refusals.
  StoneFile w = f;
  w.stones[0].template_index = 5;
  EXPECT_FALSE(write_stone_file(path, w, why));
  EXPECT_NE(why.find(path + ": stone 1: template index 5 out of range (5 templates)"), std::string::npos) << why;
  EXPECT_EQ(read_file(path), text);  // the old file is untouched
  w = f;
  w.templates[1] = " padded";
  EXPECT_FALSE(write_stone_file(path, w, why));
  EXPECT_FALSE(write_stone_file(tmp.path + "/no/such/dir/bed.txt", f, why));
  EXPECT_NE(why.find("cannot open"), std::string::npos) << why;

  // Reader errors name the file and the line.
  const std::string good =
      "# c\n"                                          // 1
      "ballastdem-stones 1\n"                          // 2
      "template a.tmpl\n"                              // 3
      "template b.tmpl\n"                              // 4
      "density 2650\n"                                 // 5
      "stones 2\n"                                     // 6
      "1 0 0.04 0.1 0.1 0.1 1 0 0 0\n"                 // 7
      "2 1 0.03 0.2 0.1 0.1 0 0 0.6 0.8\n";            // 8
  const std::string p = tmp.path + "/e.txt";
  write_file(p, good);
  ASSERT_TRUE(read_stone_file(p, back, why)) << why;
  EXPECT_EQ(back.stones[1].q[3], 0.8);
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& where) {
    std::string t = good;
    const auto at = t.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    write_file(p, t);
    EXPECT_FALSE(read_stone_file(p, back, why)) << from << " -> " << to;
    EXPECT_NE(why.find(p + ": " + where), std::string::npos) << why;
  };
  expect_error("ballastdem-stones 1", "ballastdem-stones 2", "line 2: stone file format version 2");
  expect_error("ballastdem-stones 1", "stones 1", "line 2: expected 'ballastdem-stones <version>'");
  expect_error("density 2650", "density -1", "line 5: expected 'density <positive number>'");
  expect_error("density 2650\n", "", "line 5: expected 'template <path>' or 'density <kg/m^3>', found 'stones 2'");
  expect_error("2 1 0.03", "3 1 0.03", "line 8: stone id 3, expected 2");
  expect_error("2 1 0.03", "2 2 0.03", "line 8: stone 2: template index 2 out of range (2 templates)");
  expect_error("0 0 0.6 0.8", "0 0 0.6 0.9", "line 8: stone 2: quaternion norm");
  expect_error("0.1 0.1 0.1 1 0 0 0", "0.1 x 0.1 1 0 0 0", "line 7: stone 1: expected '<id> <template>");
  expect_error("2 1 0.03 0.2 0.1 0.1 0 0 0.6 0.8\n", "", "line 7: file ends after 1 of 2 stones");
  expect_error("0 0 0.6 0.8\n", "0 0 0.6 0.8\nmore\n", "line 9: unexpected text after the 2 stones");
  expect_error("template a.tmpl\ntemplate b.tmpl\n", "", "line 3: expected 'template <path>', found 'density 2650'");
  EXPECT_FALSE(read_stone_file(tmp.path + "/none.txt", back, why));
  EXPECT_NE(why.find(tmp.path + "/none.txt: cannot open file"), std::string::npos) << why;
}

TEST(BedInsertion, ColumnTooSmallCountsTheStonesNotPlacedAndGivesTheToolMessage) {
  BedInsertionOptions o = small_box();
  o.fill_height = 0.08;  // a 0.15 m bed's loose stones do not fit in 8 cm
  o.max_attempts_per_stone = 200;
  const BedInsertionResult r = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_GT(r.failed, 0u);
  EXPECT_EQ(r.failed, r.failed_stones.size());
  EXPECT_EQ(r.placed, r.stones.size());
  EXPECT_NEAR(r.mass_placed + r.mass_failed, r.mass_sampled, 1e-12 * r.mass_sampled);
  EXPECT_LT(r.mass_placed, r.mass_sampled);
  EXPECT_LT(r.placed_report.mass_sampled, r.sampled_report.mass_sampled);
  std::string msg;
  EXPECT_FALSE(insertion_acceptable(r, msg));
  std::cout << "message: " << msg << "\n";
  EXPECT_NE(msg.find(std::to_string(r.failed) + " of " + std::to_string(r.failed + r.placed) + " stones"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find("give a taller fill height (--fill-height, e.g."), std::string::npos) << msg;
  const std::string report = format_bed_report(r, o);
  EXPECT_NE(report.find("## Gradation of the placed stones"), std::string::npos);
  EXPECT_NE(report.find("found no free place after 200 attempts"), std::string::npos);
  expect_valid_bed(r, o);  // what was placed is still valid
  // The same bed in a column of the box height, with the default attempts, passes.
  o.fill_height = 0.0;
  o.max_attempts_per_stone = BedInsertionOptions().max_attempts_per_stone;
  const BedInsertionResult ok = insert_bed(templates(), SieveCurve::tbt2140_special_mid_band(), o);
  EXPECT_TRUE(insertion_acceptable(ok, msg)) << msg;
  EXPECT_EQ(msg, "");
}

TEST(BedInsertion, InvalidInputAndMissingClasses) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  BedInsertionResult r = insert_bed({}, c, small_box());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error, "no stone templates given");
  BedInsertionOptions o = small_box();
  o.hi[1] = o.lo[1];
  EXPECT_FALSE(insert_bed(templates(), c, o).ok);
  o = small_box();
  o.bed_height = 0.0;
  r = insert_bed(templates(), c, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no bed mass"), std::string::npos) << r.error;
  o = small_box();
  o.gap = -1e-3;
  EXPECT_FALSE(insert_bed(templates(), c, o).ok);
  o = small_box();
  o.smallest = 10 * mm;
  r = insert_bed(templates(), c, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("smallest size 10 mm"), std::string::npos) << r.error;
  // Only cubic templates: long and flat stones borrow them, and the notes say so.
  const std::vector<StoneTemplate> cubic(templates().begin(), templates().begin() + 3);
  r = insert_bed(cubic, c, small_box());
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(r.notes.size(), 2u);
  EXPECT_NE(r.notes[0].find("no long template"), std::string::npos) << r.notes[0];
  EXPECT_NE(r.notes[1].find("no flat template"), std::string::npos) << r.notes[1];
  for (const PlacedStone& st : r.stones) EXPECT_LT(st.template_index, 3);
  // With all classes present, round-robin uses every template.
  r = insert_bed(templates(), c, small_box());
  std::vector<int> used(5, 0);
  for (const PlacedStone& st : r.stones) ++used[st.template_index];
  for (int i = 0; i < 5; ++i) EXPECT_GT(used[i], 0) << i;
  EXPECT_TRUE(r.notes.empty());
}
