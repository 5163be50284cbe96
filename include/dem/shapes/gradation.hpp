#pragma once
/*
 * Gradation sampler: turns a sieve curve (cumulative % passing by mass, square-mesh sieves) and a
 * bed mass into a list of stones (sieve size, shape class, mass), and reports the sampled curve
 * against the target (physics spec §7, A25-A27). Pure functions: no MPI, no PETSc, no global state;
 * the output depends only on the arguments (same seed => the same list, bit for bit).
 *
 * Size of a stone: its sieve size s, defined as the intermediate dimension I of the oriented
 * bounding box of the stone (L >= I >= S), which is what a square-mesh sieve tests approximately
 * (A26). A stone "passes" the sieve of aperture a if s <= a. The caller's mass model
 * mass_of(s, class, index) must use the same definition (e.g. a template scaled so that its OBB
 * intermediate dimension is s).
 *
 * Method (spec §7): every sieve fraction is FILLED TO ITS MASS QUOTA, from the finest to the
 * coarsest. Inside a fraction (lo, hi] the sizes are drawn log-uniformly,
 * s = lo (hi/lo)^v, v uniform in (0, 1]. Drawing the fraction first by mass share and then one stone
 * in it gives the wrong curve: a stone of a coarse fraction weighs more than one of a fine fraction,
 * so the mass shifts coarse (22.7 % instead of 47.5 % passing 40 mm for the mid-band curve).
 *
 * Finishing a fraction: with M the mass already in the fraction, Q its quota and m the mass of the
 * next drawn stone, the stone is kept while M + m <= Q. The first stone that would overshoot is kept
 * if the overshoot is not larger than the undershoot without it (M + m - Q <= Q - M), otherwise it is
 * discarded (its draw is consumed); either way the fraction is then finished. The residual Q - M
 * (positive or negative, |Q - M| <= m/2) is CARRIED into the quota of the next coarser fraction, so
 * the sampled cumulative mass at every sieve is within half a stone of its target and the error does
 * not accumulate along the curve: |sampled - target| <= 100 m_max / M_sampled percentage points at
 * every sieve, m_max = the heaviest stone that can be drawn. A fraction whose target quota is 0
 * stays empty (the residual passes through it). A fraction whose quota including the carry is <= 0
 * gets no stone.
 *
 * Truncation at the smallest size s_min (option, default 22.4 mm): the mass finer than s_min,
 * P(s_min) % of the curve, is NOT sampled, because the 0-3 % below 22.4 mm of the special grade
 * would set the time step (a 16 mm stone of 5.7 g halves it, spec §7). The remaining fractions keep
 * their relative shares and are renormalised to the whole bed mass:
 *     P'(s) = 100 (P(s) - P(s_min)) / (100 - P(s_min))   for s >= s_min,   P'(s) = 0 below,
 * i.e. every fraction's quota is multiplied by 100 / (100 - P(s_min)) (x 1.0152 for the mid-band:
 * 13 % -> 11.68 %, 47.5 % -> 46.70 %, 84.5 % -> 84.26 %). If s_min lies inside a fraction, P(s_min)
 * is interpolated linearly in log(size) and the fraction becomes (s_min, hi]. s_min must lie in
 * [first sieve, last sieve) and P(s_min) < 100 %. The report shows per sieve the curve's own target
 * P, the truncated target P' (the one the sampler aims at, and the one tests compare with), the
 * sampled % passing and the deviation sampled - P'; its header line states s_min, the unsampled
 * P(s_min) and the factor 100 / (100 - P(s_min)).
 *
 * Shape classes (spec §7: 80 % cubic, 10 % long, 10 % flat; the standard's flakiness and needle
 * indices are mass ratios, so the mix is realised BY MASS). Inside each fraction the class of the
 * next stone is the class with the largest mass deficit mix_c M_f - M_{c,f} (M_f the fraction mass
 * so far, M_{c,f} the mass of class c in it; classes with mix_c = 0 never occur); ties (the first
 * stone of each fraction, equal deficits) are broken by the counter-based generator with weights
 * mix_c. So the class shares by mass are within one stone of the mix in every fraction (and the
 * shape is independent of the size fraction); the shares by count follow from the mass model (flat
 * stones are lighter for the same sieve size, hence more numerous than 10 % by count). The class is
 * chosen before the size of the stone is drawn, and the size does not depend on the class.
 *
 * Random numbers: splitmix64 of (seed, stream, draw index), counter-based, so draw k of a run is a
 * pure function of (seed, k). The draw index counts every drawn stone, kept or discarded, over the
 * whole bed; it is passed to mass_of and stored in Stone::draw, so a caller that picks a template
 * from (seed, draw) can rebuild the same stone later.
 *
 * Small beds: a bed mass smaller than half of every stone that could be drawn yields ZERO stones
 * (ok = true, empty list, the sampled curve is NaN and the report says "no stones"); it never hangs.
 * Generally the list is empty or has a few stones whenever the bed mass is comparable to one stone.
 */
