#pragma once
/*
 * Bed preparation, step 1: random non-overlapping insertion of ballast stones into the box (the
 * engine then settles the bed under gravity). Pure functions, no MPI or PETSc, no exceptions.
 *
 * Method:
 *  1. The stones come from sample_gradation (gradation.hpp): sieve size and class per stone, every
 *     sieve fraction filled to its mass quota. A stone's template is chosen among the templates of
 *     its class, round-robin (default) or at random from (seed, draw); a class without a template
 *     uses any template (round-robin over all) and the result says so in `notes`. Its mass is
 *     density x the template volume scaled to the sieve size (scaled_to_sieve_size).
 *  2. Larger stones are placed first (sieve size descending, ties by sample index): random
 *     sequential addition of the small stones into the gaps left by the large ones packs far
 *     denser than the reverse order.
 *  3. Per attempt: a uniform random orientation (Marsaglia 1972: a uniform point on S^3 from two
 *     points in the unit disc; only +, *, / and sqrt, which IEEE rounds exactly, so the bits do not
 *     depend on libm), then a uniform random centroid in the range that keeps every pebble at least
 *     `gap` inside the column, then the overlap test against the pebbles already placed on a
 *     uniform cell grid (each placed pebble is registered in every cell its sphere of radius r + gap
 *     touches, so a query only scans the cells of its own bounding box). A pair overlaps if the
 *     centre distance is < r1 + r2 + gap. A stone that fails max_attempts_per_stone times is not
 *     placed; it is counted (failed, mass_failed, failed_stones), never dropped silently.
 * Random numbers: splitmix64 (stone_generator.hpp), one stream per stone seeded from (seed, draw),
 * doubles from the top 53 bits of the integers (no std:: distributions, whose output differs between
 * standard libraries), so a seed gives the same bed, bit for bit, on any IEEE machine.
 *
 * Column: pebbles lie in [lo, hi'] with hi' = (hi.x, hi.y, lo.z + fill_height) and keep `gap` from
 * its faces and out of every keep-out box (by at least `gap`: the sphere's distance to the box
 * exceeds r + gap). A keep-out box is where the sleeper will be, extended up to the column top so
 * that no stone starts on its top; a bed height target then fills the footprint minus the keep-out
 * boxes' volume below that height. With keep-in half-spaces (a track's slopes) the pebbles also stay
 * inside each of them by `gap`, and the column volume is counted on a 128^3 grid of points (the
 * column minus the keep-out boxes and outside the half-spaces). fill_height defaults to the box height (the stones start loose inside the box); a
 * taller column is allowed (the engine's domain may be taller than the box).
 *
 * Stone file (text; write_stone_file / read_stone_file), exactly:
 *   # comment lines starting with '#' (only before the header when written)
 *   ballastdem-stones 1
 *   template <path>           one line per template, in index order; a relative path is relative to
 *                             the directory of the stone file
 *   density <kg/m^3>
 *   stones <n>
 *   <id> <template> <sieve_size_m> <x> <y> <z> <qw> <qx> <qy> <qz>     n lines, id = 1..n
 * Numbers with %.17g (write -> read is bit-exact). (x, y, z) is the centroid, q the unit quaternion
 * body -> world; a pebble of the template (centre c, radius r in the template's principal frame)
 * is at x + R(q) (s / I) c with radius (s / I) r, s the sieve size, I the template's intermediate
 * dimension. The file is written to <path>.tmp, flushed to disk, then renamed over <path>, so a
 * crash never leaves a partial file.
 */
#include "dem/core/types.hpp"
#include "dem/shapes/gradation.hpp"
#include "dem/shapes/stone_template.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dem::shapes {

enum class TemplateChoice : int { RoundRobin = 0, Random = 1 };

/// An axis-aligned region no pebble may enter [m].
struct KeepOutBox {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  /// Volume of its part in [a, b].
  double volume_in(const Vec3& a, const Vec3& b) const {
    double v = 1.0;
    for (int k = 0; k < 3; ++k) v *= std::max(0.0, std::min(hi[k], b[k]) - std::max(lo[k], a[k]));
    return v;
  }
  /// True if the sphere (c, r) comes closer than `gap` to the box.
  bool touches(const Vec3& c, double r, double gap) const {
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double e = std::max({lo[k] - c[k], 0.0, c[k] - hi[k]});
      d2 += e * e;
    }
    return d2 < (r + gap) * (r + gap);
  }
};

/// A half-space {p : (p - point) . normal >= 0} the pebbles must stay inside (by r + gap): the
/// faces of a bed that is not a box, e.g. a track's floor and slopes (track_profile.hpp).
struct HalfSpace {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
  double distance(const Vec3& p) const { return (p - point).dot(normal); }
};

