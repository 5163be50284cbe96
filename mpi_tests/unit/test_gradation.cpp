// Gradation sampler (physics spec §7, issue 4 item 3): the sampled curve against the target, every
// sieve within 2 percentage points (after the truncation at the smallest size, gradation.hpp) for the
// box-test bed and 10 seeds; the "fraction by mass, then one stone" counter-example that the same check
// rejects; determinism; class shares; a user curve; curve validation and the file reader's errors;
// tiny and invalid inputs.
#include <gtest/gtest.h>

#include "dem/shapes/gradation.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

using namespace dem::shapes;

namespace {

const double mm = 1e-3;
const double kDensity = 2650.0;

// Cube-ish mass model, m = rho k_class s^3 with s the sieve (intermediate) size: a long stone is
// heavier and a flat one lighter than a cubic stone of the same intermediate dimension.
double k_of(ShapeClass c) { return c == ShapeClass::Cubic ? 0.5 : c == ShapeClass::Long ? 0.65 : 0.3; }
double simple_mass(double s, ShapeClass c, std::uint64_t) { return kDensity * k_of(c) * s * s * s; }
const double kHeaviestStone = kDensity * 0.65 * std::pow(63 * mm, 3);  // bound for the error estimate

// Box-test bed (spec §7): 0.6 x 0.35 x 0.5 m box minus the 0.3 x 0.35 x 0.2 m sleeper, porosity 0.4.
// (0.105 - 0.021) m^3 x 0.6 x 2650 kg/m^3 = 133.6 kg. The brief quoted "about 254 kg"; both are run.
const double kBoxBedMass = (0.6 * 0.35 * 0.5 - 0.3 * 0.35 * 0.2) * (1.0 - 0.4) * kDensity;

void expect_within(const GradationSample& g, double tol_pp, const std::string& what, double* worst = nullptr) {
  ASSERT_TRUE(g.ok) << what << ": " << g.error;
  ASSERT_FALSE(g.stones.empty()) << what;
  for (const SieveRow& row : g.report.rows) {
    const double dev = row.sampled - row.target_truncated;
    EXPECT_LE(std::abs(dev), tol_pp) << what << " at " << row.size / mm << " mm: sampled " << row.sampled
                                     << " %, target " << row.target_truncated << " %";
    if (worst) *worst = std::max(*worst, std::abs(dev));
  }
}

}  // namespace

TEST(Gradation, MidBandCurveAndTruncationConvention) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  ASSERT_EQ(c.size.size(), 5u);
  EXPECT_DOUBLE_EQ(c.size[0], 22.4 * mm);
  EXPECT_DOUBLE_EQ(c.passing[2], 47.5);
  // The 31.5-50 mm band of the mid-band (spec: 71.5 %).
  EXPECT_NEAR(passing_at(c, 50 * mm) - passing_at(c, 31.5 * mm), 71.5, 1e-12);
  // Truncation at 22.4 mm: P' = 100 (P - 1.5) / 98.5.
  const std::vector<double> t = truncated_passing(c, 22.4 * mm);
  ASSERT_EQ(t.size(), 5u);
  const double want[5] = {0.0, 100 * 11.5 / 98.5, 100 * 46.0 / 98.5, 100 * 83.0 / 98.5, 100.0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(t[i], want[i], 1e-12) << i;
  EXPECT_NEAR(t[2], 46.70, 0.005);
  // Log-linear interpolation inside a fraction, and the truncation at a size inside it.
  const double p25 = 1.5 + std::log(25.0 / 22.4) / std::log(31.5 / 22.4) * 11.5;
  EXPECT_NEAR(passing_at(c, 25 * mm), p25, 1e-12);
  const std::vector<double> t25 = truncated_passing(c, 25 * mm);
  ASSERT_EQ(t25.size(), 5u);
  EXPECT_EQ(t25[0], 0.0);
  EXPECT_NEAR(t25[1], 100 * (13 - p25) / (100 - p25), 1e-12);
  EXPECT_TRUE(std::isnan(passing_at(c, 16 * mm)));  // nothing known below the first sieve
  EXPECT_EQ(passing_at(c, 70 * mm), 100.0);
  EXPECT_TRUE(truncated_passing(c, 16 * mm).empty());
  EXPECT_TRUE(truncated_passing(c, 63 * mm).empty());
}

