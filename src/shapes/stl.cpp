// STL reader (ASCII and binary, with vertex welding) and binary writer (see stl.hpp).
#include "dem/shapes/stl.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_map>
#include <vector>

namespace dem::shapes {

namespace {

constexpr std::size_t kBinaryHeader = 80, kBinaryPrefix = 84, kBinaryRecord = 50;

std::uint32_t get_u32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

float get_f32(const unsigned char* p) {
  const std::uint32_t u = get_u32(p);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

void put_u32(std::string& out, std::uint32_t u) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xffu));
}

void put_f32(std::string& out, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  put_u32(out, u);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool starts_with_solid(const std::string& bytes) {
  std::size_t i = 0;
  while (i < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[i]))) ++i;
  return bytes.size() - i >= 5 && lower(bytes.substr(i, 5)) == "solid";
}

/// Triangle soup: three corners per facet, before welding.
using Soup = std::vector<std::array<Vec3, 3>>;

bool parse_binary(const std::string& bytes, Soup& soup, StlReadInfo& info, std::string& why) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::uint32_t n = get_u32(p + kBinaryHeader);
  const std::size_t expected = kBinaryPrefix + kBinaryRecord * std::size_t(n);
  if (bytes.size() < expected) {
    why = "binary STL truncated: header says " + std::to_string(n) + " triangles, file holds " +
          std::to_string((bytes.size() - kBinaryPrefix) / kBinaryRecord);
    return false;
  }
  if (bytes.size() > expected) {
    why = "binary STL has " + std::to_string(bytes.size() - expected) + " bytes after the " + std::to_string(n) +
          " triangles its header announces";
    return false;
  }
  info.binary = true;
  info.header.assign(bytes.data(), std::find(bytes.data(), bytes.data() + kBinaryHeader, '\0'));
  soup.resize(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    const unsigned char* r = p + kBinaryPrefix + kBinaryRecord * std::size_t(k) + 12;  // skip the normal
    for (int v = 0; v < 3; ++v)
      for (int c = 0; c < 3; ++c) {
        const float x = get_f32(r + 12 * v + 4 * c);
        if (!std::isfinite(x)) {
          why = "binary STL triangle " + std::to_string(k) + ": coordinate is not finite";
          return false;
        }
        soup[k][v][c] = x;
      }
  }
  return true;
}

/// Line-oriented ASCII parser: a small state machine over the keywords, so that every error can
/// name the line and what was expected there.
bool parse_ascii(const std::string& bytes, Soup& soup, StlReadInfo& info, std::string& why) {
  enum class Want { Solid, FacetOrEnd, OuterLoop, Vertex, EndLoop, EndFacet };
  Want want = Want::Solid;
  int corner = 0, line_no = 0;
  std::array<Vec3, 3> tri;
  std::istringstream in(bytes);
  std::string line;
  auto fail = [&](const char* expected, const std::string& found) {
    why = "line " + std::to_string(line_no) + ": expected '" + expected + "', found '" + found + "'";
    return false;
  };
  auto number = [](const std::string& tok, double& x) {
    char* end = nullptr;
    x = std::strtod(tok.c_str(), &end);
    return !tok.empty() && end == tok.c_str() + tok.size() && std::isfinite(x);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::vector<std::string> tok{std::istream_iterator<std::string>(ls), std::istream_iterator<std::string>()};
    if (tok.empty()) continue;
    std::string trimmed = line.substr(line.find_first_not_of(" \t"));
    const std::string k0 = lower(tok[0]);
    switch (want) {
      case Want::Solid:
        if (k0 != "solid") return fail("solid name", trimmed);
        if (info.header.empty() && tok.size() > 1) info.header = trimmed.substr(trimmed.find_first_of(" \t") + 1);
        want = Want::FacetOrEnd;
        break;
      case Want::FacetOrEnd:
        if (k0 == "endsolid") {
          want = Want::Solid;
          break;
        }
        if (k0 != "facet" || tok.size() != 5 || lower(tok[1]) != "normal") return fail("facet normal nx ny nz", trimmed);
        for (int c = 0; c < 3; ++c) {
          double x;
          if (!number(tok[2 + c], x)) return fail("facet normal nx ny nz", trimmed);
        }
        want = Want::OuterLoop;
        break;
      case Want::OuterLoop:
        if (tok.size() != 2 || k0 != "outer" || lower(tok[1]) != "loop") return fail("outer loop", trimmed);
        want = Want::Vertex;
        corner = 0;
        break;
      case Want::Vertex: {
        if (k0 != "vertex" || tok.size() != 4) return fail("vertex x y z", trimmed);
        for (int c = 0; c < 3; ++c)
          if (!number(tok[1 + c], tri[corner][c])) return fail("vertex x y z", trimmed);
        if (++corner == 3) want = Want::EndLoop;
        break;
      }
      case Want::EndLoop:
        if (tok.size() != 1 || k0 != "endloop") return fail("endloop", trimmed);
        want = Want::EndFacet;
        break;
      case Want::EndFacet:
        if (tok.size() != 1 || k0 != "endfacet") return fail("endfacet", trimmed);
        soup.push_back(tri);
        want = Want::FacetOrEnd;
        break;
    }
  }
  if (want != Want::Solid) {
    static const char* names[] = {"solid name", "endsolid", "outer loop", "vertex x y z", "endloop", "endfacet"};
    why = "line " + std::to_string(line_no) + ": file ends early; expected '" + names[static_cast<int>(want)] + "'";
    return false;
  }
  return true;
}

