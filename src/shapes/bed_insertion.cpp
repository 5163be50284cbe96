// Random non-overlapping insertion of ballast stones and the stone file (see bed_insertion.hpp).
#include "dem/shapes/bed_insertion.hpp"
#include "dem/shapes/text_format.hpp"

#include "dem/shapes/stone_generator.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>
#include <sstream>
#include <unistd.h>

namespace dem::shapes {

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kMagic = "ballastdem-stones";
constexpr int kVersion = 1;
// counter_uniform streams 1 and 2 belong to the sampler; this one picks random templates.
constexpr std::uint64_t kStreamTemplate = 0x7e3;
// The overlap grid's head array costs 4 bytes a cell; this bounds it at 16 MB for tall columns.
constexpr double kMaxCells = 4e6;


std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// One placement stream per stone, from (seed, draw): a stone's attempts do not shift the draws of
// the next one.
std::uint64_t stone_stream(std::uint64_t seed, std::uint64_t draw) {
  return mix64(mix64(seed ^ 0x6265642d696e73ull) + 0x9E3779B97F4A7C15ull * (draw + 1));
}

// Marsaglia (1972): uniform on S^3 without trigonometric functions.
std::array<double, 4> random_quaternion(SplitMix64& g) {
  double x1, y1, s1, x2, y2, s2;
  do {
    x1 = 2.0 * g.uniform() - 1.0;
    y1 = 2.0 * g.uniform() - 1.0;
    s1 = x1 * x1 + y1 * y1;
  } while (s1 >= 1.0);
  do {
    x2 = 2.0 * g.uniform() - 1.0;
    y2 = 2.0 * g.uniform() - 1.0;
    s2 = x2 * x2 + y2 * y2;
  } while (s2 >= 1.0 || s2 == 0.0);
  const double t = std::sqrt((1.0 - s1) / s2);
  std::array<double, 4> q{{x1, y1, x2 * t, y2 * t}};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c : q) c /= n;
  return q;
}

// Scalar sums in a fixed order, so the insertion and placed_pebbles give the same bits.
Vec3 rotate(const Eigen::Matrix3d& R, const Vec3& c) {
  return Vec3(R(0, 0) * c[0] + R(0, 1) * c[1] + R(0, 2) * c[2], R(1, 0) * c[0] + R(1, 1) * c[1] + R(1, 2) * c[2],
              R(2, 0) * c[0] + R(2, 1) * c[1] + R(2, 2) * c[2]);
}

// Same expression as scaled_to_sieve_size, so mass and solid volume agree bit for bit.
double scaled_volume(const StoneTemplate& t, double sieve_size) {
  const double f = sieve_size / t.I;
  return t.volume * (f * f * f);
}

// Uniform grid over the column. A placed pebble is listed in every cell its sphere of radius r + gap
// touches, so a query scans only the cells of its own box and never a neighbour ring sized for the
// largest pebble (pebble radii span a factor of ~10 between a 63 mm and a 22.4 mm stone).
class PebbleGrid {
 public:
  PebbleGrid(const Vec3& lo, const Vec3& hi, double h, double gap) : lo_(lo), inv_h_(1.0 / h), gap_(gap) {
    for (int k = 0; k < 3; ++k) n_[k] = std::max(1, (int)std::ceil((hi[k] - lo[k]) * inv_h_));
    head_.assign((std::size_t)n_[0] * n_[1] * n_[2], -1);
  }

