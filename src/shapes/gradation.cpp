#include "dem/shapes/gradation.hpp"
#include "dem/shapes/text_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace dem::shapes {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kStreamSize = 1, kStreamClassTie = 2;
constexpr std::uint64_t kMaxDraws = 10000000;  // guard against a mass model that returns tiny masses


double mm(double metres) { return metres * 1e3; }

/// Checks sizes and passing; on failure returns the 0-based index of the offending entry (or -1 for
/// an error of the whole list) in `entry` and the reason in `reason`.
bool validate_curve(const std::vector<double>& size, const std::vector<double>& passing, int& entry,
                    std::string& reason) {
  entry = -1;
  if (size.size() != passing.size()) {
    reason = format("%zu sizes but %zu passing values", size.size(), passing.size());
    return false;
  }
  if (size.size() < 2) {
    reason = format("%zu sieve(s): need at least two sieves (one fraction)", size.size());
    return false;
  }
  for (std::size_t i = 0; i < size.size(); ++i) {
    entry = (int)i;
    const std::string who = format("sieve %zu (%g mm)", i + 1, mm(size[i]));
    if (!std::isfinite(size[i]) || !(size[i] > 0.0)) {
      reason = who + ": size must be finite and > 0";
      return false;
    }
    if (i > 0 && !(size[i] > size[i - 1])) {
      reason = who + format(": size not greater than the previous sieve (%g mm); sizes must be ascending",
                            mm(size[i - 1]));
      return false;
    }
    if (!std::isfinite(passing[i]) || passing[i] < 0.0 || passing[i] > 100.0) {
      reason = who + format(": passing %g %% is outside [0, 100]", passing[i]);
      return false;
    }
    if (i > 0 && passing[i] < passing[i - 1]) {
      reason = who + format(": passing %g %% is less than %g %% at the previous sieve; cumulative passing "
                            "must not decrease", passing[i], passing[i - 1]);
      return false;
    }
  }
  entry = (int)size.size() - 1;
  if (std::abs(passing.back() - 100.0) > 1e-9) {
    reason = format("sieve %zu (%g mm): the last sieve must pass 100 %%, got %g %%", size.size(),
                    mm(size.back()), passing.back());
    return false;
  }
  entry = -1;
  return true;
}

/// Class with the largest mass deficit in the current fraction; ties by the generator, weighted by mix.
ShapeClass choose_class(const std::array<double, kShapeClassCount>& mix,
                        const std::array<double, kShapeClassCount>& class_mass, double fraction_mass,
                        std::uint64_t seed, std::uint64_t draw) {
  double best = -std::numeric_limits<double>::infinity();
  std::array<double, kShapeClassCount> deficit{};
  for (int c = 0; c < kShapeClassCount; ++c) {
    deficit[c] = mix[c] * fraction_mass - class_mass[c];
    if (mix[c] > 0.0) best = std::max(best, deficit[c]);
  }
  const double tol = 1e-12 * fraction_mass;
  double tied_weight = 0.0;
  int last_tied = 0;
  for (int c = 0; c < kShapeClassCount; ++c)
    if (mix[c] > 0.0 && deficit[c] >= best - tol) {
      tied_weight += mix[c];
      last_tied = c;
    }
  double pick = counter_uniform(seed, kStreamClassTie, draw) * tied_weight;
  for (int c = 0; c < kShapeClassCount; ++c) {
    if (!(mix[c] > 0.0 && deficit[c] >= best - tol)) continue;
    if (pick < mix[c]) return (ShapeClass)c;
    pick -= mix[c];
  }
  return (ShapeClass)last_tied;  // rounding
}

std::string percent_or_dash(double v, const char* fmt = "%.2f") {
  return std::isfinite(v) ? format(fmt, v) : std::string("n/a");
}

}  // namespace

const char* shape_class_name(ShapeClass c) {
  switch (c) {
    case ShapeClass::Cubic: return "cubic";
    case ShapeClass::Long: return "long";
    case ShapeClass::Flat: return "flat";
  }
  return "?";
}

SieveCurve SieveCurve::tbt2140_special_mid_band() {
  SieveCurve c;
  c.name = "TB/T 2140-2008 special grade, mid-band";
  c.size = {22.4e-3, 31.5e-3, 40.0e-3, 50.0e-3, 63.0e-3};
  c.passing = {1.5, 13.0, 47.5, 84.5, 100.0};
  return c;
}