/// Weld corners closer than `tol` (absolute) into one vertex, in order of first appearance: a hash
/// grid of cell size tol, searched over the 27 cells around each corner.
void weld(const Soup& soup, double tol, TriangleMesh& mesh, StlReadInfo& info) {
  mesh.vertices.clear();
  mesh.triangles.clear();
  struct Cell {
    std::int64_t i, j, k;
    bool operator==(const Cell& o) const { return i == o.i && j == o.j && k == o.k; }
  };
  struct CellHash {
    std::size_t operator()(const Cell& c) const {
      std::uint64_t h = std::uint64_t(c.i) * 0x9E3779B97F4A7C15ull ^ std::uint64_t(c.j) * 0xC2B2AE3D27D4EB4Full ^
                        std::uint64_t(c.k) * 0x165667B19E3779F9ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
  const double cell = tol > 0.0 ? tol : 1.0;
  auto cell_of = [&](const Vec3& p) {
    return Cell{static_cast<std::int64_t>(std::floor(p[0] / cell)), static_cast<std::int64_t>(std::floor(p[1] / cell)),
                static_cast<std::int64_t>(std::floor(p[2] / cell))};
  };
  auto index_of = [&](const Vec3& p) {
    const Cell c = cell_of(p);
    int best = -1;
    for (std::int64_t di = -1; di <= 1; ++di)
      for (std::int64_t dj = -1; dj <= 1; ++dj)
        for (std::int64_t dk = -1; dk <= 1; ++dk) {
          auto it = grid.find(Cell{c.i + di, c.j + dj, c.k + dk});
          if (it == grid.end()) continue;
          for (int v : it->second)
            if ((mesh.vertices[v] - p).norm() <= tol && (best < 0 || v < best)) best = v;
        }
    if (best >= 0) return best;
    mesh.vertices.push_back(p);
    const int v = static_cast<int>(mesh.vertices.size()) - 1;
    grid[c].push_back(v);
    return v;
  };
  for (const auto& t : soup) {
    const std::array<int, 3> idx = {index_of(t[0]), index_of(t[1]), index_of(t[2])};
    if (idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2]) {
      ++info.facets_collapsed;  // a sliver thinner than the tolerance: it has no area to keep
      continue;
    }
    mesh.triangles.push_back(idx);
  }
}

}  // namespace

bool read_stl(const std::string& path, TriangleMesh& mesh, std::string& error, const StlReadOptions& options,
              StlReadInfo* info_out) {
  StlReadInfo info;
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot open file";
    return false;
  }
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) {
    error = path + ": read error";
    return false;
  }
  Soup soup;
  std::string why;
  bool ok;
  const bool binary_size_matches =
      bytes.size() >= kBinaryPrefix &&
      bytes.size() == kBinaryPrefix + kBinaryRecord * std::size_t(get_u32(reinterpret_cast<const unsigned char*>(
                                                          bytes.data()) + kBinaryHeader));
  if (binary_size_matches) {
    ok = parse_binary(bytes, soup, info, why);
  } else if (starts_with_solid(bytes) && bytes.find('\0') == std::string::npos) {
    // ASCII STL never holds a NUL byte; a binary one almost always does (zero attributes), which
    // tells a truncated binary file whose header begins with "solid" from a text file.
    ok = parse_ascii(bytes, soup, info, why);
  } else if (bytes.size() < kBinaryPrefix) {
    why = "not an STL file: " + std::to_string(bytes.size()) +
          " bytes is shorter than a binary STL header and the text does not begin with 'solid'";
    ok = false;
  } else {
    ok = parse_binary(bytes, soup, info, why);  // reports the size mismatch
  }
  if (ok && soup.empty()) {
    why = "STL file holds no triangles";
    ok = false;
  }
  if (!ok) {
    error = path + ": " + why;
    return false;
  }
  info.facets_read = soup.size();
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const auto& t : soup)
    for (const Vec3& v : t) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  weld(soup, options.weld_tolerance * (hi - lo).norm(), mesh, info);
  if (options.validate && !validate_mesh(mesh, why)) {
    error = path + ": " + why;
    return false;
  }
  if (info_out) *info_out = info;
  return true;
}

bool write_stl_binary(const std::string& path, const TriangleMesh& mesh, std::string& error, const std::string& header) {
  std::string h = starts_with_solid(header) ? "binary " + header : header;
  h.resize(kBinaryHeader, '\0');
  std::string out = h;
  out.reserve(kBinaryPrefix + kBinaryRecord * mesh.triangles.size());
  put_u32(out, static_cast<std::uint32_t>(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    Vec3 n = (b - a).cross(c - a);
    if (n.norm() > 0.0) n.normalize();
    for (int i = 0; i < 3; ++i) put_f32(out, static_cast<float>(n[i]));
    for (const Vec3* v : {&a, &b, &c})
      for (int i = 0; i < 3; ++i) put_f32(out, static_cast<float>((*v)[i]));
    out.push_back('\0');
    out.push_back('\0');
  }
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) {
    error = path + ": cannot open file for writing";
    return false;
  }
  f.write(out.data(), static_cast<std::streamsize>(out.size()));
  f.close();
  if (!f) {
    error = path + ": write error";
    return false;
  }
  return true;
}

}  // namespace dem::shapes