struct BedInsertionOptions {
  Vec3 lo = Vec3(0.0, 0.0, 0.0);     ///< box interior [m]
  Vec3 hi = Vec3(0.6, 0.35, 0.5);
  double fill_height = 0.0;          ///< column height above lo.z [m]; 0 = the box height hi.z - lo.z
  double target_mass = 0.0;          ///< bed mass [kg]; 0 = from bed_height and porosity_guess
  double bed_height = 0.0;           ///< [m], used if target_mass = 0:
  double porosity_guess = 0.45;      ///< mass = density (1 - porosity_guess) footprint bed_height
  double density = 2650.0;           ///< stone density [kg/m^3]
  std::uint64_t seed = 1;            ///< gradation, template choice and placement
  int max_attempts_per_stone = 2000;
  double gap = 0.5e-3;               ///< clearance between pebbles of different stones and to the column faces [m]
  double smallest = kDefaultSmallestSize;  ///< smallest sampled sieve size [m] (gradation.hpp)
  ClassMix mix;                      ///< class shares by mass
  TemplateChoice choice = TemplateChoice::RoundRobin;
  std::vector<KeepOutBox> keep_out;  ///< regions the stones stay out of (the sleeper and the space above it)
  std::vector<HalfSpace> keep_in;    ///< half-spaces every pebble stays inside by `gap` (none: the column is the box)
};

struct PlacedStone {
  int template_index = 0;            ///< into the templates given (and the file's template lines)
  double sieve_size = 0.0;           ///< [m]
  Vec3 position = Vec3::Zero();      ///< centroid [m]
  std::array<double, 4> q{{1.0, 0.0, 0.0, 0.0}};  ///< unit quaternion body -> world: w, x, y, z
  double mass = 0.0;                 ///< [kg]; not in the stone file (read_stone_file sets 0)
};

struct BedInsertionResult {
  bool ok = false;                   ///< false only for invalid input (`error`); unplaced stones are counted
  std::string error;
  std::vector<PlacedStone> stones;   ///< in placement order (largest first)
  std::vector<Stone> placed_sample;  ///< the gradation records of `stones`, same order
  std::vector<Stone> failed_stones;  ///< stones that found no free place
  std::size_t placed = 0, failed = 0;
  double mass_target = 0.0;          ///< [kg] requested
  double mass_sampled = 0.0;         ///< [kg] drawn by the gradation sampler
  double mass_placed = 0.0;          ///< [kg]
  double mass_failed = 0.0;          ///< [kg]
  Vec3 column_lo = Vec3::Zero(), column_hi = Vec3::Zero();
  double column_volume = 0.0;        ///< [m^3], minus the keep-out boxes in it
  double solid_volume = 0.0;         ///< sum of the true (mesh) volumes of the placed stones [m^3]
  double porosity = 0.0;             ///< of the loose column: 1 - solid_volume / column_volume
  double top = 0.0;                  ///< highest pebble point [m]
  std::uint64_t attempts = 0;        ///< placement attempts over all stones
  std::size_t pebbles = 0;           ///< pebbles placed
  double cell_size = 0.0;            ///< of the overlap grid [m]
  GradationReport sampled_report;    ///< all sampled stones against the target curve
  GradationReport placed_report;     ///< the placed stones only (equal to sampled_report if none failed)
  std::vector<std::string> notes;    ///< e.g. a class without a template
};

/// Samples the gradation of `curve` for the target mass and inserts the stones (method above).
/// `templates` must be non-empty, each with spheres, volume > 0 and I > 0.
BedInsertionResult insert_bed(const std::vector<StoneTemplate>& templates, const SieveCurve& curve,
                              const BedInsertionOptions& options);

/// The mass that insert_bed aims at for these options [kg], or NaN if neither target_mass > 0 nor
/// bed_height > 0 with porosity_guess in [0, 1) is given.
double bed_target_mass(const BedInsertionOptions& options);

/// True if at most `max_unplaced_fraction` of the sampled mass failed to be placed. Otherwise
/// `message` says how many stones and how much mass were not placed and suggests a taller
/// fill height (ballast_bed prints it and exits 1).
bool insertion_acceptable(const BedInsertionResult& result, std::string& message,
                          double max_unplaced_fraction = 0.01);

/// Markdown: the insertion numbers, then the gradation report of the sampled stones (and of the
/// placed ones if some failed), then the notes.
std::string format_bed_report(const BedInsertionResult& result, const BedInsertionOptions& options);

/// World-frame pebbles of a placed stone of template `tmpl` (unscaled): what the engine builds.
std::vector<Sphere> placed_pebbles(const StoneTemplate& tmpl, const PlacedStone& stone);

/// Rotation matrix of a unit quaternion (w, x, y, z).
Eigen::Matrix3d rotation_of(const std::array<double, 4>& q);

/// Contents of a stone file (format above).
struct StoneFile {
  std::vector<std::string> templates;  ///< paths as written
  double density = 0.0;
  std::vector<PlacedStone> stones;     ///< id k is stones[k - 1]
};

/// Writes `file` to `path` (via <path>.tmp and rename). `comment` lines are written first, each
/// prefixed by "# ". False with "<path>: <reason>" on bad contents (no template, a path with a line
/// break or surrounding blanks, a template index out of range, a non-finite number) or I/O errors.
bool write_stone_file(const std::string& path, const StoneFile& file, std::string& why,
                      const std::string& comment = std::string());

/// Reads a stone file. False with "<path>: line <n>: <reason>" (or "<path>: <reason>").
bool read_stone_file(const std::string& path, StoneFile& file, std::string& why);

/// The template path of a stone file line as a path to open: absolute paths unchanged, relative
/// ones joined to the directory of `stone_file`.
std::string resolve_template_path(const std::string& stone_file, const std::string& template_path);

}  // namespace dem::shapes