TEST(Gradation, BoxBedMidBandWithinTwoPointsForTenSeeds) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  EXPECT_NEAR(kBoxBedMass, 133.56, 0.01);
  double worst = 0.0, worst_bound_ratio = 0.0;
  for (double bed : {kBoxBedMass, 254.0}) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const GradationSample g = sample_gradation(c, bed, simple_mass, ClassMix{}, seed, 22.4 * mm);
      const std::string what = "bed " + std::to_string(bed) + " kg, seed " + std::to_string(seed);
      expect_within(g, 2.0, what, &worst);
      // The documented bound: within 100 m_max / M_sampled percentage points at every sieve.
      const double bound = 100.0 * kHeaviestStone / g.report.mass_sampled;
      EXPECT_LE(g.report.max_abs_deviation, bound) << what;
      worst_bound_ratio = std::max(worst_bound_ratio, g.report.max_abs_deviation / bound);
      EXPECT_GE(g.report.main_band_sampled, kMainBandMinimumShare) << what;
      EXPECT_NEAR(g.report.main_band_sampled, g.report.main_band_target_truncated, 2.0) << what;
      EXPECT_NEAR(g.report.mass_sampled, bed, kHeaviestStone) << what;
      for (const Stone& st : g.stones) {
        ASSERT_GT(st.size, 22.4 * mm);
        ASSERT_LE(st.size, 63 * mm);
        ASSERT_GT(st.size, st.fraction_lo);
        ASSERT_LE(st.size, st.fraction_hi);
      }
      if (seed == 1 && bed == kBoxBedMass) std::cout << format_gradation_report(g.report);
    }
  }
  EXPECT_NEAR(kBoxBedMass, 133.56, 0.01);
  std::cout << "worst sieve deviation over 2 beds x 10 seeds: " << worst << " pp (" << worst_bound_ratio
            << " of the documented bound)\n";
}

// Counter-example (spec §7): draw the fraction first with probability = its mass share, then one
// stone log-uniformly inside it, until the bed mass is reached. Coarse stones weigh more, so the mass
// shifts coarse: about 22.7 % instead of 47.5 % passing 40 mm (22.6 % vs 46.7 % after truncation).
// The 2-point check used above must reject it.
TEST(Gradation, FractionFirstThenOneStoneGivesTheWrongCurve) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  const std::vector<double> t = truncated_passing(c, 22.4 * mm);
  std::vector<Stone> stones;
  double total = 0.0;
  for (std::uint64_t i = 0; total < kBoxBedMass; ++i) {
    const double u = dem::counter_uniform(7, 100, i) * 100.0;
    std::size_t k = 1;
    while (k + 1 < t.size() && u >= t[k]) ++k;  // fraction (size[k-1], size[k]] by mass share
    const double lo = c.size[k - 1], hi = c.size[k];
    const double s = lo * std::pow(hi / lo, 1.0 - dem::counter_uniform(7, 101, i));
    const double m = simple_mass(s, ShapeClass::Cubic, i);
    stones.push_back(Stone{s, ShapeClass::Cubic, m, i, lo, hi});
    total += m;
  }
  const std::vector<double> wrong = sampled_curve(stones, c.size);
  std::cout << "fraction-first method: passing 40 mm = " << wrong[2] << " % (target " << t[2] << " %)\n";
  EXPECT_NEAR(wrong[2], 22.6, 3.0);         // the spec's 22.7 % (before truncation)
  EXPECT_GT(std::abs(wrong[2] - t[2]), 15.0);  // far outside the 2-point tolerance
  double worst = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) worst = std::max(worst, std::abs(wrong[i] - t[i]));
  EXPECT_GT(worst, 2.0);
}