  bool overlaps(const Vec3& p, double r) const {
    int a[3], b[3];
    range(p, r, a, b);
    for (int k = a[2]; k <= b[2]; ++k)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int i = a[0]; i <= b[0]; ++i)
          for (int e = head_[index(i, j, k)]; e >= 0; e = next_[e]) {
            const Pebble& q = pebble_[entry_[e]];
            const double dx = p[0] - q.x, dy = p[1] - q.y, dz = p[2] - q.z, lim = r + q.r + gap_;
            if (dx * dx + dy * dy + dz * dz < lim * lim) return true;
          }
    return false;
  }

  void insert(const Vec3& p, double r) {
    const int id = (int)pebble_.size();
    pebble_.push_back(Pebble{p[0], p[1], p[2], r});
    int a[3], b[3];
    range(p, r + gap_, a, b);
    for (int k = a[2]; k <= b[2]; ++k)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int i = a[0]; i <= b[0]; ++i) {
          const std::size_t c = index(i, j, k);
          entry_.push_back(id);
          next_.push_back(head_[c]);
          head_[c] = (int)entry_.size() - 1;
        }
  }

  std::size_t pebbles() const { return pebble_.size(); }

 private:
  struct Pebble {
    double x, y, z, r;
  };
  void range(const Vec3& p, double r, int* a, int* b) const {
    for (int k = 0; k < 3; ++k) {
      a[k] = std::clamp((int)std::floor((p[k] - r - lo_[k]) * inv_h_), 0, n_[k] - 1);
      b[k] = std::clamp((int)std::floor((p[k] + r - lo_[k]) * inv_h_), 0, n_[k] - 1);
    }
  }
  std::size_t index(int i, int j, int k) const { return ((std::size_t)k * n_[1] + j) * n_[0] + i; }

  Vec3 lo_;
  double inv_h_, gap_;
  int n_[3];
  std::vector<int> head_, next_, entry_;
  std::vector<Pebble> pebble_;
};

// The report of `stones` on the sieves of `base` (which holds the target and the sampler's header).
GradationReport report_of(const GradationReport& base, const std::vector<Stone>& stones) {
  GradationReport r = base;
  std::vector<double> sieves;
  for (const SieveRow& row : r.rows) sieves.push_back(row.size);
  const std::vector<double> sampled = sampled_curve(stones, sieves);
  r.max_abs_deviation = stones.empty() ? kNaN : 0.0;
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    r.rows[i].sampled = sampled[i];
    if (!stones.empty()) r.max_abs_deviation = std::max(r.max_abs_deviation, std::abs(sampled[i] - r.rows[i].target_truncated));
  }
  r.main_band_sampled = mass_share_between(stones, kMainBandLower, kMainBandUpper);
  r.count = {};
  r.mass = {};
  r.mass_sampled = 0.0;
  for (const Stone& st : stones) {
    r.count[(int)st.shape] += 1;
    r.mass[(int)st.shape] += st.mass;
    r.mass_sampled += st.mass;
  }
  r.stones = stones.size();
  return r;
}

bool finite3(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream ls(line);
  return {std::istream_iterator<std::string>(ls), std::istream_iterator<std::string>()};
}

bool parse_double(const std::string& tok, double& x) {
  char* end = nullptr;
  x = std::strtod(tok.c_str(), &end);
  return !tok.empty() && end == tok.c_str() + tok.size() && std::isfinite(x);
}

bool parse_count(const std::string& tok, long long& x) {
  if (tok.empty() || tok[0] == '-' || tok[0] == '+') return false;
  char* end = nullptr;
  errno = 0;
  x = std::strtoll(tok.c_str(), &end, 10);
  return end == tok.c_str() + tok.size() && errno == 0;
}

}  // namespace

Eigen::Matrix3d rotation_of(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d R;
  R << 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
       2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
       2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y);
  return R;
}

std::vector<Sphere> placed_pebbles(const StoneTemplate& tmpl, const PlacedStone& stone) {
  const StoneTemplate s = scaled_to_sieve_size(tmpl, stone.sieve_size);
  const Eigen::Matrix3d R = rotation_of(stone.q);
  std::vector<Sphere> out;
  out.reserve(s.spheres.size());
  for (const Sphere& p : s.spheres) out.push_back(Sphere{stone.position + rotate(R, p.centre), p.radius});
  return out;
}