#include "dem/core/counter_random.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dem::shapes {

/// Shape classes of spec §7 (TB/T 2140 / BS 812 style, A27): long (needle) if L > 1.8 d_m,
/// flat (flaky) if S < 0.6 d_m, cubic otherwise; d_m = mean of the sieve sizes bounding the fraction.
/// The values equal those of StoneClass (mesh.hpp), so static_cast converts between the two; this
/// header stays free of the mesh code.
enum class ShapeClass : int { Cubic = 0, Long = 1, Flat = 2 };
inline constexpr int kShapeClassCount = 3;
const char* shape_class_name(ShapeClass c);

/// Default smallest sampled size [m] (spec §7).
inline constexpr double kDefaultSmallestSize = 22.4e-3;
/// The band whose share spec §7 checks (>= 50 %; the special-grade mid-band gives 71.5 %).
inline constexpr double kMainBandLower = 31.5e-3, kMainBandUpper = 50.0e-3;
inline constexpr double kMainBandMinimumShare = 50.0;

/// A sieve curve: sieve apertures [m], strictly ascending, and cumulative % passing by mass,
/// non-decreasing, the last = 100 %. Build it with one of the functions below, which validate.
struct SieveCurve {
  std::string name;             ///< for reports
  std::vector<double> size;     ///< [m]
  std::vector<double> passing;  ///< [%]
  /// TB/T 2140-2008 special grade, mid-band of the limits (spec §7, A25):
  /// 22.4/31.5/40/50/63 mm with 1.5/13/47.5/84.5/100 %.
  static SieveCurve tbt2140_special_mid_band();
};

/// Validates and builds a curve from sizes [m] and % passing. At least two sieves; sizes finite,
/// > 0 and strictly ascending; passing finite, in [0, 100] and non-decreasing; the last exactly
/// 100 (within 1e-9). On failure returns false and `error` names the offending entry, e.g.
/// "sieve 3 (31.5 mm): size not greater than the previous sieve (40 mm)"; `out` is untouched.
bool make_sieve_curve(const std::vector<double>& size_m, const std::vector<double>& passing_percent,
                      SieveCurve& out, std::string& error, const std::string& name = "user curve");

/// Reads a curve from a text file: one "size_mm percent" pair per line, blank lines and everything
/// after '#' ignored, sizes in MILLIMETRES. Errors name the file and line ("path:7: ..."), including
/// the validation errors of make_sieve_curve. The curve is named after the file.
bool read_sieve_curve(const std::string& path, SieveCurve& out, std::string& error);
/// The same from text in memory; `source` names it in errors (the file reader calls this).
bool parse_sieve_curve(const std::string& text, const std::string& source, SieveCurve& out, std::string& error);

/// % passing of the curve at `size` [m], linear in log(size) between sieves, 100 above the last
/// sieve, NaN below the first (the curve says nothing about sizes finer than its first sieve).
double passing_at(const SieveCurve& curve, double size);

