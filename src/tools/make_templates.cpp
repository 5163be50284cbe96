// ballast_templates: generate synthetic ballast stone templates (spec §7, §8) and write each as a
// template file (stone_template.hpp format), an STL surface and a CSV row of its descriptors, so a
// user can inspect, plot (postproc/plot_templates.py) and reuse them; or build templates from
// laser-scanned STL files. Serial, no MPI: templates are prepared once, before any run.
//
//   ballast_templates [--out DIR] [--cubic N] [--long N] [--flat N] [--seed S] [--spheres N]
//                     [--div N] [--stl FILE ...]
#include "dem/shapes/stl.hpp"
#include "dem/shapes/stone_generator.hpp"
#include "dem/shapes/stone_template.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <vector>

using namespace dem::shapes;

namespace {

const char* class_name(StoneClass c) {
  switch (c) {
    case StoneClass::Cubic: return "cubic";
    case StoneClass::Long: return "long";
    default: return "flat";
  }
}

int usage(const char* why) {
  // why == nullptr: --help, the usage on stdout and exit 0 (tools behave like tools)
  std::FILE* out = why ? stderr : stdout;
  std::fprintf(out, "ballast_templates: %s\nusage: ballast_templates [--out DIR] [--cubic N] [--long N] [--flat N] "
                       "[--seed S] [--spheres N] [--div N] [--stl FILE ...]\n", why ? why : "generate stone templates: convex polyhedra filled with spheres (docs/stones.md)");
  return why ? 2 : 0;
}

bool emit(const std::string& dir, const StoneTemplate& t, const TriangleMesh& mesh, std::FILE* csv) {
  std::string why;
  if (!save_template(dir + "/" + t.name + ".tmpl", t, why) || !write_stl_binary(dir + "/" + t.name + ".stl", mesh, why)) {
    std::fprintf(stderr, "ballast_templates: %s\n", why.c_str());
    return false;
  }
  std::fprintf(csv, "%s,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%zu,%.6g,%.6g\n", t.name.c_str(), class_name(t.shape_class), t.L, t.I,
               t.S, t.sphericity, t.volume, t.area, t.spheres.size(), t.inscribed_volume / t.volume, t.dilation);
  std::printf("%-12s %-5s L:I:S = %.3f:%.3f:%.3f  psi %.3f  %zu spheres (inscribed fill %.1f %%)\n", t.name.c_str(),
              class_name(t.shape_class), t.L / t.I, 1.0, t.S / t.I, t.sphericity, t.spheres.size(),
              100.0 * t.inscribed_volume / t.volume);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "templates";
  int counts[3] = {3, 1, 1};
  unsigned long long seed = 1;
  SphereFillOptions fill;
  std::vector<std::string> stls;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") return usage(nullptr);
    auto value = [&](const char* name) -> const char* {
      if (k + 1 >= argc) { std::fprintf(stderr, "ballast_templates: %s needs a value\n", name); std::exit(2); }
      return argv[++k];
    };
    auto count = [&](const char* name) {
      const char* v = value(name);
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (*end || n < 0 || n > 100000) { std::fprintf(stderr, "ballast_templates: %s: bad count '%s'\n", name, v); std::exit(2); }
      return (int)n;
    };
    if (a == "--out") out = value("--out");
    else if (a == "--cubic") counts[0] = count("--cubic");
    else if (a == "--long") counts[1] = count("--long");
    else if (a == "--flat") counts[2] = count("--flat");
    else if (a == "--seed") seed = (unsigned long long)count("--seed");
    else if (a == "--spheres") fill.spheres = count("--spheres");
    else if (a == "--div") fill.div = count("--div");
    else if (a == "--stl") stls.push_back(value("--stl"));
    else return usage(("unknown argument '" + a + "'").c_str());
  }
  if (fill.spheres < 1) return usage("--spheres must be >= 1");
  mkdir(out.c_str(), 0755);
  std::FILE* csv = std::fopen((out + "/templates.csv").c_str(), "w");
  if (!csv) { std::fprintf(stderr, "ballast_templates: cannot write '%s/templates.csv'\n", out.c_str()); return 1; }
  std::fprintf(csv, "name,class,L,I,S,sphericity,volume,area,spheres,inscribed_fill,dilation\n");
  const StoneClass classes[3] = {StoneClass::Cubic, StoneClass::Long, StoneClass::Flat};
  int failed = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < counts[c]; ++k) {
      GeneratedStone g;
      std::string why;
      if (!generate_stone(classes[c], seed + (unsigned long long)k, g, why)) {
        std::fprintf(stderr, "ballast_templates: %s stone %d: %s\n", class_name(classes[c]), k, why.c_str());
        ++failed;
        continue;
      }
      StoneTemplate t;
      TriangleMesh principal;
      const std::string name = std::string(class_name(classes[c])) + "_" + std::to_string(k);
      if (!build_template(g.mesh, fill, name, "generated seed " + std::to_string(seed + k), t, why, &principal) ||
          !emit(out, t, principal, csv)) {
        std::fprintf(stderr, "ballast_templates: %s: %s\n", name.c_str(), why.c_str());
        ++failed;
      }
    }
  for (std::size_t k = 0; k < stls.size(); ++k) {
    TriangleMesh mesh, principal;
    StoneTemplate t;
    std::string why;
    const std::string name = "scan_" + std::to_string(k);
    if (!read_stl(stls[k], mesh, why) || !build_template(mesh, fill, name, stls[k], t, why, &principal) ||
        !emit(out, t, principal, csv)) {
      std::fprintf(stderr, "ballast_templates: %s\n", why.c_str());
      ++failed;
    }
  }
  std::fclose(csv);
  return failed ? 1 : 0;
}
