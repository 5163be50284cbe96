// Stone templates: building, scaling, saving and loading (see stone_template.hpp).
#include "dem/shapes/stone_template.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

namespace dem::shapes {

namespace {

constexpr const char* kMagic = "ballastdem-stone-template";

std::string one_line(const std::string& s) {
  std::string out = s;
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  const auto b = out.find_first_not_of(" \t"), e = out.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : out.substr(b, e - b + 1);
}

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

bool parse_double(const std::string& tok, double& x) {
  char* end = nullptr;
  x = std::strtod(tok.c_str(), &end);
  return !tok.empty() && end == tok.c_str() + tok.size() && std::isfinite(x);
}

bool parse_int(const std::string& tok, long& x) {
  char* end = nullptr;
  x = std::strtol(tok.c_str(), &end, 10);
  return !tok.empty() && end == tok.c_str() + tok.size();
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream ls(line);
  return {std::istream_iterator<std::string>(ls), std::istream_iterator<std::string>()};
}

}  // namespace

bool build_template(const TriangleMesh& mesh, const SphereFillOptions& fill, const std::string& name,
                    const std::string& source, StoneTemplate& tmpl, std::string& why, TriangleMesh* principal_mesh) {
  if (!validate_mesh(mesh, why)) return false;
  const MassProperties mp = mass_properties(mesh, 1.0);
  const TriangleMesh body = to_principal_frame(mesh, mp);
  const PrincipalDimensions dims = principal_dimensions(mesh, mp);
  SphereFill f;
  if (!fill_with_spheres(body, fill, f, why)) return false;
  tmpl = StoneTemplate();
  tmpl.name = one_line(name);
  tmpl.source = one_line(source);
  tmpl.volume = mp.volume;
  tmpl.area = mp.area;
  tmpl.sphericity = sphericity(mp.volume, mp.area);
  tmpl.L = dims.L;
  tmpl.I = dims.I;
  tmpl.S = dims.S;
  tmpl.shape_class = classify_stone(dims.L, dims.S, dims.I);
  tmpl.inertia_per_mass = mp.principal_moments / mp.mass;
  tmpl.spheres = f.spheres;
  tmpl.fill = fill;
  tmpl.dilation = f.dilation;
  tmpl.inscribed_volume = f.inscribed_volume;
  if (principal_mesh) *principal_mesh = body;
  return true;
}

StoneTemplate scaled_to_sieve_size(const StoneTemplate& tmpl, double sieve_size) {
  const double s = sieve_size / tmpl.I;
  StoneTemplate t = tmpl;
  t.volume *= s * s * s;
  t.area *= s * s;
  t.L *= s;
  t.I *= s;
  t.S *= s;
  t.inertia_per_mass *= s * s;
  for (Sphere& x : t.spheres) {
    x.centre *= s;
    x.radius *= s;
  }
  t.dilation *= s;
  t.inscribed_volume *= s * s * s;
  return t;
}

bool save_template(const std::string& path, const StoneTemplate& t, std::string& why) {
  std::ostringstream o;
  o << kMagic << ' ' << kStoneTemplateVersion << '\n'
    << "# Rigid clump template: spheres in the principal frame of the stone (origin at the centroid,\n"
    << "# axes along the principal axes of inertia, moments ascending). Volume, area and inertia are\n"
    << "# those of the true stone surface, not of the sphere union.\n"
    << "name " << one_line(t.name) << '\n'
    << "source " << one_line(t.source) << '\n'
    << "class " << stone_class_name(t.shape_class) << '\n'
    << "volume " << num(t.volume) << '\n'
    << "area " << num(t.area) << '\n'
    << "sphericity " << num(t.sphericity) << '\n'
    << "dimensions " << num(t.L) << ' ' << num(t.I) << ' ' << num(t.S) << '\n'
    << "inertia_per_mass " << num(t.inertia_per_mass[0]) << ' ' << num(t.inertia_per_mass[1]) << ' '
    << num(t.inertia_per_mass[2]) << '\n'
    << "# fill: spheres requested, div, overlap, r_min_fraction, match_volume, dilation, inscribed_volume\n"
    << "fill " << t.fill.spheres << ' ' << t.fill.div << ' ' << num(t.fill.overlap) << ' ' << num(t.fill.r_min_fraction)
    << ' ' << (t.fill.match_volume ? 1 : 0) << ' ' << num(t.dilation) << ' ' << num(t.inscribed_volume) << '\n'
    << "spheres " << t.spheres.size() << '\n';
  for (const Sphere& s : t.spheres)
    o << num(s.centre[0]) << ' ' << num(s.centre[1]) << ' ' << num(s.centre[2]) << ' ' << num(s.radius) << '\n';
  o << "end\n";
  std::ofstream f(path, std::ios::trunc);
  if (!f) {
    why = path + ": cannot open file for writing";
    return false;
  }
  f << o.str();
  f.close();
  if (!f) {
    why = path + ": write error";
    return false;
  }
  return true;
}

bool load_template(const std::string& path, StoneTemplate& t, std::string& why) {
  std::ifstream f(path);
  if (!f) {
    why = path + ": cannot open file";
    return false;
  }
  t = StoneTemplate();
  int line_no = 0;
  std::string line;
  auto fail = [&](const std::string& reason) {
    why = path + ": line " + std::to_string(line_no) + ": " + reason;
    return false;
  };
  // Next line that is neither blank nor a comment; false at the end of the file.
  auto next = [&](std::vector<std::string>& tok) {
    while (std::getline(f, line)) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      tok = split(line);
      if (!tok.empty() && tok[0][0] != '#') return true;
    }
    return false;
  };
  // tok = key and n numbers (a sphere line: n + 1 numbers, the first in the key's place).
  auto expect_numbers = [](const std::vector<std::string>& tok, std::size_t n, double* out) {
    if (tok.size() != n + 1) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (!parse_double(tok[i + 1], out[i])) return false;
    return true;
  };
  std::vector<std::string> tok;
  if (!next(tok)) return fail(std::string("file is empty; expected '") + kMagic + " " +
                              std::to_string(kStoneTemplateVersion) + "'");
  long version = 0;
  if (tok.size() != 2 || tok[0] != kMagic || !parse_int(tok[1], version))
    return fail(std::string("expected '") + kMagic + " <version>', found '" + one_line(line) + "'");
  if (version != kStoneTemplateVersion)
    return fail("template format version " + tok[1] + " is not supported (this build reads version " +
                std::to_string(kStoneTemplateVersion) + ")");
  static const char* keys[] = {"name", "source", "class", "volume", "area", "sphericity", "dimensions",
                               "inertia_per_mass", "fill"};
  std::map<std::string, int> seen;
  auto rest_of_line = [&](const std::string& key) {
    const std::string s = one_line(line);
    return s.size() > key.size() ? one_line(s.substr(key.size())) : std::string();
  };
  for (;;) {
    if (!next(tok)) return fail("file ends before 'spheres <n>'");
    const std::string& key = tok[0];
    if (key == "spheres") break;
    bool known = false;
    for (const char* k : keys) known = known || key == k;
    if (!known) return fail("unknown key '" + key + "'");
    if (seen.count(key)) return fail("'" + key + "' given twice (first on line " + std::to_string(seen[key]) + ")");
    seen[key] = line_no;
    const std::string found = "', found '" + one_line(line) + "'";
    double v[7];
    if (key == "name") {
      t.name = rest_of_line(key);
    } else if (key == "source") {
      t.source = rest_of_line(key);
    } else if (key == "class") {
      if (tok.size() != 2 || !parse_stone_class(tok[1], t.shape_class))
        return fail("expected 'class cubic|long|flat" + found);
    } else if (key == "volume" || key == "area" || key == "sphericity") {
      if (!expect_numbers(tok, 1, v) || !(v[0] > 0.0)) return fail("expected '" + key + " <positive number>" + found);
      (key == "volume" ? t.volume : key == "area" ? t.area : t.sphericity) = v[0];
    } else if (key == "dimensions") {
      if (!expect_numbers(tok, 3, v) || !(v[0] >= v[1] && v[1] >= v[2] && v[2] > 0.0))
        return fail("expected 'dimensions <L> <I> <S>' with L >= I >= S > 0" + found);
      t.L = v[0];
      t.I = v[1];
      t.S = v[2];
    } else if (key == "inertia_per_mass") {
      if (!expect_numbers(tok, 3, v) || !(v[0] > 0.0 && v[1] > 0.0 && v[2] > 0.0))
        return fail("expected 'inertia_per_mass <i0> <i1> <i2>' (positive)" + found);
      t.inertia_per_mass = Vec3(v[0], v[1], v[2]);
    } else if (key == "fill") {
      long n = 0, div = 0, match = 0;
      if (tok.size() != 8 || !parse_int(tok[1], n) || !parse_int(tok[2], div) || !parse_double(tok[3], v[0]) ||
          !parse_double(tok[4], v[1]) || !parse_int(tok[5], match) || !parse_double(tok[6], v[2]) ||
          !parse_double(tok[7], v[3]) || (match != 0 && match != 1))
        return fail("expected 'fill <N> <div> <overlap> <r_min_fraction> <0|1> <dilation> <inscribed_volume>" + found);
      t.fill.spheres = static_cast<int>(n);
      t.fill.div = static_cast<int>(div);
      t.fill.overlap = v[0];
      t.fill.r_min_fraction = v[1];
      t.fill.match_volume = match == 1;
      t.dilation = v[2];
      t.inscribed_volume = v[3];
    }
  }
  for (const char* k : keys)
    if (!seen.count(k)) return fail(std::string("'spheres' before the required key '") + k + "'");
  long n = 0;
  if (tok.size() != 2 || !parse_int(tok[1], n) || n < 1)
    return fail("expected 'spheres <n>' with n >= 1, found '" + one_line(line) + "'");
  t.spheres.resize(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) {
    if (!next(tok)) return fail("file ends after " + std::to_string(i) + " of " + std::to_string(n) + " spheres");
    double v[4];
    const bool first_ok = parse_double(tok[0], v[0]);
    if (!first_ok || !expect_numbers(tok, 3, v + 1) || !(v[3] > 0.0))
      return fail("expected sphere 'x y z r' with r > 0, found '" + one_line(line) + "'");
    t.spheres[i].centre = Vec3(v[0], v[1], v[2]);
    t.spheres[i].radius = v[3];
  }
  if (!next(tok)) return fail("file ends before 'end'");
  if (tok.size() != 1 || tok[0] != "end")
    return fail("expected 'end' after " + std::to_string(n) + " spheres, found '" + one_line(line) + "'");
  if (next(tok)) return fail("unexpected text after 'end': '" + one_line(line) + "'");
  return true;
}

}  // namespace dem::shapes