bool make_sieve_curve(const std::vector<double>& size_m, const std::vector<double>& passing_percent,
                      SieveCurve& out, std::string& error, const std::string& name) {
  int entry;
  std::string reason;
  if (!validate_curve(size_m, passing_percent, entry, reason)) {
    error = name + ": " + reason;
    return false;
  }
  out.name = name;
  out.size = size_m;
  out.passing = passing_percent;
  out.passing.back() = 100.0;
  return true;
}

bool parse_sieve_curve(const std::string& text, const std::string& source, SieveCurve& out, std::string& error) {
  std::vector<double> size, passing;
  std::vector<int> line_of;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string a, b, extra;
    if (!(fields >> a)) continue;  // blank or comment
    fields >> b >> extra;
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double s = std::strtod(a.c_str(), &end_a);
    const double p = b.empty() ? 0.0 : std::strtod(b.c_str(), &end_b);
    if (b.empty() || !extra.empty() || *end_a != '\0' || *end_b != '\0') {
      std::string shown = line;
      shown.erase(0, shown.find_first_not_of(" \t"));
      shown.erase(shown.find_last_not_of(" \t\r") + 1);
      error = format("%s:%d: expected \"size_mm percent\", got \"%s\"", source.c_str(), lineno, shown.c_str());
      return false;
    }
    size.push_back(s * 1e-3);
    passing.push_back(p);
    line_of.push_back(lineno);
  }
  int entry;
  std::string reason;
  if (!validate_curve(size, passing, entry, reason)) {
    if (entry >= 0) error = format("%s:%d: ", source.c_str(), line_of[entry]) + reason;
    else error = source + ": " + reason;
    return false;
  }
  out.name = source;
  out.size = size;
  out.passing = passing;
  out.passing.back() = 100.0;
  return true;
}

bool read_sieve_curve(const std::string& path, SieveCurve& out, std::string& error) {
  std::ifstream f(path);
  if (!f) {
    error = path + ": cannot open the sieve-curve file";
    return false;
  }
  std::ostringstream text;
  text << f.rdbuf();
  return parse_sieve_curve(text.str(), path, out, error);
}

double passing_at(const SieveCurve& curve, double size) {
  const auto& s = curve.size;
  const auto& p = curve.passing;
  if (s.empty() || !(size >= s.front())) return kNaN;
  if (size >= s.back()) return 100.0;
  const std::size_t k = std::upper_bound(s.begin(), s.end(), size) - s.begin();  // s[k-1] <= size < s[k]
  const double t = std::log(size / s[k - 1]) / std::log(s[k] / s[k - 1]);
  return p[k - 1] + t * (p[k] - p[k - 1]);
}