double bed_target_mass(const BedInsertionOptions& o) {
  if (std::isfinite(o.target_mass) && o.target_mass > 0.0) return o.target_mass;
  if (!(std::isfinite(o.bed_height) && o.bed_height > 0.0 && o.porosity_guess >= 0.0 && o.porosity_guess < 1.0))
    return kNaN;
  const double footprint = (o.hi[0] - o.lo[0]) * (o.hi[1] - o.lo[1]);
  const Vec3 top(o.hi[0], o.hi[1], o.lo[2] + o.bed_height);
  double kept_out = 0.0;
  for (const KeepOutBox& k : o.keep_out) kept_out += k.volume_in(o.lo, top);
  return o.density * (1.0 - o.porosity_guess) * std::max(0.0, footprint * o.bed_height - kept_out);
}

BedInsertionResult insert_bed(const std::vector<StoneTemplate>& templates, const SieveCurve& curve,
                              const BedInsertionOptions& o) {
  BedInsertionResult r;
  auto fail = [&r](const std::string& why) {
    r.ok = false;
    r.error = why;
    return r;
  };
  if (templates.empty()) return fail("no stone templates given");
  for (std::size_t i = 0; i < templates.size(); ++i) {
    const StoneTemplate& t = templates[i];
    if (t.spheres.empty() || !(t.volume > 0.0) || !(t.I > 0.0) || !std::isfinite(t.volume) || !std::isfinite(t.I))
      return fail(format("template %zu ('%s'): needs spheres, a volume > 0 and an intermediate dimension > 0", i,
                         t.name.c_str()));
  }
  if (!finite3(o.lo) || !finite3(o.hi) || !(o.hi[0] > o.lo[0] && o.hi[1] > o.lo[1] && o.hi[2] > o.lo[2]))
    return fail(format("box lo (%g, %g, %g) m, hi (%g, %g, %g) m: hi must exceed lo on every axis", o.lo[0], o.lo[1],
                       o.lo[2], o.hi[0], o.hi[1], o.hi[2]));
  const double fill = o.fill_height == 0.0 ? o.hi[2] - o.lo[2] : o.fill_height;
  if (!std::isfinite(fill) || !(fill > 0.0)) return fail(format("fill height %g m must be > 0 (0 = the box height)", fill));
  if (!std::isfinite(o.density) || !(o.density > 0.0)) return fail(format("density %g kg/m^3 must be > 0", o.density));
  if (!std::isfinite(o.gap) || o.gap < 0.0) return fail(format("gap %g m must be >= 0", o.gap));
  if (o.max_attempts_per_stone < 1)
    return fail(format("max attempts per stone %d must be >= 1", o.max_attempts_per_stone));
  if (o.target_mass < 0.0 || !std::isfinite(o.target_mass))
    return fail(format("target mass %g kg must be >= 0 (0 = from the bed height)", o.target_mass));
  const double target = bed_target_mass(o);
  if (!std::isfinite(target))
    return fail(format("no bed mass: give a target mass > 0, or a bed height > 0 (got %g m) with a porosity guess in "
                       "[0, 1) (got %g)", o.bed_height, o.porosity_guess));
  r.mass_target = target;
  r.column_lo = o.lo;
  r.column_hi = Vec3(o.hi[0], o.hi[1], o.lo[2] + fill);
  r.column_volume = (r.column_hi[0] - r.column_lo[0]) * (r.column_hi[1] - r.column_lo[1]) * fill;
  for (std::size_t i = 0; i < o.keep_out.size(); ++i) {
    const KeepOutBox& k = o.keep_out[i];
    if (!finite3(k.lo) || !finite3(k.hi) || !(k.hi[0] > k.lo[0] && k.hi[1] > k.lo[1] && k.hi[2] > k.lo[2]))
      return fail(format("keep-out box %zu lo (%g, %g, %g) m, hi (%g, %g, %g) m: hi must exceed lo on every axis", i + 1,
                         k.lo[0], k.lo[1], k.lo[2], k.hi[0], k.hi[1], k.hi[2]));
    r.column_volume -= k.volume_in(r.column_lo, r.column_hi);
  }
  for (std::size_t i = 0; i < o.keep_in.size(); ++i) {
    const HalfSpace& h = o.keep_in[i];
    if (!finite3(h.point) || !finite3(h.normal) || std::abs(h.normal.norm() - 1.0) > 1e-9)
      return fail(format("keep-in half-space %zu: needs a finite point and a unit normal (|n| = %g)", i + 1, h.normal.norm()));
  }
  if (!o.keep_in.empty()) {
    // Not a box any more: count the column on a grid of points (midpoints of 128^3 cells).
    constexpr int kSamples = 128;
    long long inside = 0;
    const Vec3 span = r.column_hi - r.column_lo;
    for (int i = 0; i < kSamples; ++i)
      for (int j = 0; j < kSamples; ++j)
        for (int k = 0; k < kSamples; ++k) {
          const Vec3 p = r.column_lo + Vec3((i + 0.5) / kSamples * span[0], (j + 0.5) / kSamples * span[1], (k + 0.5) / kSamples * span[2]);
          bool in = true;
          for (const HalfSpace& h : o.keep_in) in = in && h.distance(p) >= 0.0;
          for (const KeepOutBox& b : o.keep_out)
            in = in && !((p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all());
          inside += in;
        }
    r.column_volume = span.prod() * (double)inside / ((double)kSamples * kSamples * kSamples);
  }
  if (!(r.column_volume > 0.0)) return fail("the keep-out boxes (and keep-in half-spaces) leave no column");

  // Templates per class; a class without one borrows from all (and the report says so).
  std::array<std::vector<int>, kShapeClassCount> pool;
  std::vector<int> all(templates.size());
  std::iota(all.begin(), all.end(), 0);
  for (std::size_t i = 0; i < templates.size(); ++i) pool[(int)templates[i].shape_class].push_back((int)i);
  for (int c = 0; c < kShapeClassCount; ++c)
    if (pool[c].empty() && o.mix.of((ShapeClass)c) > 0.0) {
      r.notes.push_back(format("no %s template: %s stones use templates of any class (%s), so their shape and mass "
                               "are those of the template drawn",
                               shape_class_name((ShapeClass)c), shape_class_name((ShapeClass)c),
                               o.choice == TemplateChoice::Random ? "at random" : "round-robin"));
      pool[c] = all;
    }
  std::vector<int> chosen;  // template of each draw (mass_of sees every draw once, in order)
  std::array<std::size_t, kShapeClassCount> turn{};
  const StoneMassFn mass_of = [&](double s, ShapeClass c, std::uint64_t draw) {
    const std::vector<int>& p = pool[(int)c];
    std::size_t k;
    if (o.choice == TemplateChoice::Random)
      k = std::min(p.size() - 1, (std::size_t)(counter_uniform(o.seed, kStreamTemplate, draw) * (double)p.size()));
    else
      k = turn[(int)c]++ % p.size();
    if (chosen.size() <= draw) chosen.resize(draw + 1, -1);
    chosen[draw] = p[k];
    return o.density * scaled_volume(templates[p[k]], s);
  };
  const GradationSample g = sample_gradation(curve, target, mass_of, o.mix, o.seed, o.smallest);
  if (!g.ok) return fail(g.error);
  r.sampled_report = g.report;
  r.mass_sampled = g.report.mass_sampled;

  // Largest first.
  std::vector<std::size_t> order(g.stones.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return g.stones[a].size > g.stones[b].size; });

  // Cell size: the mean pebble diameter (plus the gap), enlarged if the column would need too many cells.
  double radius_sum = 0.0, pebble_count = 0.0;
  for (const Stone& st : g.stones) {
    const StoneTemplate& t = templates[chosen[st.draw]];
    for (const Sphere& p : t.spheres) radius_sum += p.radius * (st.size / t.I);
    pebble_count += (double)t.spheres.size();
  }
  double h = pebble_count > 0 ? 2.0 * radius_sum / pebble_count + o.gap : fill;
  h = std::max(h, std::cbrt(r.column_volume / kMaxCells));
  r.cell_size = h;
  PebbleGrid grid(r.column_lo, r.column_hi, h, o.gap);

  // Pebbles largest first: a colliding attempt is rejected sooner.
  std::vector<std::vector<int>> by_radius(templates.size());
  for (std::size_t t = 0; t < templates.size(); ++t) {
    std::vector<int>& ix = by_radius[t];
    ix.resize(templates[t].spheres.size());
    std::iota(ix.begin(), ix.end(), 0);
    std::stable_sort(ix.begin(), ix.end(), [&](int a, int b) {
      return templates[t].spheres[a].radius > templates[t].spheres[b].radius;
    });
  }

  const Vec3 wall_lo = r.column_lo + Vec3::Constant(o.gap), wall_hi = r.column_hi - Vec3::Constant(o.gap);
  r.top = r.column_lo[2];
  std::vector<Vec3> offset, world;
  std::vector<double> radius;
  for (std::size_t oi : order) {
    const Stone& st = g.stones[oi];
    const int ti = chosen[st.draw];
    const StoneTemplate s = scaled_to_sieve_size(templates[ti], st.size);
    const std::vector<int>& ix = by_radius[ti];
    const std::size_t n = ix.size();
    offset.resize(n);
    world.resize(n);
    radius.resize(n);
    SplitMix64 rng(stone_stream(o.seed, st.draw));
    bool placed = false;
    PlacedStone ps;
    for (int attempt = 0; attempt < o.max_attempts_per_stone && !placed; ++attempt) {
      ++r.attempts;
      ps.q = random_quaternion(rng);
      const Eigen::Matrix3d R = rotation_of(ps.q);
      Vec3 bmin = Vec3::Constant(std::numeric_limits<double>::infinity()), bmax = -bmin;
      for (std::size_t i = 0; i < n; ++i) {
        const Sphere& p = s.spheres[ix[i]];
        offset[i] = rotate(R, p.centre);
        radius[i] = p.radius;
        bmin = bmin.cwiseMin(offset[i] - Vec3::Constant(p.radius));
        bmax = bmax.cwiseMax(offset[i] + Vec3::Constant(p.radius));
      }
      // Centroid range that keeps every pebble `gap` inside the column.
      const Vec3 a = wall_lo - bmin, b = wall_hi - bmax;
      if (!(a[0] <= b[0] && a[1] <= b[1] && a[2] <= b[2])) continue;  // this orientation does not fit
      for (int k = 0; k < 3; ++k) ps.position[k] = a[k] + (b[k] - a[k]) * rng.uniform();
      bool clear = true;
      for (std::size_t i = 0; i < n && clear; ++i) {
        world[i] = ps.position + offset[i];
        // Explicit wall test: the range above may be off by a rounding.
        for (int k = 0; k < 3; ++k)
          if (world[i][k] - radius[i] < wall_lo[k] || world[i][k] + radius[i] > wall_hi[k]) clear = false;
        for (const KeepOutBox& k : o.keep_out)
          if (clear && k.touches(world[i], radius[i], o.gap)) clear = false;
        for (const HalfSpace& face : o.keep_in)
          if (clear && face.distance(world[i]) < radius[i] + o.gap) clear = false;
        if (clear && grid.overlaps(world[i], radius[i])) clear = false;
      }
      placed = clear;
    }
    if (!placed) {
      r.failed_stones.push_back(st);
      ++r.failed;
      r.mass_failed += st.mass;
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) {
      grid.insert(world[i], radius[i]);
      r.top = std::max(r.top, world[i][2] + radius[i]);
    }
    ps.template_index = ti;
    ps.sieve_size = st.size;
    ps.mass = st.mass;
    r.stones.push_back(ps);
    r.placed_sample.push_back(st);
    ++r.placed;
    r.mass_placed += st.mass;
    r.solid_volume += s.volume;
  }
  r.pebbles = grid.pebbles();
  r.porosity = 1.0 - r.solid_volume / r.column_volume;
  {
    // In sampling order, so that with no failures the sums (and the report) equal the sampler's.
    std::vector<Stone> in_order = r.placed_sample;
    std::sort(in_order.begin(), in_order.end(), [](const Stone& a, const Stone& b) { return a.draw < b.draw; });
    r.placed_report = report_of(g.report, in_order);
  }
  if (r.failed)
    r.notes.push_back(format("%zu stones (%.4g kg, %.2f %% of the sampled mass) found no free place after %d attempts "
                             "each and are not in the bed",
                             r.failed, r.mass_failed, 100.0 * r.mass_failed / r.mass_sampled,
                             o.max_attempts_per_stone));
  r.ok = true;
  return r;
}

