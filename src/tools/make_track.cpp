// ballast_track: the scene of a straight track section (docs/track.md) — N sleepers at a spacing
// on a ballast bed with shoulders and slopes — as the engine reads it:
//   OUT/track.opts      the domain (-box_lo/-box_hi) and the -track_* options of the section
//   OUT/particles.txt   the spherical ballast, one sphere a line "x y z r"
//   OUT/track.md        what was generated: sleepers, profile, sphere count, solid fraction
// usage:
//   ballast_track --out DIR [--sleepers N] [--spacing S] [--sleeper-size W,L,H] [--depth-under D]
//                 [--shoulder B] [--slope S] [--crest-height H] [--radius RMIN,RMAX] [--gap G]
//                 [--seed K] [--headroom H] [--periodic]
// Lengths in metres or with the suffix mm. The bed's floor is z = 0, the section starts at x = 0 and
// the box is as wide as the bed's toe; the sleepers' underside is depth-under above the floor and
// the crest (default: flush with the sleepers' top) half a sleeper length + shoulder from the axis.
// --periodic: periodic ends (-domain_periodic x, no end walls; spheres fill the length seamlessly).
#include "dem/shapes/track_profile.hpp"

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
  std::fprintf(stderr,
               "ballast_track: %s\nusage: ballast_track --out DIR [--sleepers N] [--spacing S] [--sleeper-size W,L,H] "
               "[--depth-under D] [--shoulder B] [--slope S] [--crest-height H] [--radius RMIN,RMAX] [--gap G] [--seed K] "
               "[--headroom H] [--periodic]\n(lengths in m, or with the suffix mm)\n",
               why);
  return 2;
}

[[noreturn]] void bad_value(const char* name, const std::string& v, const char* expected) {
  std::fprintf(stderr, "ballast_track: %s: bad value '%s' (%s)\n", name, v.c_str(), expected);
  std::exit(2);
}

bool parse_length(const std::string& text, double& x) {
  std::string t = text;
  double unit = 1.0;
  if (t.size() > 2 && t.compare(t.size() - 2, 2, "mm") == 0) {
    unit = 1e-3;
    t.resize(t.size() - 2);
  } else if (t.size() > 1 && t.back() == 'm') {
    t.resize(t.size() - 1);
  }
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end) * unit;
  return !t.empty() && end == t.c_str() + t.size() && std::isfinite(x);
}

std::vector<double> lengths(const char* name, const std::string& v, std::size_t n) {
  std::vector<double> out;
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = v.find(',', b);
    double x = 0.0;
    if (!parse_length(v.substr(b, e == std::string::npos ? std::string::npos : e - b), x) || !(x > 0.0))
      bad_value(name, v, "comma-separated lengths > 0");
    out.push_back(x);
    if (e == std::string::npos) break;
    b = e + 1;
  }
  if (out.size() != n) bad_value(name, v, n == 2 ? "2 comma-separated lengths" : "3 comma-separated lengths");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  TrackProfile p;
  p.sleepers = 3;
  double depth_under = 0.3, shoulder = 0.4, headroom = 0.1, crest = NAN;
  TrackSphereOptions so;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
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
  const double top = depth_under + p.sleeper_size.z() + headroom;
  const std::vector<Sphere> spheres = track_spheres(p, so);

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
  std::string text = "# ballast_track: spheres of the track section (x y z r, metres)\n";
  char line[160];
  double solid = 0.0;
  for (const Sphere& s : spheres) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g\n", s.centre.x(), s.centre.y(), s.centre.z(), s.radius);
    text += line;
    solid += 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius;
  }
  write(part, text);

  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "# ballast_track: a straight track section of %d sleepers (docs/track.md)\n"
                "-box_lo 0,0,0\n-box_hi %.17g,%.17g,%.17g\n"
                "-track_sleepers %d\n-track_spacing %.17g\n-track_sleeper_size %.17g,%.17g,%.17g\n-track_sleeper_bottom %.17g\n"
                "-track_crest_halfwidth %.17g\n-track_crest_height %.17g\n-track_slope %.17g\n-input_file particles.txt\n%s",
                p.sleepers, p.length(), 2.0 * p.toe_halfwidth(), top, p.sleepers, p.spacing, p.sleeper_size.x(), p.sleeper_size.y(),
                p.sleeper_size.z(), p.sleeper_bottom, p.crest_halfwidth, p.crest_height, p.slope,
                so.periodic_x ? "# periodic ends along the track\n-domain_periodic x\n" : "");
  write(opts, buf);

  const double bed = p.bed_volume(so.fill_top);
  std::snprintf(buf, sizeof buf,
                "# Track section\n\n| quantity | value |\n|---|---|\n| sleepers | %d at %.4g m (x from 0 to %.6g m) |\n"
                "| sleeper (width x length x height) | %.4g x %.4g x %.4g m, underside at z = %.4g m |\n"
                "| crest | z = %.4g m, half-width %.4g m (shoulder %.4g m) |\n| slopes | %.4g horizontal per vertical, toe half-width %.4g m |\n"
                "| spheres | %zu, radius %.4g-%.4g m, seed %llu |\n| bed volume below z = %.4g m | %.6g m^3 |\n"
                "| solid fraction (loose) | %.4f |\n",
                p.sleepers, p.spacing, p.length(), p.sleeper_size.x(), p.sleeper_size.y(), p.sleeper_size.z(), p.sleeper_bottom,
                p.crest_height, p.crest_halfwidth, shoulder, p.slope, p.toe_halfwidth(), spheres.size(), so.r_min, so.r_max,
                (unsigned long long)so.seed, so.fill_top, bed, bed > 0 ? solid / bed : 0.0);
  write(report, buf);
  std::printf("ballast_track: %d sleepers, %zu spheres, bed %.6g m^3, loose solid fraction %.4f -> %s\n", p.sleepers, spheres.size(), bed,
              bed > 0 ? solid / bed : 0.0, opts.c_str());
  return 0;
}