TEST(Gradation, DeterministicFromTheSeed) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  const GradationSample a = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, 42);
  const GradationSample b = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, 42);
  const GradationSample d = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, 43);
  ASSERT_TRUE(a.ok && b.ok && d.ok);
  ASSERT_EQ(a.stones.size(), b.stones.size());
  for (std::size_t i = 0; i < a.stones.size(); ++i) {
    ASSERT_EQ(a.stones[i].size, b.stones[i].size) << i;  // bitwise
    ASSERT_EQ(a.stones[i].mass, b.stones[i].mass) << i;
    ASSERT_EQ(a.stones[i].shape, b.stones[i].shape) << i;
    ASSERT_EQ(a.stones[i].draw, b.stones[i].draw) << i;
  }
  EXPECT_EQ(format_gradation_report(a.report), format_gradation_report(b.report));
  std::size_t same = 0;
  for (std::size_t i = 0; i < std::min(a.stones.size(), d.stones.size()); ++i)
    same += a.stones[i].size == d.stones[i].size;
  EXPECT_LT(same, 5u);
  // The default arguments are the mid-band defaults: mix 80/10/10, seed 1, smallest 22.4 mm.
  const GradationSample e = sample_gradation(c, kBoxBedMass, simple_mass);
  const GradationSample f = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{0.8, 0.1, 0.1}, 1, 22.4 * mm);
  ASSERT_EQ(e.stones.size(), f.stones.size());
  for (std::size_t i = 0; i < e.stones.size(); ++i) ASSERT_EQ(e.stones[i].size, f.stones[i].size);
}

TEST(Gradation, ClassSharesByMassFollowTheMix) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const GradationSample g = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, seed);
    ASSERT_TRUE(g.ok);
    const GradationReport& r = g.report;
    const double want[3] = {80, 10, 10};
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(100 * r.mass[k] / r.mass_sampled, want[k], 1.0) << "seed " << seed << " class " << k;
    // Per fraction too: within one heaviest stone of the fraction.
    for (double hi : {31.5 * mm, 40 * mm, 50 * mm, 63 * mm}) {
      double mf = 0, mc[3] = {0, 0, 0};
      for (const Stone& st : g.stones)
        if (st.fraction_hi == hi) {
          mf += st.mass;
          mc[(int)st.shape] += st.mass;
        }
      const double heaviest = kDensity * 0.65 * hi * hi * hi;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(mc[k], want[k] / 100 * mf, heaviest) << hi;
    }
    // By count the light flat stones are more numerous than 10 %, the heavy long ones fewer.
    const double n = (double)r.stones;
    EXPECT_GT(r.count[2] / n, 0.12);
    EXPECT_LT(r.count[1] / n, 0.10);
    EXPECT_EQ(r.count[0] + r.count[1] + r.count[2], r.stones);
  }
  // A class with a zero share never occurs; the mix is normalised.
  const GradationSample only_cubic = sample_gradation(c, 20.0, simple_mass, ClassMix{2.0, 0.0, 0.0}, 3);
  ASSERT_TRUE(only_cubic.ok);
  EXPECT_EQ(only_cubic.report.count[0], only_cubic.report.stones);
  const GradationSample no_flat = sample_gradation(c, 50.0, simple_mass, ClassMix{3.0, 1.0, 0.0}, 3);
  ASSERT_TRUE(no_flat.ok);
  EXPECT_EQ(no_flat.report.count[2], 0u);
  EXPECT_NEAR(100 * no_flat.report.mass[1] / no_flat.report.mass_sampled, 25.0, 1.0);
  EXPECT_FALSE(sample_gradation(c, 50.0, simple_mass, ClassMix{0, 0, 0}, 3).ok);
  EXPECT_FALSE(sample_gradation(c, 50.0, simple_mass, ClassMix{0.9, 0.2, -0.1}, 3).ok);
}