bool insertion_acceptable(const BedInsertionResult& r, std::string& message, double max_unplaced_fraction) {
  message.clear();
  if (!r.ok) {
    message = r.error;
    return false;
  }
  if (!(r.mass_sampled > 0.0) || r.mass_failed <= max_unplaced_fraction * r.mass_sampled) return true;
  const double height = r.column_hi[2] - r.column_lo[2];
  // The column the same loose packing would need for all the stones, with a margin; to 5 cm.
  const double need = r.mass_placed > 0.0 ? 1.25 * height * r.mass_sampled / r.mass_placed : 2.0 * height;
  const double suggest = std::ceil(need / 0.05 - 1e-9) * 0.05;
  message = format("%zu of %zu stones (%.4g kg, %.2f %% of the sampled %.4g kg; at most %.3g %% may be missing) found "
                   "no place free of overlap in the column %.3g x %.3g x %.3g m: the loose stones need more room than "
                   "a settled bed; give a taller fill height (--fill-height, e.g. %.2f m; the engine's domain must "
                   "hold it) or a smaller bed mass",
                   r.failed, r.placed + r.failed, r.mass_failed, 100.0 * r.mass_failed / r.mass_sampled,
                   r.mass_sampled, 100.0 * max_unplaced_fraction, r.column_hi[0] - r.column_lo[0],
                   r.column_hi[1] - r.column_lo[1], height, suggest);
  return false;
}