/// The truncated target P'(s) of every sieve of the curve (see the header comment), or an empty
/// vector if `smallest` is outside [first sieve, last sieve) or P(smallest) = 100.
std::vector<double> truncated_passing(const SieveCurve& curve, double smallest);

/// Target class shares by mass; normalised by their sum (which must be > 0, each >= 0).
struct ClassMix {
  double cubic = 0.8, elongated = 0.1, flat = 0.1;
  double of(ShapeClass c) const { return c == ShapeClass::Cubic ? cubic : c == ShapeClass::Long ? elongated : flat; }
};

/// mass_of(size [m], class, draw index) -> mass [kg] of a stone of that sieve size and class; must be
/// finite and > 0.
using StoneMassFn = std::function<double(double size, ShapeClass shape, std::uint64_t index)>;

struct Stone {
  double size;          ///< sieve size = OBB intermediate dimension [m]
  ShapeClass shape;
  double mass;          ///< [kg], as returned by mass_of
  std::uint64_t draw;   ///< the draw index passed to mass_of
  double fraction_lo;   ///< the fraction (lo, hi] it was drawn in [m]; d_m = (lo + hi) / 2
  double fraction_hi;
};

struct SieveRow {
  double size;              ///< [m]
  double target;            ///< the curve's P [%]
  double target_truncated;  ///< P' after the truncation at the smallest size [%]
  double sampled;           ///< sampled % passing by mass (NaN without stones)
};

struct GradationReport {
  std::string curve_name;
  double smallest = 0;           ///< [m]
  double unsampled_percent = 0;  ///< P(smallest): the part of the curve below it, not sampled [%]
  double renormalisation = 1;    ///< 100 / (100 - P(smallest))
  std::vector<SieveRow> rows;
  double main_band_target = 0;            ///< P(50) - P(31.5) on the curve [%] (NaN if outside it)
  double main_band_target_truncated = 0;  ///< the same on P'
  double main_band_sampled = 0;           ///< sampled mass share 31.5 < s <= 50 mm [%]
  std::array<std::size_t, kShapeClassCount> count{};
  std::array<double, kShapeClassCount> mass{};  ///< [kg]
  std::array<double, kShapeClassCount> mix{};   ///< normalised target shares by mass
  std::size_t stones = 0;
  std::uint64_t draws = 0;         ///< stones drawn, kept or discarded
  double mass_requested = 0;       ///< [kg]
  double mass_sampled = 0;         ///< [kg]
  double max_abs_deviation = 0;    ///< max over sieves |sampled - target_truncated| [pp] (NaN without stones)
  std::uint64_t seed = 0;
};

struct GradationSample {
  bool ok = false;
  std::string error;  ///< why not ok: bad smallest size, mix, mass or mass_of
  std::vector<Stone> stones;
  GradationReport report;
};

/// Samples stones for a bed of `total_mass` [kg] (see the header comment for the method and its
/// conventions). Fails (ok = false) if smallest is outside [first sieve, last sieve), P(smallest) =
/// 100, the mix is invalid, total_mass is negative or not finite, mass_of returns a mass that is not
/// finite and > 0, or more than 1e7 stones would be drawn (checked from the first stone of each
/// fraction, before the list grows).
GradationSample sample_gradation(const SieveCurve& curve, double total_mass, const StoneMassFn& mass_of,
                                 const ClassMix& mix = ClassMix{}, std::uint64_t seed = 1,
                                 double smallest = kDefaultSmallestSize);

/// % passing by mass of the stones at each sieve [m] (s <= sieve passes); NaN if the total mass is 0.
std::vector<double> sampled_curve(const std::vector<Stone>& stones, const std::vector<double>& sieves);

/// Mass share [%] of the stones with lower < size <= upper; NaN if the total mass is 0.
double mass_share_between(const std::vector<Stone>& stones, double lower, double upper);

/// The report as Markdown: a header line (curve, smallest size, truncation, seed), the sieve table
/// (target, truncated target, sampled, deviation), the 31.5-50 mm share, the class table and totals.
std::string format_gradation_report(const GradationReport& report);


}  // namespace dem::shapes
