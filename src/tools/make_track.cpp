// ballast_track: the scene of a straight track section (docs/track.md) — N sleepers at a spacing
// on a ballast bed with shoulders and slopes — as the engine reads it:
//   OUT/track.opts      the domain (-box_lo/-box_hi) and the -track_* options of the section
//   OUT/particles.txt   the spherical ballast, one sphere a line "x y z r", or with --stones
//   OUT/stones.txt      stones (clumps of the templates in DIR) inserted loose into the trapezoid
//   OUT/track.md        what was generated: sleepers, profile, sphere count, solid fraction
// usage:
//   ballast_track --out DIR [--sleepers N] [--spacing S] [--sleeper-size W,L,H] [--depth-under D]
//                 [--shoulder B] [--slope S] [--crest-height H] [--radius RMIN,RMAX] [--gap G]
//                 [--seed K] [--headroom H] [--periodic]
// Lengths in metres or with the suffix mm. The bed's floor is z = 0, the section starts at x = 0 and
// the box is as wide as the bed's toe; the sleepers' underside is depth-under above the floor and
// the crest (default: flush with the sleepers' top) half a sleeper length + shoulder from the axis.
// --periodic: periodic ends (-domain_periodic x, no end walls; spheres fill the length seamlessly).
// --stones DIR [--density RHO] [--porosity P] [--loose F]: stones of the templates in DIR
//   (ballast_templates), the paper's gradation, target mass rho (1 - P) x the bed volume, inserted
//   loose (solid fraction about F) between the floor and slopes with the sleepers lifted to where
//   the loose bed puts them (depth-under x (1 - P) / F): settling brings both down (docs/track.md).
#include "dem/shapes/bed_insertion.hpp"
#include "dem/shapes/stone_template.hpp"
#include "dem/shapes/track_profile.hpp"
#include "cli.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

using namespace dem;
using namespace dem::shapes;

