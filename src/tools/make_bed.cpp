// ballast_bed: bed preparation, step 1 (docs/stones.md): sample the gradation, insert the stones at
// random without overlap into the box (bed_insertion.hpp) and write the stone file the engine reads;
// the engine then settles the bed under gravity. Serial, no MPI: a bed is prepared once, before a run.
//
//   ballast_bed (--templates A,B,... | --template-dir DIR) (--mass KG | --bed-height H) [--out FILE]
//               [--box-lo X,Y,Z] [--box-hi X,Y,Z] [--fill-height H] [--density RHO] [--seed S]
//               [--gap G] [--smallest S] [--curve FILE] [--max-attempts N] [--pick round-robin|random]
//               [--report FILE] [--keep-out XLO,YLO,ZLO,XHI,YHI,ZHI ...]
// --keep-out (repeatable): a box no stone may enter, e.g. the sleeper and the space above it.
// Lengths in metres, or with the suffix mm (--gap 0.5mm).
#include "dem/shapes/bed_insertion.hpp"
#include "cli.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace dem::shapes;
namespace fs = std::filesystem;

namespace {

int usage(const char* why) {
  // why == nullptr: --help, the usage on stdout and exit 0 (tools behave like tools)
  std::FILE* out = why ? stderr : stdout;
  std::fprintf(out,
               "ballast_bed: %s\nusage: ballast_bed (--templates A,B,... | --template-dir DIR) (--mass KG | "
               "--bed-height H) [--out FILE] [--box-lo X,Y,Z] [--box-hi X,Y,Z] [--fill-height H] [--density RHO] "
               "[--seed S] [--gap G] [--smallest S] [--curve FILE] [--max-attempts N] [--pick round-robin|random] "
               "[--report FILE] [--keep-out XLO,YLO,ZLO,XHI,YHI,ZHI ...]\n(lengths in m, or with the suffix mm)\n",
               why ? why : "sample the gradation and insert the stones into the box (bed preparation, step 1; docs/stones.md)");
  return why ? 2 : 0;
}

[[noreturn]] void bad_value(const char* name, const std::string& v, const char* expected) {
  dem::cli::bad_value("ballast_bed", name, v, expected);
}

using dem::cli::parse_length;
using dem::cli::split_commas;

bool parse_number(const std::string& t, double& x) {
  char* end = nullptr;
  x = std::strtod(t.c_str(), &end);
  return !t.empty() && end == t.c_str() + t.size() && std::isfinite(x);
}

// The template path as the stone file must name it: relative to the stone file's directory.
std::string path_from(const std::string& stone_file, const std::string& tmpl) {
  if (fs::path(tmpl).is_absolute()) return tmpl;
  std::error_code ec;
  const fs::path t = fs::weakly_canonical(fs::absolute(tmpl), ec);
  if (ec) return fs::absolute(tmpl).lexically_normal().string();
  const fs::path dir = fs::weakly_canonical(fs::absolute(stone_file).parent_path(), ec);
  if (ec) return t.string();
  const fs::path rel = t.lexically_relative(dir);
  return rel.empty() ? t.string() : rel.string();
}

}  // namespace