std::vector<double> truncated_passing(const SieveCurve& curve, double smallest) {
  if (curve.size.size() < 2 || !(smallest >= curve.size.front() && smallest < curve.size.back())) return {};
  const double below = passing_at(curve, smallest);
  if (!(below < 100.0)) return {};
  const double factor = 100.0 / (100.0 - below);
  std::vector<double> out(curve.size.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = curve.size[i] <= smallest ? 0.0 : std::max(0.0, (curve.passing[i] - below) * factor);
  out.back() = 100.0;
  return out;
}

std::vector<double> sampled_curve(const std::vector<Stone>& stones, const std::vector<double>& sieves) {
  double total = 0.0;
  for (const Stone& st : stones) total += st.mass;
  std::vector<double> out(sieves.size(), kNaN);
  if (!(total > 0.0)) return out;
  for (std::size_t i = 0; i < sieves.size(); ++i) {
    double passing = 0.0;
    for (const Stone& st : stones)
      if (st.size <= sieves[i]) passing += st.mass;
    out[i] = 100.0 * passing / total;
  }
  return out;
}

double mass_share_between(const std::vector<Stone>& stones, double lower, double upper) {
  double total = 0.0, inside = 0.0;
  for (const Stone& st : stones) {
    total += st.mass;
    if (st.size > lower && st.size <= upper) inside += st.mass;
  }
  return total > 0.0 ? 100.0 * inside / total : kNaN;
}

GradationSample sample_gradation(const SieveCurve& curve, double total_mass, const StoneMassFn& mass_of,
                                 const ClassMix& mix, std::uint64_t seed, double smallest) {
  GradationSample out;
  auto fail = [&out](const std::string& why) {
    out.ok = false;
    out.error = why;
    out.stones.clear();
    return out;
  };
  {
    int entry;
    std::string reason;
    if (!validate_curve(curve.size, curve.passing, entry, reason)) return fail(curve.name + ": " + reason);
  }
  if (!mass_of) return fail("no stone mass function given");
  if (!std::isfinite(total_mass) || total_mass < 0.0)
    return fail(format("bed mass %g kg must be finite and >= 0", total_mass));
  std::array<double, kShapeClassCount> mixn{mix.cubic, mix.elongated, mix.flat};
  double mix_sum = 0.0;
  for (double& m : mixn) {
    if (!std::isfinite(m) || m < 0.0)
      return fail(format("class mix %g/%g/%g: each share must be finite and >= 0", mix.cubic, mix.elongated,
                         mix.flat));
    mix_sum += m;
  }
  if (!(mix_sum > 0.0)) return fail("class mix: the shares sum to 0");
  for (double& m : mixn) m /= mix_sum;
  if (!(smallest >= curve.size.front() && smallest < curve.size.back()))
    return fail(format("%s: smallest size %g mm must lie in [%g mm, %g mm) (first sieve .. last sieve)",
                       curve.name.c_str(), mm(smallest), mm(curve.size.front()), mm(curve.size.back())));
  const double below = passing_at(curve, smallest);
  if (!(below < 100.0))
    return fail(format("%s: the curve passes 100 %% at the smallest size %g mm; nothing to sample",
                       curve.name.c_str(), mm(smallest)));
  const std::vector<double> target_truncated = truncated_passing(curve, smallest);
  const double factor = 100.0 / (100.0 - below);
  auto truncated_at = [&](double s) {
    if (s <= smallest) return 0.0;
    const double p = passing_at(curve, s);
    return std::isfinite(p) ? std::max(0.0, (p - below) * factor) : kNaN;
  };

  // Fill the fractions from fine to coarse, carrying each residual into the next quota.
  double carry = 0.0;
  std::uint64_t draw = 0;
  for (std::size_t k = 1; k < curve.size.size(); ++k) {
    const double hi = curve.size[k];
    if (hi <= smallest) continue;
    const double lo = std::max(curve.size[k - 1], smallest);
    const double lo_passing = curve.size[k - 1] >= smallest ? target_truncated[k - 1] : 0.0;
    const double quota = total_mass * (target_truncated[k] - lo_passing) / 100.0;
    if (!(quota > 0.0)) continue;  // an empty fraction stays empty; the carry passes through
    const double Q = quota + carry;
    const double log_ratio = std::log(hi / lo);
    double M = 0.0;
    std::array<double, kShapeClassCount> class_mass{};
    while (Q - M > 0.0) {
      if (draw >= kMaxDraws)
        return fail(format("more than %llu stones drawn: the mass model gives too small masses for a %g kg bed",
                           (unsigned long long)kMaxDraws, total_mass));
      const ShapeClass shape = choose_class(mixn, class_mass, M, seed, draw);
      const double v = 1.0 - counter_uniform(seed, kStreamSize, draw);  // (0, 1]
      double s = lo * std::exp(v * log_ratio);
      if (s <= lo) s = std::nextafter(lo, hi);
      if (s > hi) s = hi;
      const std::uint64_t index = draw++;
      const double m = mass_of(s, shape, index);
      if (!std::isfinite(m) || !(m > 0.0))
        return fail(format("mass_of(%g mm, %s, %llu) returned %g kg; masses must be finite and > 0", mm(s),
                           shape_class_name(shape), (unsigned long long)index, m));
      if (M == 0.0 && Q / m > (double)kMaxDraws)  // fail at once rather than after filling memory
        return fail(format("about %.3g stones of %g kg would fill a quota of %g kg: the mass model gives too small "
                           "masses (limit %llu stones)", Q / m, m, Q, (unsigned long long)kMaxDraws));
      const bool fits = M + m <= Q;
      const bool keep = fits || (M + m - Q <= Q - M);
      if (keep) {
        out.stones.push_back(Stone{s, shape, m, index, lo, hi});
        M += m;
        class_mass[(int)shape] += m;
      }
      if (!fits) break;
    }
    carry = Q - M;
  }

  // Report.
  GradationReport& r = out.report;
  r.curve_name = curve.name;
  r.smallest = smallest;
  r.unsampled_percent = below;
  r.renormalisation = factor;
  r.seed = seed;
  r.mix = mixn;
  r.draws = draw;
  r.stones = out.stones.size();
  r.mass_requested = total_mass;
  const std::vector<double> sampled = sampled_curve(out.stones, curve.size);
  r.max_abs_deviation = out.stones.empty() ? kNaN : 0.0;
  for (std::size_t i = 0; i < curve.size.size(); ++i) {
    r.rows.push_back(SieveRow{curve.size[i], curve.passing[i], target_truncated[i], sampled[i]});
    if (!out.stones.empty())
      r.max_abs_deviation = std::max(r.max_abs_deviation, std::abs(sampled[i] - target_truncated[i]));
  }
  r.main_band_target = passing_at(curve, kMainBandUpper) - passing_at(curve, kMainBandLower);
  r.main_band_target_truncated = truncated_at(kMainBandUpper) - truncated_at(kMainBandLower);
  r.main_band_sampled = mass_share_between(out.stones, kMainBandLower, kMainBandUpper);
  for (const Stone& st : out.stones) {
    r.count[(int)st.shape] += 1;
    r.mass[(int)st.shape] += st.mass;
    r.mass_sampled += st.mass;
  }
  out.ok = true;
  return out;
}

std::string format_gradation_report(const GradationReport& r) {
  std::string s;
  s += format("Gradation: %s; seed %llu; smallest size %g mm: the %.2f %% of the curve below it is not "
              "sampled and the fractions above are renormalised by 100/(100 - %.2f) = %.4f.\n\n",
              r.curve_name.c_str(), (unsigned long long)r.seed, mm(r.smallest), r.unsampled_percent,
              r.unsampled_percent, r.renormalisation);
  s += "| sieve [mm] | target [%] | target after truncation [%] | sampled [%] | sampled - truncated [pp] |\n";
  s += "|---:|---:|---:|---:|---:|\n";
  for (const SieveRow& row : r.rows)
    s += format("| %g | %.2f | %.2f | %s | %s |\n", mm(row.size), row.target, row.target_truncated,
                percent_or_dash(row.sampled).c_str(),
                percent_or_dash(row.sampled - row.target_truncated, "%+.2f").c_str());
  s += format("\n31.5-50 mm share: target %s (%s after truncation), sampled %s (spec §7: >= %.0f %%).\n\n",
              percent_or_dash(r.main_band_target, "%.1f %%").c_str(),
              percent_or_dash(r.main_band_target_truncated, "%.1f %%").c_str(),
              percent_or_dash(r.main_band_sampled, "%.1f %%").c_str(), kMainBandMinimumShare);
  s += "| class | stones | mass [kg] | share by mass [%] | target by mass [%] |\n";
  s += "|---|---:|---:|---:|---:|\n";
  for (int c = 0; c < kShapeClassCount; ++c)
    s += format("| %s | %zu | %.3f | %s | %.1f |\n", shape_class_name((ShapeClass)c), r.count[c], r.mass[c],
                percent_or_dash(r.mass_sampled > 0 ? 100.0 * r.mass[c] / r.mass_sampled : kNaN, "%.1f").c_str(),
                100.0 * r.mix[c]);
  if (r.stones == 0 && r.draws == 0)
    s += format("\nTotal: no stones: the bed mass is %.4g kg.\n", r.mass_requested);
  else if (r.stones == 0)
    s += format("\nTotal: no stones: each of the %llu stones drawn would have overshot its quota by more than it "
                "undershoots (bed mass %.4g kg).\n",
                (unsigned long long)r.draws, r.mass_requested);
  else
    s += format("\nTotal: %zu stones (%llu drawn), %.3f kg sampled of %.3f kg requested; worst sieve deviation "
                "%.3f pp.\n",
                r.stones, (unsigned long long)r.draws, r.mass_sampled, r.mass_requested, r.max_abs_deviation);
  return s;
}

}  // namespace dem::shapes