namespace {

int usage(const char* why) {
  // why == nullptr: --help, the usage on stdout and exit 0 (tools behave like tools)
  std::FILE* out = why ? stderr : stdout;
  std::fprintf(out,
               "ballast_track: %s\nusage: ballast_track --out DIR [--sleepers N] [--spacing S] [--sleeper-size W,L,H] "
               "[--depth-under D] [--shoulder B] [--slope S] [--crest-height H] [--radius RMIN,RMAX] [--gap G] [--seed K] "
               "[--headroom H] [--periodic] [--stones DIR [--density RHO] [--porosity P] [--loose F]]\n(lengths in m, or with the suffix mm)\n",
               why ? why : "write a track section's scene: sleepers, bed with shoulders and slopes, ballast (docs/track.md)");
  return why ? 2 : 0;
}

[[noreturn]] void bad_value(const char* name, const std::string& v, const char* expected) {
  dem::cli::bad_value("ballast_track", name, v, expected);
}

using dem::cli::parse_length;

std::vector<double> lengths(const char* name, const std::string& v, std::size_t n) {
  std::vector<double> out;
  for (const std::string& f : dem::cli::split_commas(v)) {
    double x = 0.0;
    if (!parse_length(f, x) || !(x > 0.0)) bad_value(name, v, "comma-separated lengths > 0");
    out.push_back(x);
  }
  if (out.size() != n) bad_value(name, v, n == 2 ? "2 comma-separated lengths" : "3 comma-separated lengths");
  return out;
}

/// What --stones made: the stone file's numbers for track.opts and the report.
struct StoneBed {
  double start_bottom = 0.0;  ///< where the sleepers start [m]
  double top = 0.0;           ///< highest loose stone [m]
  double solid = 0.0;         ///< true volume of the stones [m^3]
  std::string report;         ///< the insertion's report (markdown)
};

/// Stones of the templates in `dir` inserted loose into the section `p` (docs/track.md): the
/// settled bed's mass, the floor and slopes as keep-in half-spaces, the sleepers' columns kept
/// out, the sleepers lifted to where the loose bed puts them. Writes <out>/stones.txt. False (with
/// a message on stderr) on bad templates or an insertion that fails.
bool make_stone_bed(const TrackProfile& p, const TrackSphereOptions& so, const std::string& stones_dir, const std::string& out,
                    double depth_under, double density, double porosity, double loose, double& bed, StoneBed& made) {
  // Stones: the settled bed's mass, inserted loose; the sleepers start where the loose bed
  // under them puts them.
  std::vector<std::string> paths;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(stones_dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->is_regular_file() && (it->path().extension() == ".tmpl" || it->path().extension() == ".txt")) paths.push_back(it->path().string());
  if (ec || paths.empty()) {
    std::fprintf(stderr, "ballast_track: --stones '%s': no *.tmpl or *.txt template files%s%s\n", stones_dir.c_str(), ec ? ": " : "",
                 ec ? ec.message().c_str() : "");
    return false;
  }
  std::sort(paths.begin(), paths.end());
  std::vector<StoneTemplate> templates(paths.size());
  for (std::size_t i = 0; i < paths.size(); ++i) {
    std::string why;
    if (!load_template(paths[i], templates[i], why)) { std::fprintf(stderr, "ballast_track: %s\n", why.c_str()); return false; }
  }
  bed = p.bed_volume(so.fill_top);
  const double mass = density * (1.0 - porosity) * bed;
  const double start_bottom = depth_under * (1.0 - porosity) / loose;
  // Fill top t: the loose volume between floor, slopes and the sleepers' columns holds the
  // stones at solid fraction `loose` (the slopes narrow upwards to the apex).
  const double apex = p.crest_height + p.crest_halfwidth / std::max(p.slope, 1e-12);
  const double need = mass / (density * loose);
  auto room = [&](double t) {
    return p.length() * p.cross_section_area(t) -
           p.sleepers * p.sleeper_size.x() * p.sleeper_size.y() * std::max(0.0, t - start_bottom);
  };
  // The slopes narrow upwards: a loose fill may need more room than they leave. Then insert what
  // fits up to 90 % of the way to the apex (the last tip jams) and say how much lower the settled
  // bed will be.
  double t_lo = p.floor, t_hi = p.crest_height + 0.9 * (apex - p.crest_height);
  double mass_used = mass;
  if (room(t_hi) < need) {
    mass_used = density * loose * room(t_hi);
    std::printf("note: between the slopes the loose stones (solid fraction %g) fit only up to z = %.4g m (%.4g of %.4g m^3): "
                "%.1f of %.1f kg inserted, the settled bed will be about %.0f %% short of the crest (more room: --shoulder, "
                "--slope, --loose)\n",
                loose, t_hi, room(t_hi), need, mass_used, mass, 100.0 * (1.0 - mass_used / mass));
  } else {
    for (int it = 0; it < 100; ++it) {
      const double m = 0.5 * (t_lo + t_hi);
      (room(m) < need ? t_lo : t_hi) = m;
    }
  }
  BedInsertionOptions bo;
  bo.lo = Vec3(p.x0, p.centre_y - p.toe_halfwidth(), p.floor);
  bo.hi = Vec3(p.x0 + p.length(), p.centre_y + p.toe_halfwidth(), t_hi);
  bo.target_mass = mass_used;
  bo.density = density;
  bo.seed = so.seed;
  bo.gap = so.gap;
  bo.max_attempts_per_stone = 20000;
  for (const HalfSpace& h : p.faces()) bo.keep_in.push_back(h);
  for (int k = 0; k < p.sleepers; ++k) {
    const Vec3 c = p.sleeper_centre(k), h = 0.5 * p.sleeper_size;
    bo.keep_out.push_back({Vec3(c.x() - h.x(), c.y() - h.y(), start_bottom), Vec3(c.x() + h.x(), c.y() + h.y(), t_hi + 1.0)});
  }
  const BedInsertionResult r = insert_bed(templates, SieveCurve::tbt2140_special_mid_band(), bo);
  if (!r.ok) { std::fprintf(stderr, "ballast_track: %s\n", r.error.c_str()); return false; }
  std::string failure;
  if (!insertion_acceptable(r, failure)) { std::fprintf(stderr, "ballast_track: %s\n", failure.c_str()); return false; }
  std::filesystem::create_directories(out, ec);
  StoneFile file;
  file.density = density;
  file.stones = r.stones;
  for (const std::string& t : paths) file.templates.push_back(std::filesystem::absolute(t).lexically_normal().string());
  std::string why;
  if (!write_stone_file(out + "/stones.txt", file, why, "written by ballast_track: stones inserted loose into a track section, not settled"))
  {
    std::fprintf(stderr, "ballast_track: %s\n", why.c_str());
    return false;
  }
  made.start_bottom = start_bottom;
  made.top = t_hi;
  made.solid = r.solid_volume;
  made.report = format_bed_report(r, bo);
  std::printf("ballast_track: %zu stones (%zu pebbles, %.1f kg) inserted loose up to z = %.4g m; sleepers start at z = %.4g m\n",
              r.placed, r.pebbles, r.mass_placed, t_hi, start_bottom);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  TrackProfile p;
  p.sleepers = 3;
  double depth_under = 0.3, shoulder = 0.4, headroom = 0.1, crest = NAN;
  TrackSphereOptions so;
  std::string stones_dir;
  double density = 2650.0, porosity = 0.4, loose = 0.3;
  auto fraction = [&](const char* name, const std::string& v, double lo, double hi) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    char range[64];
    std::snprintf(range, sizeof range, "a number strictly between %g and %g", lo, hi);
    if (v.empty() || *end || !(x > lo && x < hi)) bad_value(name, v, range);
    return x;
  };
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") return usage(nullptr);
    auto value = [&](const char* name) -> std::string {
      if (k + 1 >= argc) bad_value(name, "", "a value is missing");
      return argv[++k];
    };
    auto length = [&](const char* name, bool positive) {
      const std::string v = value(name);
      double x = 0.0;
      if (!parse_length(v, x) || (positive ? !(x > 0.0) : !(x >= 0.0))) bad_value(name, v, positive ? "a length > 0" : "a length >= 0");
      return x;
    };
    if (a == "--out") out = value("--out");
    else if (a == "--sleepers") {
      const std::string v = value("--sleepers");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 1 || n > 100000) bad_value("--sleepers", v, "an integer in [1, 100000]");
      p.sleepers = (int)n;
    } else if (a == "--spacing") p.spacing = length("--spacing", true);
    else if (a == "--sleeper-size") {
      const std::vector<double> s = lengths("--sleeper-size", value("--sleeper-size"), 3);
      p.sleeper_size = Vec3(s[0], s[1], s[2]);
    } else if (a == "--depth-under") depth_under = length("--depth-under", true);
    else if (a == "--shoulder") shoulder = length("--shoulder", false);
    else if (a == "--slope") {
      const std::string v = value("--slope");
      char* end = nullptr;
      p.slope = std::strtod(v.c_str(), &end);
      if (v.empty() || *end || !(p.slope >= 0.0) || !std::isfinite(p.slope)) bad_value("--slope", v, "a number >= 0 (horizontal per vertical)");
    } else if (a == "--crest-height") crest = length("--crest-height", true);
    else if (a == "--radius") {
      const std::vector<double> r = lengths("--radius", value("--radius"), 2);
      so.r_min = r[0];
      so.r_max = r[1];
      if (so.r_min > so.r_max) bad_value("--radius", argv[k], "RMIN <= RMAX");
    } else if (a == "--gap") so.gap = length("--gap", false);
    else if (a == "--headroom") headroom = length("--headroom", false);
    else if (a == "--periodic") so.periodic_x = true;
    else if (a == "--stones") stones_dir = value("--stones");
    else if (a == "--density") density = fraction("--density", value("--density"), 0.0, 1e5);
    else if (a == "--porosity") porosity = fraction("--porosity", value("--porosity"), 0.0, 1.0);
    else if (a == "--loose") loose = fraction("--loose", value("--loose"), 0.0, 1.0);
    else if (a == "--seed") {
      const std::string v = value("--seed");
      char* end = nullptr;
      so.seed = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end || v[0] == '-') bad_value("--seed", v, "an unsigned integer");
    } else {
      return usage(("unknown argument '" + a + "'").c_str());
    }
  }
  if (out.empty()) return usage("give --out DIR");
  if (!(p.sleeper_size.x() < p.spacing)) bad_value("--sleeper-size", std::to_string(p.sleeper_size.x()), "a width below --spacing");
  p.floor = 0.0;
  p.x0 = 0.0;
  p.sleeper_bottom = depth_under;
  p.crest_height = std::isnan(crest) ? depth_under + p.sleeper_size.z() : crest;
  p.crest_halfwidth = 0.5 * p.sleeper_size.y() + shoulder;
  p.centre_y = p.toe_halfwidth();
  so.fill_top = std::min(p.crest_height, depth_under + p.sleeper_size.z());
  double top = depth_under + p.sleeper_size.z() + headroom;
  std::vector<Sphere> spheres;
  std::string input_line = "-input_file particles.txt";
  double bed = 0.0, solid = 0.0;
  std::string stones_report;
  if (stones_dir.empty()) {
    spheres = track_spheres(p, so);
    bed = p.bed_volume(so.fill_top);
    for (const Sphere& s : spheres) solid += 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius;
  } else {
    StoneBed made;
    if (!make_stone_bed(p, so, stones_dir, out, depth_under, density, porosity, loose, bed, made)) return 1;
    p.sleeper_bottom = made.start_bottom;  // where the sleepers start (track.opts)
    top = std::max(made.top, made.start_bottom + p.sleeper_size.z()) + headroom;
    solid = made.solid;
    input_line = "-input_stones stones.txt";
    stones_report = made.report;
  }

  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) { std::fprintf(stderr, "ballast_track: --out '%s': %s\n", out.c_str(), ec.message().c_str()); return 1; }
  const std::string part = out + "/particles.txt", opts = out + "/track.opts", report = out + "/track.md";
  // Every file via a temporary name and a rename: a crash never leaves a partial one.
  auto write = [&](const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f || std::fputs(text.c_str(), f) < 0 || std::fflush(f) != 0 || std::fclose(f) != 0 || std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::fprintf(stderr, "ballast_track: cannot write '%s'\n", path.c_str());
      std::exit(1);
    }
  };
  if (stones_dir.empty()) {
    std::string text = "# ballast_track: spheres of the track section (x y z r, metres)\n";
    char line[160];
    for (const Sphere& s : spheres) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g\n", s.centre.x(), s.centre.y(), s.centre.z(), s.radius);
      text += line;
    }
    write(part, text);
  }

  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "# ballast_track: a straight track section of %d sleepers (docs/track.md)\n"
                "-box_lo 0,0,0\n-box_hi %.17g,%.17g,%.17g\n"
                "-track_sleepers %d\n-track_spacing %.17g\n-track_sleeper_size %.17g,%.17g,%.17g\n-track_sleeper_bottom %.17g\n"
                "-track_crest_halfwidth %.17g\n-track_crest_height %.17g\n-track_slope %.17g\n%s\n%s",
                p.sleepers, p.length(), 2.0 * p.toe_halfwidth(), top, p.sleepers, p.spacing, p.sleeper_size.x(), p.sleeper_size.y(),
                p.sleeper_size.z(), p.sleeper_bottom, p.crest_halfwidth, p.crest_height, p.slope, input_line.c_str(),
                so.periodic_x ? "# periodic ends along the track\n-domain_periodic x\n" : "");
  write(opts, buf);

  std::snprintf(buf, sizeof buf,
                "# Track section\n\n| quantity | value |\n|---|---|\n| sleepers | %d at %.4g m (x from 0 to %.6g m) |\n"
                "| sleeper (width x length x height) | %.4g x %.4g x %.4g m, underside at z = %.4g m |\n"
                "| crest | z = %.4g m, half-width %.4g m (shoulder %.4g m) |\n| slopes | %.4g horizontal per vertical, toe half-width %.4g m |\n"
                "| spheres | %zu, radius %.4g-%.4g m, seed %llu (0 with --stones: see below) |\n| bed volume below z = %.4g m | %.6g m^3 |\n"
                "| solid fraction (loose) | %.4f |\n",
                p.sleepers, p.spacing, p.length(), p.sleeper_size.x(), p.sleeper_size.y(), p.sleeper_size.z(), p.sleeper_bottom,
                p.crest_height, p.crest_halfwidth, shoulder, p.slope, p.toe_halfwidth(), spheres.size(), so.r_min, so.r_max,
                (unsigned long long)so.seed, so.fill_top, bed, bed > 0 ? solid / bed : 0.0);
  write(report, std::string(buf) + (stones_report.empty() ? "" : "\n" + stones_report));
  std::printf("ballast_track: %d sleepers, %zu spheres, bed %.6g m^3, solid volume / bed volume %.4f -> %s\n", p.sleepers, spheres.size(), bed,
              bed > 0 ? solid / bed : 0.0, opts.c_str());
  return 0;
}