TEST(Gradation, UserCurveFirstGrade) {
  // Newly-built first grade (spec §7), mid-band of 0-5/5-15/25-40/55-75/92-97/100 %.
  SieveCurve c;
  std::string err;
  ASSERT_TRUE(make_sieve_curve({16 * mm, 25 * mm, 35.5 * mm, 45 * mm, 56 * mm, 63 * mm},
                               {2.5, 10, 32.5, 65, 94.5, 100}, c, err, "first grade mid-band"))
      << err;
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const GradationSample g = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, seed, 16 * mm);
    expect_within(g, 2.0, "first grade, seed " + std::to_string(seed), &worst);
    EXPECT_NEAR(g.report.unsampled_percent, 2.5, 1e-12);
  }
  std::cout << "first grade: worst sieve deviation " << worst << " pp\n";
  // The default smallest size (22.4 mm) lies inside the 16-25 mm fraction: interpolated, no stone below.
  const GradationSample g = sample_gradation(c, kBoxBedMass, simple_mass);
  ASSERT_TRUE(g.ok) << g.error;
  for (const Stone& st : g.stones) ASSERT_GT(st.size, 22.4 * mm);
  EXPECT_NEAR(g.report.unsampled_percent, 2.5 + std::log(22.4 / 16) / std::log(25.0 / 16) * 7.5, 1e-12);
  expect_within(g, 2.0, "first grade, smallest 22.4 mm");
  // A larger smallest size skips whole fractions.
  const SieveCurve mid = SieveCurve::tbt2140_special_mid_band();
  const GradationSample g31 = sample_gradation(mid, kBoxBedMass, simple_mass, ClassMix{}, 5, 31.5 * mm);
  expect_within(g31, 2.0, "mid-band, smallest 31.5 mm");
  EXPECT_NEAR(g31.report.rows[1].sampled, 0.0, 0.0);
  EXPECT_NEAR(g31.report.renormalisation, 100.0 / 87.0, 1e-12);
  // Smallest size outside [first sieve, last sieve): a clear error.
  const GradationSample bad = sample_gradation(mid, kBoxBedMass, simple_mass, ClassMix{}, 1, 16 * mm);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("smallest size 16 mm"), std::string::npos) << bad.error;
  EXPECT_FALSE(sample_gradation(mid, kBoxBedMass, simple_mass, ClassMix{}, 1, 63 * mm).ok);
}

TEST(Gradation, CurveValidationNamesTheEntry) {
  SieveCurve c;
  std::string err;
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 40 * mm, 31.5 * mm, 63 * mm}, {1, 40, 60, 100}, c, err));
  EXPECT_NE(err.find("sieve 3 (31.5 mm)"), std::string::npos) << err;
  EXPECT_NE(err.find("ascending"), std::string::npos) << err;
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 31.5 * mm, 40 * mm, 63 * mm}, {1, 20, 15, 100}, c, err));
  EXPECT_NE(err.find("sieve 3 (40 mm)"), std::string::npos) << err;
  EXPECT_NE(err.find("decrease"), std::string::npos) << err;
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 31.5 * mm, 63 * mm}, {1, 20, 99}, c, err));
  EXPECT_NE(err.find("sieve 3 (63 mm)"), std::string::npos) << err;
  EXPECT_NE(err.find("100"), std::string::npos) << err;
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 22.4 * mm, 63 * mm}, {1, 20, 100}, c, err));  // equal sizes
  EXPECT_NE(err.find("sieve 2"), std::string::npos) << err;
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 31.5 * mm, 63 * mm}, {-1, 20, 100}, c, err));
  EXPECT_NE(err.find("sieve 1"), std::string::npos) << err;
  EXPECT_FALSE(make_sieve_curve({63 * mm}, {100}, c, err));
  EXPECT_FALSE(make_sieve_curve({22.4 * mm, 63 * mm}, {1, 20, 100}, c, err));
  EXPECT_FALSE(make_sieve_curve({0.0, 63 * mm}, {0, 100}, c, err));
  EXPECT_TRUE(c.size.empty());  // untouched by failures
  EXPECT_TRUE(make_sieve_curve({22.4 * mm, 63 * mm}, {0, 100}, c, err)) << err;
  // A curve built by hand is validated by the sampler as well.
  SieveCurve hand;
  hand.name = "hand";
  hand.size = {22.4 * mm, 63 * mm};
  hand.passing = {0, 90};
  const GradationSample g = sample_gradation(hand, 10.0, simple_mass);
  EXPECT_FALSE(g.ok);
  EXPECT_NE(g.error.find("hand"), std::string::npos) << g.error;
}