std::string format_bed_report(const BedInsertionResult& r, const BedInsertionOptions& o) {
  std::string s = "# Bed insertion\n\n| quantity | value |\n|---|---:|\n";
  auto row = [&s](const char* what, const std::string& value) { s += std::string("| ") + what + " | " + value + " |\n"; };
  row("column lo [m]", format("%g, %g, %g", r.column_lo[0], r.column_lo[1], r.column_lo[2]));
  row("column hi [m]", format("%g, %g, %g", r.column_hi[0], r.column_hi[1], r.column_hi[2]));
  row("box hi [m]", format("%g, %g, %g", o.hi[0], o.hi[1], o.hi[2]));
  row("gap [mm]", format("%g", o.gap * 1e3));
  for (const KeepOutBox& k : o.keep_out)
    row("keep-out box [m]", format("%g, %g, %g to %g, %g, %g", k.lo[0], k.lo[1], k.lo[2], k.hi[0], k.hi[1], k.hi[2]));
  for (const HalfSpace& h : o.keep_in)
    row("keep-in half-space [m]", format("through %g, %g, %g, normal %g, %g, %g", h.point[0], h.point[1], h.point[2], h.normal[0],
                                          h.normal[1], h.normal[2]));
  row("density [kg/m^3]", format("%g", o.density));
  row("seed", format("%llu", (unsigned long long)o.seed));
  if (o.target_mass > 0.0)
    row("target mass [kg]", format("%.3f (given)", r.mass_target));
  else
    row("target mass [kg]", format("%.3f (bed height %g m, porosity guess %g)", r.mass_target, o.bed_height,
                                   o.porosity_guess));
  row("sampled", format("%zu stones, %.3f kg", r.placed + r.failed, r.mass_sampled));
  row("placed", format("%zu stones, %.3f kg", r.placed, r.mass_placed));
  row("not placed", format("%zu stones, %.3f kg", r.failed, r.mass_failed));
  row("pebbles placed", format("%zu", r.pebbles));
  row("attempts", format("%llu (%.1f per stone; at most %d)", (unsigned long long)r.attempts,
                         (double)r.attempts / std::max<std::size_t>(1, r.placed + r.failed), o.max_attempts_per_stone));
  row("overlap grid cell [mm]", format("%.2f", r.cell_size * 1e3));
  row("solid volume [m^3]", format("%.5f (true stone volumes)", r.solid_volume));
  row("column volume [m^3]", format("%.5f", r.column_volume));
  row("loose porosity", format("%.4f", r.porosity));
  row("top of the stones [m]", format("%.4f", r.top));
  s += "\n## Gradation of the sampled stones\n\n" + format_gradation_report(r.sampled_report);
  if (r.failed) s += "\n## Gradation of the placed stones\n\n" + format_gradation_report(r.placed_report);
  if (!r.notes.empty()) {
    s += "\n## Notes\n\n";
    for (const std::string& n : r.notes) s += "- " + n + "\n";
  }
  return s;
}