int main(int argc, char** argv) {
  BedInsertionOptions opt;
  std::string out = "stones.txt", dir, curve_file, report;
  std::vector<std::string> template_paths;
  bool have_mass = false, have_height = false, have_list = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") return usage(nullptr);
    auto value = [&](const char* name) -> std::string {
      if (k + 1 >= argc) { std::fprintf(stderr, "ballast_bed: %s needs a value\n", name); std::exit(2); }
      return argv[++k];
    };
    auto length = [&](const char* name, bool positive) {
      const std::string v = value(name);
      double x;
      if (!parse_length(v, x) || x < 0.0 || (positive && x == 0.0))
        bad_value(name, v, positive ? "a length > 0, in m or with the suffix mm" : "a length >= 0, in m or with the suffix mm");
      return x;
    };
    auto point = [&](const char* name) {
      const std::string v = value(name);
      const std::vector<std::string> p = split_commas(v);
      dem::Vec3 x;
      if (p.size() != 3) bad_value(name, v, "x,y,z in m");
      for (int i = 0; i < 3; ++i)
        if (!parse_length(p[i], x[i])) bad_value(name, v, "x,y,z in m");
      return x;
    };
    auto positive = [&](const char* name, const char* what) {
      const std::string v = value(name);
      double x;
      if (!parse_number(v, x) || !(x > 0.0)) bad_value(name, v, what);
      return x;
    };
    auto count = [&](const char* name, long lo, long hi) {
      const std::string v = value(name);
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < lo || n > hi) bad_value(name, v, "an integer in range");
      return n;
    };
    if (a == "--templates") {
      for (const std::string& p : split_commas(value("--templates"))) {
        if (p.empty()) bad_value("--templates", argv[k], "comma-separated template files");
        template_paths.push_back(p);
      }
      have_list = true;
    } else if (a == "--template-dir") dir = value("--template-dir");
    else if (a == "--out") out = value("--out");
    else if (a == "--box-lo") opt.lo = point("--box-lo");
    else if (a == "--box-hi") opt.hi = point("--box-hi");
    else if (a == "--fill-height") opt.fill_height = length("--fill-height", true);
    else if (a == "--mass") { opt.target_mass = positive("--mass", "a mass > 0 in kg"); have_mass = true; }
    else if (a == "--bed-height") { opt.bed_height = length("--bed-height", true); have_height = true; }
    else if (a == "--density") opt.density = positive("--density", "a density > 0 in kg/m^3");
    else if (a == "--seed") {
      const std::string v = value("--seed");
      char* end = nullptr;
      const unsigned long long s = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end || v[0] == '-') bad_value("--seed", v, "an unsigned integer");
      opt.seed = s;
    } else if (a == "--gap") opt.gap = length("--gap", false);
    else if (a == "--smallest") opt.smallest = length("--smallest", true);
    else if (a == "--curve") curve_file = value("--curve");
    else if (a == "--max-attempts") opt.max_attempts_per_stone = (int)count("--max-attempts", 1, 100000000);
    else if (a == "--pick") {
      const std::string v = value("--pick");
      if (v == "round-robin") opt.choice = TemplateChoice::RoundRobin;
      else if (v == "random") opt.choice = TemplateChoice::Random;
      else bad_value("--pick", v, "round-robin or random");
    } else if (a == "--report") report = value("--report");
    else if (a == "--keep-out") {
      const std::string v = value("--keep-out");
      const std::vector<std::string> p = split_commas(v);
      KeepOutBox box;
      if (p.size() != 6) bad_value("--keep-out", v, "xlo,ylo,zlo,xhi,yhi,zhi in m");
      for (int i = 0; i < 6; ++i)
        if (!parse_length(p[i], i < 3 ? box.lo[i] : box.hi[i - 3])) bad_value("--keep-out", v, "xlo,ylo,zlo,xhi,yhi,zhi in m");
      opt.keep_out.push_back(box);
    }
    else return usage(("unknown argument '" + a + "'").c_str());
  }
  if (have_list == !dir.empty()) return usage("give either --templates or --template-dir");
  if (have_mass == have_height) return usage("give either --mass or --bed-height");
  if (!dir.empty()) {
    // ballast_templates writes *.tmpl; *.txt is accepted too. Sorted by name: a stable index order.
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path p = it->path();
      if (it->is_regular_file() && (p.extension() == ".tmpl" || p.extension() == ".txt")) template_paths.push_back(p.string());
    }
    if (ec) { std::fprintf(stderr, "ballast_bed: --template-dir '%s': %s\n", dir.c_str(), ec.message().c_str()); return 1; }
    std::sort(template_paths.begin(), template_paths.end());
    if (template_paths.empty()) {
      std::fprintf(stderr, "ballast_bed: --template-dir '%s': no *.tmpl or *.txt template files\n", dir.c_str());
      return 1;
    }
  }
  std::vector<StoneTemplate> templates(template_paths.size());
  int classes[3] = {0, 0, 0};
  for (std::size_t i = 0; i < template_paths.size(); ++i) {
    std::string why;
    if (!load_template(template_paths[i], templates[i], why)) { std::fprintf(stderr, "ballast_bed: %s\n", why.c_str()); return 1; }
    ++classes[(int)templates[i].shape_class];
  }
  SieveCurve curve = SieveCurve::tbt2140_special_mid_band();
  if (!curve_file.empty()) {
    std::string why;
    if (!read_sieve_curve(curve_file, curve, why)) { std::fprintf(stderr, "ballast_bed: %s\n", why.c_str()); return 1; }
  }

  const auto t0 = std::chrono::steady_clock::now();
  const BedInsertionResult r = insert_bed(templates, curve, opt);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok) { std::fprintf(stderr, "ballast_bed: %s\n", r.error.c_str()); return 1; }
  std::string failure;
  const bool acceptable = insertion_acceptable(r, failure);

  if (!report.empty()) {
    std::ofstream f(report, std::ios::trunc);
    f << format_bed_report(r, opt);
    if (!f) { std::fprintf(stderr, "ballast_bed: %s: cannot write the report\n", report.c_str()); return 1; }
  }
  for (const std::string& n : r.notes) std::printf("note: %s\n", n.c_str());
  std::printf("ballast_bed: %zu stones placed (%zu not placed), %.3f kg of %.3f kg sampled (target %.3f kg), from %zu "
              "templates (%d cubic, %d long, %d flat), in the column %.3g x %.3g x %.3g m in %.2f s (%.1f attempts per "
              "stone, %zu pebbles); loose porosity %.4f, top of the stones at %.4f m; sampled curve max deviation "
              "%.2f pp from the truncated target (placed stones: %.2f pp), 31.5-50 mm share %.1f %%; seed %llu.\n",
              r.placed, r.failed, r.mass_placed, r.mass_sampled, r.mass_target, templates.size(), classes[0],
              classes[1], classes[2], r.column_hi[0] - r.column_lo[0], r.column_hi[1] - r.column_lo[1],
              r.column_hi[2] - r.column_lo[2], seconds,
              (double)r.attempts / (double)std::max<std::size_t>(1, r.placed + r.failed), r.pebbles, r.porosity, r.top,
              r.sampled_report.max_abs_deviation, r.placed_report.max_abs_deviation,
              r.placed_report.main_band_sampled, (unsigned long long)opt.seed);
  if (!acceptable) {
    // No stone file: a bed that silently lacks part of its gradation must not reach a run.
    std::fprintf(stderr, "ballast_bed: %s; '%s' not written\n", failure.c_str(), out.c_str());
    return 1;
  }

  StoneFile file;
  file.density = opt.density;
  file.stones = r.stones;
  for (const std::string& p : template_paths) file.templates.push_back(path_from(out, p));
  std::string comment = "written by ballast_bed: random non-overlapping insertion (docs/stones.md), not settled\n";
  comment += "curve " + curve.name + "; seed " + std::to_string(opt.seed) + "; " + std::to_string(r.placed) + " stones";
  char buf[200];
  std::snprintf(buf, sizeof buf, ", %.6g kg; column %.6g, %.6g, %.6g .. %.6g, %.6g, %.6g m; gap %.6g m", r.mass_placed,
                r.column_lo[0], r.column_lo[1], r.column_lo[2], r.column_hi[0], r.column_hi[1], r.column_hi[2], opt.gap);
  comment += buf;
  std::string why;
  if (!write_stone_file(out, file, why, comment)) { std::fprintf(stderr, "ballast_bed: %s\n", why.c_str()); return 1; }
  std::printf("wrote %s%s%s\n", out.c_str(), report.empty() ? "" : " and ", report.c_str());
  return 0;
}