TEST(Gradation, FileReaderNamesFileAndLine) {
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/gradation_good.txt";
  {
    std::ofstream f(good);
    f << "# TB/T 2140 special grade, mid-band\n"
         "22.4 1.5\n"
         "\n"
         "31.5\t13   # tab separated, trailing comment\n"
         "40 47.5\n"
         "  50 84.5\r\n"
         "63 100\n";
  }
  SieveCurve c;
  std::string err;
  ASSERT_TRUE(read_sieve_curve(good, c, err)) << err;
  const SieveCurve ref = SieveCurve::tbt2140_special_mid_band();
  ASSERT_EQ(c.size.size(), ref.size.size());
  for (std::size_t i = 0; i < c.size.size(); ++i) {
    EXPECT_NEAR(c.size[i], ref.size[i], 1e-15);
    EXPECT_EQ(c.passing[i], ref.passing[i]);
  }
  EXPECT_EQ(c.name, good);

  const std::string bad = dir + "/gradation_bad.txt";
  {
    std::ofstream f(bad);
    f << "# header\n22.4 1.5\n31.5 13\n40 forty\n63 100\n";
  }
  EXPECT_FALSE(read_sieve_curve(bad, c, err));
  EXPECT_NE(err.find(bad + ":4:"), std::string::npos) << err;
  EXPECT_NE(err.find("40 forty"), std::string::npos) << err;

  // A validation error is reported at the line of the offending entry.
  EXPECT_FALSE(parse_sieve_curve("# c\n22.4 1.5\n\n40 47.5\n31.5 13\n63 100\n", "curve.txt", c, err));
  EXPECT_NE(err.find("curve.txt:5: sieve 3 (31.5 mm)"), std::string::npos) << err;
  EXPECT_FALSE(parse_sieve_curve("22.4 1.5\n31.5 13\n63 99 # not 100\n", "curve.txt", c, err));
  EXPECT_NE(err.find("curve.txt:3:"), std::string::npos) << err;
  EXPECT_FALSE(parse_sieve_curve("22.4 1.5 7\n63 100\n", "curve.txt", c, err));  // extra column
  EXPECT_NE(err.find("curve.txt:1:"), std::string::npos) << err;
  EXPECT_FALSE(parse_sieve_curve("# empty\n", "curve.txt", c, err));
  EXPECT_NE(err.find("curve.txt"), std::string::npos) << err;
  EXPECT_FALSE(read_sieve_curve(dir + "/no_such_gradation.txt", c, err));
  EXPECT_NE(err.find("no_such_gradation.txt"), std::string::npos) << err;
  std::remove(good.c_str());
  std::remove(bad.c_str());
}

TEST(Gradation, SampledCurveHelper) {
  std::vector<Stone> st = {{25 * mm, ShapeClass::Cubic, 1.0, 0, 22.4 * mm, 31.5 * mm},
                           {31.5 * mm, ShapeClass::Flat, 2.0, 1, 22.4 * mm, 31.5 * mm},  // on the sieve: passes
                           {45 * mm, ShapeClass::Long, 3.0, 2, 40 * mm, 50 * mm},
                           {60 * mm, ShapeClass::Cubic, 4.0, 3, 50 * mm, 63 * mm}};
  const std::vector<double> p = sampled_curve(st, {22.4 * mm, 31.5 * mm, 40 * mm, 50 * mm, 63 * mm});
  const double want[5] = {0, 30, 30, 60, 100};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(p[i], want[i], 1e-12) << i;
  EXPECT_NEAR(mass_share_between(st, 31.5 * mm, 50 * mm), 30.0, 1e-12);
  EXPECT_TRUE(std::isnan(sampled_curve({}, {40 * mm})[0]));
  EXPECT_TRUE(std::isnan(mass_share_between({}, 31.5 * mm, 50 * mm)));
}