bool write_stone_file(const std::string& path, const StoneFile& file, std::string& why, const std::string& comment) {
  auto bad = [&](const std::string& reason) {
    why = path + ": " + reason;
    return false;
  };
  if (file.templates.empty()) return bad("no template paths");
  for (std::size_t i = 0; i < file.templates.size(); ++i) {
    const std::string& t = file.templates[i];
    if (t.empty() || t != trim(t) || t.find_first_of("\n\r") != std::string::npos)
      return bad(format("template %zu path '%s' is empty, has surrounding blanks or a line break", i, t.c_str()));
  }
  if (!std::isfinite(file.density) || !(file.density > 0.0)) return bad(format("density %g must be > 0", file.density));
  std::string text;
  std::istringstream cs(comment);
  for (std::string line; std::getline(cs, line);) text += line.empty() ? "#\n" : "# " + line + "\n";
  text += format("%s %d\n", kMagic, kVersion);
  for (const std::string& t : file.templates) text += "template " + t + "\n";
  text += "density " + num(file.density) + "\n";
  text += format("stones %zu\n", file.stones.size());
  for (std::size_t k = 0; k < file.stones.size(); ++k) {
    const PlacedStone& st = file.stones[k];
    if (st.template_index < 0 || (std::size_t)st.template_index >= file.templates.size())
      return bad(format("stone %zu: template index %d out of range (%zu templates)", k + 1, st.template_index,
                        file.templates.size()));
    const double q2 = st.q[0] * st.q[0] + st.q[1] * st.q[1] + st.q[2] * st.q[2] + st.q[3] * st.q[3];
    if (!(st.sieve_size > 0.0) || !std::isfinite(st.sieve_size) || !finite3(st.position) || !std::isfinite(q2))
      return bad(format("stone %zu: sieve size, position and quaternion must be finite (sieve size > 0)", k + 1));
    text += format("%zu %d ", k + 1, st.template_index) + num(st.sieve_size) + ' ' + num(st.position[0]) + ' ' +
            num(st.position[1]) + ' ' + num(st.position[2]) + ' ' + num(st.q[0]) + ' ' + num(st.q[1]) + ' ' +
            num(st.q[2]) + ' ' + num(st.q[3]) + '\n';
  }
  // Write aside, flush to disk, rename: readers see the old file or the whole new one.
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return bad(format("cannot open '%s' for writing: %s", tmp.c_str(), std::strerror(errno)));
  bool good = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  good = std::fflush(f) == 0 && good;
  good = ::fsync(fileno(f)) == 0 && good;
  const int err = errno;
  good = std::fclose(f) == 0 && good;
  if (!good) {
    std::remove(tmp.c_str());
    return bad(format("writing '%s' failed: %s", tmp.c_str(), std::strerror(err)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    return bad(format("cannot rename '%s' to it: %s", tmp.c_str(), std::strerror(e)));
  }
  return true;
}

bool read_stone_file(const std::string& path, StoneFile& file, std::string& why) {
  std::ifstream in(path);
  if (!in) {
    why = path + ": cannot open file";
    return false;
  }
  file = StoneFile();
  int line_no = 0;
  auto bad = [&](const std::string& reason) {
    why = path + ": line " + std::to_string(line_no) + ": " + reason;
    return false;
  };
  enum { Header, Templates, Count, Stones, Done } state = Header;
  long long count = 0;
  for (std::string raw; std::getline(in, raw);) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> tok = split(line);
    switch (state) {
      case Header: {
        long long v = 0;
        if (tok.size() != 2 || tok[0] != kMagic || !parse_count(tok[1], v))
          return bad(format("expected '%s <version>', found '%s'", kMagic, line.c_str()));
        if (v != kVersion) return bad(format("stone file format version %lld (this build reads %d)", v, kVersion));
        state = Templates;
        break;
      }
      case Templates:
        if (tok[0] == "template" && tok.size() >= 2) {
          file.templates.push_back(trim(line.substr(std::strlen("template"))));
        } else if (tok[0] == "density" && !file.templates.empty()) {
          if (tok.size() != 2 || !parse_double(tok[1], file.density) || !(file.density > 0.0))
            return bad(format("expected 'density <positive number>', found '%s'", line.c_str()));
          state = Count;
        } else {
          return bad(format("expected 'template <path>'%s, found '%s'",
                            file.templates.empty() ? "" : " or 'density <kg/m^3>'", line.c_str()));
        }
        break;
      case Count:
        if (tok.size() != 2 || tok[0] != "stones" || !parse_count(tok[1], count) || count > 100000000)
          return bad(format("expected 'stones <count>', found '%s'", line.c_str()));
        file.stones.reserve((std::size_t)count);
        state = count > 0 ? Stones : Done;
        break;
      case Stones: {
        const std::size_t k = file.stones.size() + 1;
        long long id = 0, t = 0;
        double v[8];
        bool ok = tok.size() == 10 && parse_count(tok[0], id) && parse_count(tok[1], t);
        for (int i = 0; ok && i < 8; ++i) ok = parse_double(tok[2 + i], v[i]);
        if (!ok)
          return bad(format("stone %zu: expected '<id> <template> <sieve_size_m> <x> <y> <z> <qw> <qx> <qy> <qz>', "
                            "found '%s'", k, line.c_str()));
        if (id != (long long)k) return bad(format("stone id %lld, expected %zu (ids run 1..n)", id, k));
        if (t >= (long long)file.templates.size())
          return bad(format("stone %zu: template index %lld out of range (%zu templates)", k, t, file.templates.size()));
        if (!(v[0] > 0.0)) return bad(format("stone %zu: sieve size %g must be > 0", k, v[0]));
        const double qn = std::sqrt(v[4] * v[4] + v[5] * v[5] + v[6] * v[6] + v[7] * v[7]);
        if (!(std::abs(qn - 1.0) <= 1e-9)) return bad(format("stone %zu: quaternion norm %.17g is not 1", k, qn));
        PlacedStone st;
        st.template_index = (int)t;
        st.sieve_size = v[0];
        st.position = Vec3(v[1], v[2], v[3]);
        st.q = {{v[4], v[5], v[6], v[7]}};
        file.stones.push_back(st);
        if ((long long)file.stones.size() == count) state = Done;
        break;
      }
      case Done:
        return bad(format("unexpected text after the %lld stones: '%s'", count, line.c_str()));
    }
  }
  if (state == Header) return bad("empty file: no 'ballastdem-stones <version>' line");
  if (state == Templates || state == Count) return bad("file ends before 'stones <count>'");
  if (state == Stones) return bad(format("file ends after %zu of %lld stones", file.stones.size(), count));
  return true;
}

std::string resolve_template_path(const std::string& stone_file, const std::string& template_path) {
  const std::filesystem::path t(template_path);
  if (t.is_absolute()) return template_path;
  const std::filesystem::path dir = std::filesystem::path(stone_file).parent_path();
  return dir.empty() ? template_path : (dir / t).string();
}

}  // namespace dem::shapes
