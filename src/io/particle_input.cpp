#include "dem/io/particle_input.hpp"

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

double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  // splitmix64 over a mixed counter.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ (stream + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^ index;
  for (int k = 0; k < 2; ++k) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

namespace {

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

  // Byte range [begin, end) of this rank, moved to line starts: a line belongs to the rank whose
  // range holds its first byte.
  const long long begin0 = fsize * rank / size, end0 = fsize * (rank + 1) / size;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  DEM_CHECK_COLLECTIVE(f != nullptr, comm, "Option -input_file: cannot open '%s': %s", path.c_str(), std::strerror(errno));
  auto line_start_at_or_after = [&](long long pos) -> long long {
    if (pos == 0) return 0;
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
  std::string chunk((std::size_t)(end - begin), '\0');
  std::fseek(f, begin, SEEK_SET);
  const std::size_t got = chunk.empty() ? 0 : std::fread(&chunk[0], 1, chunk.size(), f);
  std::fclose(f);
  PetscCheck(got == chunk.size(), PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "Short read of '%s'", path.c_str());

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
      double v[9];
      int nv = 0;
      const char* s = text.c_str();
      char* endp = nullptr;
      bool bad = false;
      while (true) {
        while (*s == ' ' || *s == '\t' || *s == '\r') ++s;
        if (*s == '\0' || *s == '#') break;
        if (nv == 9) { bad = true; break; }
        errno = 0;
        v[nv] = std::strtod(s, &endp);
        if (endp == s || errno == ERANGE || !(*endp == '\0' || *endp == ' ' || *endp == '\t' || *endp == '\r' || *endp == '#')) {
          bad = true;
          break;
        }
        ++nv;
        s = endp;
      }
      if (bad || (nv != 4 && nv != 5 && nv != 7 && nv != 8) || (ncols_seen && nv != ncols_seen)) {
        err_line = line;
        err = path + ":" + std::to_string(line) + ": malformed line '" + text.substr(0, 120) +
              "' (expected 'x y z r', 'id x y z r', 'x y z r vx vy vz' or 'id x y z r vx vy vz', every line alike)";
        break;
      }
      ncols_seen = nv;
      BodySeed b;
      const bool with_id = nv == 5 || nv == 8;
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
      b.v = nv >= 7 ? Vec3(v[o + 4], v[o + 5], v[o + 6]) : Vec3::Zero();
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

  // Duplicate ids: route every id to rank id % size and look for repeats there.
  {
    std::vector<std::vector<char>> send(size), recv;
    for (const BodySeed& b : out) {
      auto& buf = send[(std::size_t)(b.id % size)];
      const std::size_t off = buf.size();
      buf.resize(off + sizeof(GlobalId));
      std::memcpy(buf.data() + off, &b.id, sizeof(GlobalId));
    }
    std::vector<std::vector<char>> r2;
    PetscCall(par::exchange_all(comm, send, r2, 200));
    std::vector<GlobalId> ids;
    auto add = [&](const std::vector<char>& buf) {
      for (std::size_t k = 0; k + sizeof(GlobalId) <= buf.size(); k += sizeof(GlobalId)) {
        GlobalId id;
        std::memcpy(&id, buf.data() + k, sizeof id);
        ids.push_back(id);
      }
    };
    for (auto& buf : r2) add(buf);
    std::sort(ids.begin(), ids.end());
    long long dup = -1;
    for (std::size_t k = 1; k < ids.size(); ++k)
      if (ids[k] == ids[k - 1]) { dup = ids[k]; break; }
    long long dup_any = -1;
    PetscCallMPI(MPI_Allreduce(&dup, &dup_any, 1, MPI_LONG_LONG, MPI_MAX, comm));
    DEM_CHECK_COLLECTIVE(dup_any < 0, comm, "Option -input_file: '%s' has duplicate body id %lld", path.c_str(), dup_any);
  }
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