TEST(Gradation, TinyBedAndBadMassModelDoNotHang) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  // A bed lighter than half the smallest stone (22.4 mm cubic: 14.9 g): zero stones, ok.
  const GradationSample tiny = sample_gradation(c, 0.005, simple_mass);
  ASSERT_TRUE(tiny.ok) << tiny.error;
  EXPECT_TRUE(tiny.stones.empty());
  EXPECT_EQ(tiny.report.mass_sampled, 0.0);
  EXPECT_TRUE(std::isnan(tiny.report.rows[2].sampled));
  EXPECT_TRUE(std::isnan(tiny.report.max_abs_deviation));
  const std::string md = format_gradation_report(tiny.report);
  EXPECT_NE(md.find("no stones"), std::string::npos) << md;
  EXPECT_NE(md.find("n/a"), std::string::npos) << md;
  // Zero mass: no draw at all.
  const GradationSample zero = sample_gradation(c, 0.0, simple_mass);
  ASSERT_TRUE(zero.ok);
  EXPECT_TRUE(zero.stones.empty());
  EXPECT_EQ(zero.report.draws, 0u);
  // A bed of about one top-size stone: at most a few stones, mass within half a stone.
  const double one = kDensity * 0.5 * std::pow(56 * mm, 3);
  const GradationSample few = sample_gradation(c, one, simple_mass);
  ASSERT_TRUE(few.ok);
  EXPECT_LE(few.stones.size(), 6u);
  EXPECT_NEAR(few.report.mass_sampled, one, 0.5 * kHeaviestStone);
  // Invalid masses and a mass model that would need absurdly many stones: errors, not hangs.
  EXPECT_FALSE(sample_gradation(c, -1.0, simple_mass).ok);
  EXPECT_FALSE(sample_gradation(c, std::nan(""), simple_mass).ok);
  const GradationSample zero_mass = sample_gradation(c, 10.0, [](double, ShapeClass, std::uint64_t) { return 0.0; });
  EXPECT_FALSE(zero_mass.ok);
  EXPECT_NE(zero_mass.error.find("mass_of"), std::string::npos) << zero_mass.error;
  const GradationSample dust = sample_gradation(c, 1e9, simple_mass);
  EXPECT_FALSE(dust.ok);
  EXPECT_NE(dust.error.find("too small"), std::string::npos) << dust.error;
  EXPECT_FALSE(sample_gradation(c, 10.0, StoneMassFn{}).ok);
}

TEST(Gradation, MarkdownReport) {
  const SieveCurve c = SieveCurve::tbt2140_special_mid_band();
  const GradationSample g = sample_gradation(c, kBoxBedMass, simple_mass, ClassMix{}, 9);
  ASSERT_TRUE(g.ok);
  const std::string md = format_gradation_report(g.report);
  EXPECT_NE(md.find("| sieve [mm] | target [%] | target after truncation [%] | sampled [%]"), std::string::npos);
  EXPECT_NE(md.find("| 40 | 47.50 | 46.70 |"), std::string::npos) << md;
  EXPECT_NE(md.find("smallest size 22.4 mm"), std::string::npos) << md;
  EXPECT_NE(md.find("31.5-50 mm share: target 71.5 % (72.6 % after truncation)"), std::string::npos) << md;
  EXPECT_NE(md.find("| cubic |"), std::string::npos) << md;
  EXPECT_NE(md.find("seed 9"), std::string::npos) << md;
}
