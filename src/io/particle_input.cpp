#include "dem/io/particle_input.hpp"

#include "dem/core/counter_random.hpp"

#include "dem/core/clump_shapes.hpp"
#include "dem/parallel/exchange.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>

namespace dem::io {

namespace {

/// The blank-separated numbers of a data line (a '#' ends it) into v[0..max): their count, or -1 if
/// a token is not a finite-range number or there are more than `max`.
int parse_numbers(const std::string& text, double* v, int max) {
  int nv = 0;
  const char* c = text.c_str();
  char* endp = nullptr;
  while (true) {
    while (*c == ' ' || *c == '\t' || *c == '\r') ++c;
    if (*c == '\0' || *c == '#') return nv;
    if (nv == max) return -1;
    errno = 0;
    v[nv] = std::strtod(c, &endp);
    if (endp == c || errno == ERANGE || !(*endp == '\0' || *endp == ' ' || *endp == '\t' || *endp == '\r' || *endp == '#')) return -1;
    ++nv;
    c = endp;
  }
}

/// A number as the user wrote it (shortest form that reads back, e.g. "3", "0.5", "1.0000002").
std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

/// A tag column's value: an integer in [0, 2^52) (exact as a double).
bool tag_value(double v, std::int64_t& tag) {
  if (!(v >= 0.0 && v < 4503599627370496.0) || v != std::floor(v)) return false;
  tag = (std::int64_t)v;
  return true;
}

/// Make a rank-local error collective: the error with the smallest line number wins and its
/// message is raised on every rank.
PetscErrorCode raise_first_error(MPI_Comm comm, long long line, const std::string& msg) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  struct { long long line; int rank; } mine{line < 0 ? (long long)9e18 : line, rank}, first;
  // MINLOC needs a (value, int) pair type; emulate with two reductions.
  long long minline;
  PetscCallMPI(MPI_Allreduce(&mine.line, &minline, 1, MPI_LONG_LONG, MPI_MIN, comm));
  if (minline == (long long)9e18) PetscFunctionReturn(PETSC_SUCCESS);
  int cand = (mine.line == minline) ? rank : 1 << 30;
  PetscCallMPI(MPI_Allreduce(&cand, &first.rank, 1, MPI_INT, MPI_MIN, comm));
  char buf[1024] = {0};
  if (rank == first.rank) std::snprintf(buf, sizeof buf, "%s", msg.c_str());
  PetscCallMPI(MPI_Bcast(buf, sizeof buf, MPI_CHAR, first.rank, comm));
  SETERRQ(comm, PETSC_ERR_FILE_UNEXPECTED, "%s", buf);
}

/// This rank's share of the lines of bytes [data_begin, fsize) of `path`: the byte range split
/// evenly over the ranks and moved to line starts (a line belongs to the rank whose range holds
/// its first byte).
PetscErrorCode read_line_range(MPI_Comm comm, const std::string& path, long long fsize, long long data_begin,
                               std::string& chunk) {
  PetscFunctionBeginUser;
  int rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const long long span = fsize - data_begin;
  const long long begin0 = data_begin + span * rank / size, end0 = data_begin + span * (rank + 1) / size;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  DEM_CHECK_COLLECTIVE(f != nullptr, comm, "cannot open '%s': %s", path.c_str(), std::strerror(errno));
  auto line_start_at_or_after = [&](long long pos) -> long long {
    if (pos == data_begin) return data_begin;
    if (pos >= fsize) return fsize;
    std::fseek(f, pos - 1, SEEK_SET);
    int ch;
    long long p = pos - 1;
    while ((ch = std::fgetc(f)) != EOF) {
      ++p;
      if (ch == '\n') return p;
    }
    return fsize;
  };
  const long long begin = line_start_at_or_after(begin0), end = line_start_at_or_after(end0);
  chunk.assign((std::size_t)(end - begin), '\0');
  std::fseek(f, begin, SEEK_SET);
  const std::size_t got = chunk.empty() ? 0 : std::fread(&chunk[0], 1, chunk.size(), f);
  std::fclose(f);
  PetscCheck(got == chunk.size(), PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "Short read of '%s'", path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// Every id once over all ranks: ids are routed to rank id % size and checked there.
PetscErrorCode check_unique_ids(MPI_Comm comm, const std::vector<GlobalId>& mine, const char* option, const std::string& path) {
  PetscFunctionBeginUser;
  int size;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  std::vector<std::vector<char>> send(size), r2;
  for (GlobalId id : mine) {
    auto& buf = send[(std::size_t)(id % size)];
    const std::size_t off = buf.size();
    buf.resize(off + sizeof(GlobalId));
    std::memcpy(buf.data() + off, &id, sizeof(GlobalId));
  }
  PetscCall(par::exchange_all(comm, send, r2, 200));
  std::vector<GlobalId> ids;
  for (auto& buf : r2)
    for (std::size_t k = 0; k + sizeof(GlobalId) <= buf.size(); k += sizeof(GlobalId)) {
      GlobalId id;
      std::memcpy(&id, buf.data() + k, sizeof id);
      ids.push_back(id);
    }
  std::sort(ids.begin(), ids.end());
  long long dup = -1;
  for (std::size_t k = 1; k < ids.size(); ++k)
    if (ids[k] == ids[k - 1]) { dup = ids[k]; break; }
  long long dup_any = -1;
  PetscCallMPI(MPI_Allreduce(&dup, &dup_any, 1, MPI_LONG_LONG, MPI_MAX, comm));
  DEM_CHECK_COLLECTIVE(dup_any < 0, comm, "Option %s: '%s' has duplicate body id %lld", option, path.c_str(), dup_any);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace

PetscErrorCode read_particle_file(MPI_Comm comm, const std::string& path, std::vector<BodySeed>& out) {
  PetscFunctionBeginUser;
  int rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  out.clear();
  long long fsize = -1;
  if (rank == 0) {
    struct stat st;
    if (stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) fsize = (long long)st.st_size;
  }
  PetscCallMPI(MPI_Bcast(&fsize, 1, MPI_LONG_LONG, 0, comm));
  DEM_CHECK_COLLECTIVE(fsize >= 0, comm, "Option -input_file: cannot open '%s' (missing or not a regular file)", path.c_str());
  DEM_CHECK_COLLECTIVE(fsize > 0, comm, "Option -input_file: '%s' is empty", path.c_str());

  std::string chunk;
  PetscCall(read_line_range(comm, path, fsize, 0, chunk));

  // Pass 1: count lines and data lines, for global line numbers and default ids.
  long long nlines = 0, ndata = 0;
  {
    std::size_t p = 0;
    while (p < chunk.size()) {
      std::size_t e = chunk.find('\n', p);
      if (e == std::string::npos) e = chunk.size();
      std::size_t q = p;
      while (q < e && (chunk[q] == ' ' || chunk[q] == '\t' || chunk[q] == '\r')) ++q;
      ++nlines;
      if (q < e && chunk[q] != '#') ++ndata;
      p = e + 1;
    }
  }
  long long line0 = 0, data0 = 0;
  PetscCallMPI(MPI_Exscan(&nlines, &line0, 1, MPI_LONG_LONG, MPI_SUM, comm));
  PetscCallMPI(MPI_Exscan(&ndata, &data0, 1, MPI_LONG_LONG, MPI_SUM, comm));
  if (rank == 0) line0 = data0 = 0;
  long long total = 0;
  PetscCallMPI(MPI_Allreduce(&ndata, &total, 1, MPI_LONG_LONG, MPI_SUM, comm));
  DEM_CHECK_COLLECTIVE(total > 0, comm, "Option -input_file: '%s' has no data lines (only comments or blanks)", path.c_str());

  // Pass 2: parse.
  long long err_line = -1;
  std::string err;
  int ncols_file = 0;
  {
    std::size_t p = 0;
    long long line = line0, data = data0;
    out.reserve((std::size_t)ndata);
    int& ncols_seen = ncols_file;
    while (p < chunk.size() && err_line < 0) {
      std::size_t e = chunk.find('\n', p);
      if (e == std::string::npos) e = chunk.size();
      ++line;
      std::string text = chunk.substr(p, e - p);
      p = e + 1;
      const std::size_t first = text.find_first_not_of(" \t\r");
      if (first == std::string::npos || text[first] == '#') continue;
      ++data;
      double v[10];
      const int nv = parse_numbers(text, v, 10);
      if (nv < 0 || (nv != 4 && nv != 5 && nv != 6 && nv != 7 && nv != 8 && nv != 9) || (ncols_seen && nv != ncols_seen)) {
        err_line = line;
        err = path + ":" + std::to_string(line) + ": malformed line '" + text.substr(0, 120) +
              "' (expected 'x y z r', 'id x y z r', 'x y z r vx vy vz' or 'id x y z r vx vy vz', the last two optionally "
              "followed by a tag, every line alike)";
        break;
      }
      ncols_seen = nv;
      BodySeed b;
      const bool with_tag = nv == 6 || nv == 9;
      if (with_tag && !tag_value(v[nv - 1], b.tag)) {
        err_line = line;
        err = path + ":" + std::to_string(line) + ": tag " + number_text(v[nv - 1]) + " is not an integer in [0, 2^52)";
        break;
      }
      const bool with_id = nv == 5 || nv == 8 || with_tag;
      const int o = with_id ? 1 : 0;
      if (with_id) {
        if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 9.0e15) {
          err_line = line;
          err = path + ":" + std::to_string(line) + ": id " + std::to_string(v[0]) + " is not a positive integer";
          break;
        }
        b.id = (GlobalId)v[0];
      } else {
        b.id = data;
      }
      b.x = Vec3(v[o], v[o + 1], v[o + 2]);
      b.radius = v[o + 3];
      b.v = nv >= 7 + o ? Vec3(v[o + 4], v[o + 5], v[o + 6]) : Vec3::Zero();
      bool finite = std::isfinite(b.x.x()) && std::isfinite(b.x.y()) && std::isfinite(b.x.z()) && std::isfinite(b.radius) && std::isfinite(b.v.squaredNorm());
      if (!finite || !(b.radius > 0)) {
        err_line = line;
        char msg[512];
        std::snprintf(msg, sizeof msg, "%s:%lld: radius must be positive and coordinates finite, got x=(%g %g %g) r=%g",
                      path.c_str(), line, b.x.x(), b.x.y(), b.x.z(), b.radius);
        err = msg;
        break;
      }
      out.push_back(b);
    }
  }
  PetscCall(raise_first_error(comm, err_line, err));
  // Every line alike across ranks too (each rank checked its own chunk).
  {
    int cols = out.empty() ? 0 : (int)ncols_file, lo = 0, hi = 0, cmin = cols == 0 ? 1 << 20 : cols;
    PetscCallMPI(MPI_Allreduce(&cmin, &lo, 1, MPI_INT, MPI_MIN, comm));
    PetscCallMPI(MPI_Allreduce(&cols, &hi, 1, MPI_INT, MPI_MAX, comm));
    DEM_CHECK_COLLECTIVE(lo == hi || hi == 0, comm, "Option -input_file: '%s' mixes lines of %d and %d columns", path.c_str(), lo, hi);
  }

  {
    std::vector<GlobalId> ids(out.size());
    for (std::size_t k = 0; k < out.size(); ++k) ids[k] = out[k].id;
    PetscCall(check_unique_ids(comm, ids, "-input_file", path));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode read_stone_file(MPI_Comm comm, const std::string& path, StoneFileHeader& header, std::vector<BodySeed>& out) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  out.clear();
  header = StoneFileHeader{};
  // Rank 0 parses the header (a few lines) and finds where the stone lines start.
  long long meta[3] = {-1, 0, 0};  // file size, data offset, header line count
  std::string head_err, templates_joined;
  double density = 0.0;
  long long count = -1;
  if (rank == 0) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    struct stat st;
    if (f && stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      meta[0] = (long long)st.st_size;
      const std::string dir = path.find('/') == std::string::npos ? std::string() : path.substr(0, path.rfind('/') + 1);
      char buf[4096];
      long long line = 0;
      bool magic = false;
      while (std::fgets(buf, sizeof buf, f)) {
        ++line;
        std::string t(buf);
        while (!t.empty() && (t.back() == '\n' || t.back() == '\r' || t.back() == ' ' || t.back() == '\t')) t.pop_back();
        const std::size_t b = t.find_first_not_of(" \t");
        if (b == std::string::npos || t[b] == '#') continue;
        t = t.substr(b);
        const std::string at = path + ":" + std::to_string(line) + ": ";
        if (!magic) {
          if (t != "ballastdem-stones 1") { head_err = at + "expected 'ballastdem-stones 1', found '" + t.substr(0, 80) + "'"; break; }
          magic = true;
        } else if (t.rfind("template ", 0) == 0) {
          std::string tp = t.substr(9);
          tp = tp.substr(tp.find_first_not_of(" \t"));
          if (!tp.empty() && tp[0] != '/') tp = dir + tp;
          templates_joined += tp + "\n";
        } else if (t.rfind("density ", 0) == 0) {
          char* e = nullptr;
          density = std::strtod(t.c_str() + 8, &e);
          if (!(density > 0.0) || !std::isfinite(density)) { head_err = at + "density must be a positive number, found '" + t + "'"; break; }
        } else if (t.rfind("stones ", 0) == 0) {
          char* e = nullptr;
          count = std::strtoll(t.c_str() + 7, &e, 10);
          if (count <= 0) { head_err = at + "expected 'stones <n>' with n > 0, found '" + t + "'"; break; }
          meta[1] = (long long)std::ftell(f);
          meta[2] = line;
          break;
        } else {
          head_err = at + "unknown header line '" + t.substr(0, 80) + "' (expected template, density or stones)";
          break;
        }
      }
      if (head_err.empty() && count < 0) head_err = path + ": no 'stones <n>' line";
      if (head_err.empty() && templates_joined.empty()) head_err = path + ": no 'template <path>' line";
      if (head_err.empty() && density == 0.0) head_err = path + ": no 'density <kg/m^3>' line";
    }
    if (f) std::fclose(f);
  }
  PetscCallMPI(MPI_Bcast(meta, 3, MPI_LONG_LONG, 0, comm));
  DEM_CHECK_COLLECTIVE(meta[0] >= 0, comm, "Option -input_stones: cannot open '%s' (missing or not a regular file)", path.c_str());
  {
    char msg[1024] = {0};
    if (rank == 0) std::snprintf(msg, sizeof msg, "%s", head_err.c_str());
    PetscCallMPI(MPI_Bcast(msg, sizeof msg, MPI_CHAR, 0, comm));
    DEM_CHECK_COLLECTIVE(msg[0] == '\0', comm, "Option -input_stones: %s", msg);
  }
  {
    long long len = (long long)templates_joined.size();
    PetscCallMPI(MPI_Bcast(&len, 1, MPI_LONG_LONG, 0, comm));
    templates_joined.resize((std::size_t)len);
    PetscCallMPI(MPI_Bcast(&templates_joined[0], (int)len, MPI_CHAR, 0, comm));
    PetscCallMPI(MPI_Bcast(&density, 1, MPI_DOUBLE, 0, comm));
    PetscCallMPI(MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, comm));
    std::size_t p = 0;
    while (p < templates_joined.size()) {
      const std::size_t e = templates_joined.find('\n', p);
      header.templates.push_back(templates_joined.substr(p, e - p));
      p = e + 1;
    }
    header.density = density;
    header.count = count;
  }
  std::string chunk;
  PetscCall(read_line_range(comm, path, meta[0], meta[1], chunk));
  long long nlines = 0;
  for (char c : chunk) nlines += c == '\n';
  if (!chunk.empty() && chunk.back() != '\n') ++nlines;
  long long line0 = 0;
  PetscCallMPI(MPI_Exscan(&nlines, &line0, 1, MPI_LONG_LONG, MPI_SUM, comm));
  if (rank == 0) line0 = 0;
  line0 += meta[2];
  int columns_seen = 0;  // values per stone line: every line alike
  long long err_line = -1;
  std::string err;
  const long long ntemplates = (long long)header.templates.size();
  std::size_t p = 0;
  long long line = line0;
  while (p < chunk.size() && err_line < 0) {
    std::size_t e = chunk.find('\n', p);
    if (e == std::string::npos) e = chunk.size();
    ++line;
    const std::string text = chunk.substr(p, e - p);
    p = e + 1;
    const std::size_t first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos || text[first] == '#') continue;
    double v[14];
    const int nv = parse_numbers(text, v, 14);
    const std::string at = path + ":" + std::to_string(line) + ": ";
    if (nv < 10 || nv > 14 || nv == 12 || (columns_seen && nv != columns_seen)) {
      err_line = line;
      err = at + "malformed stone line '" + text.substr(0, 120) +
            "' (expected 'id template sieve_size x y z qw qx qy qz', optionally followed by 'vx vy vz', then optionally by a "
            "tag, every line alike)";
      break;
    }
    columns_seen = nv;
    BodySeed b;
    if ((nv == 11 || nv == 14) && !tag_value(v[nv - 1], b.tag)) {
      err_line = line;
      err = at + "tag " + number_text(v[nv - 1]) + " is not an integer in [0, 2^52)";
      break;
    }
    if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] >= (double)kMaxClumpBodyId) {
      err_line = line;
      err = at + "id " + number_text(v[0]) + " is not an integer in [1, 2^52)";
      break;
    }
    if (v[1] != std::floor(v[1]) || v[1] < 0 || v[1] >= (double)ntemplates) {
      err_line = line;
      err = at + "template " + number_text(v[1]) + " is not one of the " + std::to_string(ntemplates) + " templates (0-based)";
      break;
    }
    b.id = (GlobalId)v[0];
    b.shape = (std::int64_t)v[1];
    b.sieve_size = v[2];
    b.x = Vec3(v[3], v[4], v[5]);
    b.q = Quat(v[6], v[7], v[8], v[9]);
    b.v = nv >= 13 ? Vec3(v[10], v[11], v[12]) : Vec3::Zero();
    b.radius = 0.0;
    const double qn = b.q.norm();
    if (!(b.sieve_size > 0.0) || !std::isfinite(b.sieve_size) || !std::isfinite(b.x.squaredNorm()) || !std::isfinite(b.v.squaredNorm())) {
      err_line = line;
      err = at + "sieve size must be positive and the position finite, got " + text.substr(0, 120);
      break;
    }
    if (!(std::abs(qn - 1.0) <= 1e-6)) {
      err_line = line;
      err = at + "quaternion (qw qx qy qz) must be unit within 1e-6, its norm is " + number_text(qn);
      break;
    }
    b.q.normalize();
    out.push_back(b);
  }
  PetscCall(raise_first_error(comm, err_line, err));
  {
    // Every line alike across ranks too (each rank checked its own chunk).
    int lo = 0, hi = 0, cmin = columns_seen == 0 ? 1 << 20 : columns_seen;
    PetscCallMPI(MPI_Allreduce(&cmin, &lo, 1, MPI_INT, MPI_MIN, comm));
    PetscCallMPI(MPI_Allreduce(&columns_seen, &hi, 1, MPI_INT, MPI_MAX, comm));
    DEM_CHECK_COLLECTIVE(lo == hi || hi == 0, comm, "Option -input_stones: '%s' mixes stone lines of %d and %d values", path.c_str(), lo,
                         hi);
  }
  long long mine = (long long)out.size(), total = 0;
  PetscCallMPI(MPI_Allreduce(&mine, &total, 1, MPI_LONG_LONG, MPI_SUM, comm));
  DEM_CHECK_COLLECTIVE(total == header.count, comm, "Option -input_stones: '%s' announces %lld stones but has %lld stone lines",
                       path.c_str(), header.count, total);
  std::vector<GlobalId> ids(out.size());
  for (std::size_t k = 0; k < out.size(); ++k) ids[k] = out[k].id;
  PetscCall(check_unique_ids(comm, ids, "-input_stones", path));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode generate_lattice(MPI_Comm comm, const InputOptions& o, std::vector<BodySeed>& out,
                                const std::function<bool(const Vec3&)>& keep) {
  PetscFunctionBeginUser;
  int rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  const long long nx = o.gen_n[0], ny = o.gen_n[1], nz = o.gen_n[2];
  DEM_CHECK_COLLECTIVE(nx > 0 && ny > 0 && nz > 0, comm, "Option -input_lattice must be positive, got %lld,%lld,%lld", nx, ny, nz);
  const long long n = nx * ny * nz;
  const long long b = keep ? 0 : n * rank / size, e = keep ? n : n * (rank + 1) / size;
  out.clear();
  if (!keep) out.reserve((std::size_t)(e - b));
  const std::uint64_t seed = (std::uint64_t)o.gen_seed;
  for (long long s = b; s < e; ++s) {
    const long long ix = s % nx, iy = (s / nx) % ny, iz = s / (nx * ny);
    BodySeed body;
    body.id = s + 1;
    body.radius = o.gen_rmin + (o.gen_rmax - o.gen_rmin) * counter_uniform(seed, 0, (std::uint64_t)s);
    Vec3 jitter;
    for (int d = 0; d < 3; ++d) jitter[d] = o.gen_jitter * (2.0 * counter_uniform(seed, 1 + d, (std::uint64_t)s) - 1.0);
    body.x = o.gen_origin + o.gen_spacing * Vec3((double)ix, (double)iy, (double)iz) + jitter;
    body.v = o.gen_velocity;
    for (int d = 0; d < 3; ++d)
      body.v[d] += o.gen_velocity_noise * (2.0 * counter_uniform(seed, 4 + d, (std::uint64_t)s) - 1.0);
    if (keep && !keep(body.x)) continue;
    out.push_back(body);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
