#include "dem/io/checkpoint.hpp"

#include <cmath>
#include "dem/io/provenance.hpp"

#include "dem/io/hdf5_util.hpp"
#include "dem/util/error.hpp"

#include <cmath>
#include <limits>
#include <type_traits>
#include <unistd.h>

namespace dem::io {

namespace {

// Columns of one element of a body field in the file.
template <class T> constexpr int columns_of() {
  if constexpr (std::is_same_v<T, Vec3>) return 3;
  else if constexpr (std::is_same_v<T, Quat>) return 4;
  else return 1;
}

template <class T>
void flatten(const T& e, double* out) {
  if constexpr (std::is_same_v<T, Vec3>) { out[0] = e.x(); out[1] = e.y(); out[2] = e.z(); }
  else if constexpr (std::is_same_v<T, Quat>) { out[0] = e.x(); out[1] = e.y(); out[2] = e.z(); out[3] = e.w(); }
  else out[0] = (double)e;
}

template <class T>
void unflatten(const double* in, T& e) {
  if constexpr (std::is_same_v<T, Vec3>) e = Vec3(in[0], in[1], in[2]);
  else if constexpr (std::is_same_v<T, Quat>) e = Quat(in[3], in[0], in[1], in[2]);
  else e = (T)in[0];
}

constexpr int kHistCols = 12;
void hist_to_row(const phys::ContactHistory& h, double* r) {
  for (int k = 0; k < 3; ++k) { r[k] = h.shear[k]; r[3 + k] = h.normal_old[k]; r[9 + k] = h.damp_force[k]; }
  r[6] = h.fn; r[7] = h.slip_energy; r[8] = h.dashpot_energy;
}
phys::ContactHistory row_to_hist(const double* r) {
  phys::ContactHistory h{};
  for (int k = 0; k < 3; ++k) { h.shear[k] = r[k]; h.normal_old[k] = r[3 + k]; h.damp_force[k] = r[9 + k]; }
  h.fn = r[6]; h.slip_energy = r[7]; h.dashpot_energy = r[8];
  h.active = 1;
  return h;
}

// A bond state as one row of doubles (type and flags are small integers: exact as doubles).
constexpr int kBondCols = 27;
void bond_to_row(const phys::BondState& b, double* r) {
  r[0] = b.type; r[1] = b.flags; r[2] = b.area; r[3] = b.radius; r[4] = b.kn; r[5] = b.ks; r[6] = b.inertia;
  r[7] = b.polar; r[8] = b.gap0; r[9] = b.fn; r[10] = b.mt; r[11] = b.dashpot_energy;
  for (int k = 0; k < 3; ++k) {
    r[12 + k] = b.offset_body[k]; r[15 + k] = b.fs[k]; r[18 + k] = b.mb[k]; r[21 + k] = b.normal_old[k]; r[24 + k] = b.damp_force[k];
  }
}
phys::BondState row_to_bond(const double* r) {
  phys::BondState b{};
  b.type = (std::int32_t)r[0]; b.flags = (std::uint32_t)r[1]; b.area = r[2]; b.radius = r[3]; b.kn = r[4]; b.ks = r[5];
  b.inertia = r[6]; b.polar = r[7]; b.gap0 = r[8]; b.fn = r[9]; b.mt = r[10]; b.dashpot_energy = r[11];
  for (int k = 0; k < 3; ++k) {
    b.offset_body[k] = r[12 + k]; b.fs[k] = r[15 + k]; b.mb[k] = r[18 + k]; b.normal_old[k] = r[21 + k]; b.damp_force[k] = r[24 + k];
  }
  b.set_totals();  // the same products as at creation: bit for bit
  return b;
}

void key_to_row(const nbr::ContactKey& key, std::int64_t& lo, std::int64_t& hi, std::int32_t* parts) {
  lo = key.lo;
  hi = key.hi;
  parts[0] = key.part_lo;
  parts[1] = key.part_hi;
  parts[2] = (std::int32_t)key.kind;
  parts[3] = key.sub;
}
nbr::ContactKey row_to_key(std::int64_t lo, std::int64_t hi, const std::int32_t* parts) {
  nbr::ContactKey key;
  key.lo = lo;
  key.hi = hi;
  key.part_lo = parts[0];
  key.part_hi = parts[1];
  key.kind = (nbr::ContactKind)parts[2];
  key.sub = (std::uint16_t)parts[3];
  return key;
}

/// Shape of dataset `group/name` in `file`: rows and columns (1 for a vector); false if absent.
bool dataset_shape(hid_t file, const std::string& group, const char* name, std::size_t& rows, std::size_t& cols) {
  const std::string path = group + "/" + name;
  if (H5Lexists(file, group.c_str(), H5P_DEFAULT) <= 0 || H5Lexists(file, path.c_str(), H5P_DEFAULT) <= 0) return false;
  hid_t dset = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (dset < 0) return false;
  hid_t space = H5Dget_space(dset);
  hsize_t dims[2] = {0, 1};
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank >= 1 && rank <= 2) H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  H5Dclose(dset);
  rows = rank >= 1 && rank <= 2 ? (std::size_t)dims[0] : 0;
  cols = rank == 2 ? (std::size_t)dims[1] : 1;
  return rank >= 1 && rank <= 2;
}

/// Every dataset of a group with the row count of its first one (or `rows`, if given) and its
/// columns: a damaged checkpoint is named here rather than failing inside an HDF5 read.
PetscErrorCode expect_datasets(MPI_Comm comm, hid_t file, const std::string& path, const std::string& group,
                               const std::vector<std::pair<const char*, std::size_t>>& columns, std::size_t& rows,
                               bool rows_given) {
  PetscFunctionBeginUser;
  for (std::size_t k = 0; k < columns.size(); ++k) {
    std::size_t r = 0, c = 0;
    const bool found = dataset_shape(file, group, columns[k].first, r, c);
    PetscCheck(found, comm, PETSC_ERR_FILE_UNEXPECTED,
               "Option -checkpoint_restart: '%s' lacks the dataset %s/%s (a damaged file?)", path.c_str(), group.c_str(),
               columns[k].first);
    if (k == 0 && !rows_given) rows = r;
    PetscCheck(r == rows && c == columns[k].second, comm, PETSC_ERR_FILE_UNEXPECTED,
               "Option -checkpoint_restart: '%s': dataset %s/%s is %zu x %zu, expected %zu x %zu (a damaged file?)", path.c_str(),
               group.c_str(), columns[k].first, r, c, rows, columns[k].second);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// The header's values within their ranges, or the first attribute that is not.
std::string scalar_problem(const CheckpointScalars& sc) {
  const auto finite3 = [](const std::array<double, 3>& a) { return std::isfinite(a[0]) && std::isfinite(a[1]) && std::isfinite(a[2]); };
  if (sc.step < 0) return "step " + std::to_string(sc.step) + " is negative";
  if (!std::isfinite(sc.time)) return "time is not finite";
  if (!(sc.dt > 0.0) || !std::isfinite(sc.dt)) return "dt is not a positive number";
  if (!(sc.dt_next > 0.0) || !std::isfinite(sc.dt_next)) return "dt_next is not a positive number";
  if (!(sc.pending_half_dt >= 0.0) || !std::isfinite(sc.pending_half_dt)) return "pending_half_dt is not a number >= 0";
  if (!(sc.dt_estimate >= 0.0) || !std::isfinite(sc.dt_estimate)) return "dt_estimate is not a number >= 0";
  if (sc.n_global < 0) return "n_global is negative";
  if (!finite3(sc.grid_lo) || !finite3(sc.grid_hi)) return "grid_lo or grid_hi is not finite";
  double blocks = 1.0;
  for (int d = 0; d < 3; ++d) {
    if (!(sc.grid_lo[d] < sc.grid_hi[d])) return "grid_lo is not below grid_hi";
    if (!(sc.grid_n[d] >= 1.0 && sc.grid_n[d] <= 1e7) || sc.grid_n[d] != std::floor(sc.grid_n[d]))
      return "grid_n holds " + std::to_string(sc.grid_n[d]) + ", not a block count";
    blocks *= sc.grid_n[d];
  }
  if (blocks > 1e12) return "grid_n has more than 1e12 blocks";
  if (!(sc.halo_width > 0.0) || !std::isfinite(sc.halo_width)) return "halo_width is not a positive number";
  if (!(sc.critical_size >= 0.0) || !std::isfinite(sc.critical_size)) return "critical_size is not a number >= 0";
  for (double e : sc.energy_acc)
    if (!std::isfinite(e)) return "energy_accumulators holds a non-finite value";
  if (!finite3(sc.baseline) || !std::isfinite(sc.work_scale)) return "energy_baseline or energy_work_scale is not finite";
  if (!std::isfinite(sc.train_origin)) return "train_origin is not finite";
  return "";
}

}  // namespace

PetscErrorCode write_checkpoint_file(MPI_Comm comm, const std::string& path, const CheckpointScalars& sc,
                                     BodyStore& bodies, const std::vector<nbr::HistoryRecord>& recs,
                                     const std::vector<std::int64_t>& block_lo, const std::vector<std::int64_t>& block_hi,
                                     const BondRows& bonds, const std::vector<Wall>& walls, const ShapeTable& shapes,
                                     double debug_stall) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::string tmp = path + ".tmp";
  hid_t file;
  PetscCall(h5_create(comm, tmp, "ballastdem checkpoint: the whole state of a run at one step (bodies, contact histories, bonds, walls, clump templates); the scalars are attributes", file));
  PetscCall(h5_attr_write(file, "format_version", kCheckpointVersion));
  PetscCall(write_provenance(file));
  {
    PetscErrorCode err = PETSC_SUCCESS;
    hid_t where = file;
    const auto write = [&](const char* name, const auto& v, bool) {
      using T = std::decay_t<decltype(v)>;
      if (err) return;
      if constexpr (std::is_arithmetic_v<T>) err = h5_attr_write(where, name, v);
      else err = h5_attr_write_array(where, name, v.data(), (int)v.size());
    };
    CheckpointScalars::for_each_attribute(sc, write);
    PetscCall(err);
    PetscCall(h5_group(file, "rank_dependent", "Bookkeeping that depends on the rank count (attributes); the state elsewhere does not"));
    where = H5Gopen2(file, "rank_dependent", H5P_DEFAULT);
    CheckpointScalars::for_each_rank_dependent(sc, write);
    int size;
    PetscCallMPI(MPI_Comm_size(comm, &size));
    if (!err) err = h5_attr_write(where, "ranks", (std::int64_t)size);
    H5Gclose(where);
    PetscCall(err);
  }

  PetscCall(h5_group(file, "bodies", "One row per body: the fields a restart needs (core/body_store.hpp)"));
  hid_t g = H5Gopen2(file, "bodies", H5P_DEFAULT);
  const std::size_t n = bodies.n_owned;
  PetscErrorCode err = PETSC_SUCCESS;
  bodies.for_each_field([&](const char* name, auto& vec, unsigned roles) {
    if (!(roles & kRestart) || err) return;
    using T = typename std::decay_t<decltype(vec)>::value_type;
    if constexpr (std::is_same_v<T, GlobalId>) {
      err = h5_write_rows(comm, g, name, vec.data(), n, 1, BodyStore::units_of(name));
    } else {
      constexpr int c = columns_of<T>();
      std::vector<double> buf(n * c);
      for (std::size_t i = 0; i < n; ++i) flatten(vec[i], &buf[i * c]);
      err = h5_write_rows(comm, g, name, buf.data(), n, c, BodyStore::units_of(name));
    }
  });
  PetscCall(err);
  H5Gclose(g);

  PetscCall(h5_group(file, "contacts",
                      "One row per contact history: keys (lo, hi, parts_kind_sub), the neighbour blocks, the history (shear force, previous normal, normal force, slip and dashpot energy, dashpot force)"));
  g = H5Gopen2(file, "contacts", H5P_DEFAULT);
  const std::size_t nr = recs.size();
  std::vector<std::int64_t> lo(nr), hi(nr);
  std::vector<std::int32_t> parts(nr * 4);  // part_lo, part_hi, kind, sub
  std::vector<double> hist(nr * kHistCols);
  for (std::size_t k = 0; k < nr; ++k) {
    key_to_row(recs[k].key, lo[k], hi[k], &parts[4 * k]);
    hist_to_row(recs[k].h, &hist[k * kHistCols]);
  }
  PetscCall(h5_write_rows(comm, g, "lo", lo.data(), nr, 1, "none"));
  PetscCall(h5_write_rows(comm, g, "hi", hi.data(), nr, 1, "none"));
  PetscCall(h5_write_rows(comm, g, "parts_kind_sub", parts.data(), nr, 4, "none"));
  PetscCall(h5_write_rows(comm, g, "block_lo", block_lo.data(), nr, 1, "none"));
  PetscCall(h5_write_rows(comm, g, "block_hi", block_hi.data(), nr, 1, "none"));
  PetscCall(h5_write_rows(comm, g, "history", hist.data(), nr, kHistCols,
                          h5_column_units({{"N", 3}, {"1", 3}, {"N", 1}, {"J", 2}, {"N", 3}}).c_str()));
  H5Gclose(g);

  PetscCall(h5_group(file, "bonds",
                      "One row per bond: keys, the neighbour blocks, the state (type, flags, area, radius, kn, ks, I, J, gap0, fn, mt, dashpot energy, offset, fs, mb, previous normal, dashpot force)"));
  g = H5Gopen2(file, "bonds", H5P_DEFAULT);
  {
    const std::size_t nbd = bonds.recs.size();
    std::vector<std::int64_t> blo(nbd), bhi(nbd);
    std::vector<std::int32_t> bparts(nbd * 4);
    std::vector<double> state(nbd * kBondCols);
    for (std::size_t k = 0; k < nbd; ++k) {
      key_to_row(bonds.recs[k].key, blo[k], bhi[k], &bparts[4 * k]);
      bond_to_row(bonds.recs[k].s, &state[k * kBondCols]);
    }
    PetscCall(h5_write_rows(comm, g, "lo", blo.data(), nbd, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "hi", bhi.data(), nbd, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "parts_kind_sub", bparts.data(), nbd, 4, "none"));
    PetscCall(h5_write_rows(comm, g, "block_lo", bonds.block_lo.data(), nbd, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "block_hi", bonds.block_hi.data(), nbd, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "state", state.data(), nbd, kBondCols,
                            h5_column_units({{"none", 2}, {"m^2", 1}, {"m", 1}, {"Pa/m", 2}, {"m^4", 2}, {"m", 1}, {"N", 1},
                                             {"N m", 1}, {"J", 1}, {"m", 3}, {"N", 3}, {"N m", 3}, {"1", 3}, {"N", 3}})
                                .c_str()));
  }
  H5Gclose(g);

  PetscCall(h5_group(file, "walls", "One row per wall: state (x, v, w, force, torque, x_ref, q, q_ref) and a track sleeper's settlement reference"));
  g = H5Gopen2(file, "walls", H5P_DEFAULT);
  const std::size_t nw = rank == 0 ? walls.size() : 0;
  constexpr int kWallCols = 3 * 6 + 4 * 2;
  std::vector<double> wbuf(nw * kWallCols);
  for (std::size_t k = 0; k < nw; ++k) {
    double* r = &wbuf[k * kWallCols];
    const Wall& w = walls[k];
    flatten(w.x, r); flatten(w.v, r + 3); flatten(w.w, r + 6); flatten(w.force, r + 9); flatten(w.torque, r + 12);
    flatten(w.x_ref, r + 15); flatten(w.q, r + 18); flatten(w.q_ref, r + 22);
  }
  PetscCall(h5_write_rows(comm, g, "state", wbuf.data(), nw, kWallCols,
                          h5_column_units({{"m", 3}, {"m/s", 3}, {"rad/s", 3}, {"N", 3}, {"N m", 3}, {"m", 3}, {"1", 8}}).c_str()));
  // Settlement references of a track's sleepers (their z when the cycles started; NaN before).
  std::vector<double> z0(nw);
  for (std::size_t k = 0; k < nw; ++k) z0[k] = walls[k].settlement_z0;
  PetscCall(h5_write_rows(comm, g, "settlement_z0", z0.data(), nw, 1, "m"));
  H5Gclose(g);

  // Clump templates (rank 0 writes the replicated table): one row per shape, one per pebble.
  PetscCall(h5_group(file, "shapes",
                      "The clump templates at scale 1: properties (pebbles, volume, area, inertia per mass, intermediate dimension), one row per shape; pebbles (centre, radius), one row per pebble"));
  g = H5Gopen2(file, "shapes", H5P_DEFAULT);
  {
    std::vector<double> props, pebbles;
    if (rank == 0)
      for (std::size_t t = 0; t < shapes.size(); ++t) {
        const ClumpShape& c = shapes[t];
        const double row[7] = {(double)c.center.size(), c.volume, c.area, c.inertia_per_mass.x(), c.inertia_per_mass.y(),
                               c.inertia_per_mass.z(), c.intermediate};
        props.insert(props.end(), row, row + 7);
        for (std::size_t p = 0; p < c.center.size(); ++p) {
          const double pr[4] = {c.center[p].x(), c.center[p].y(), c.center[p].z(), c.radius[p]};
          pebbles.insert(pebbles.end(), pr, pr + 4);
        }
      }
    PetscCall(h5_write_rows(comm, g, "properties", props.data(), props.size() / 7, 7,
                            h5_column_units({{"1", 1}, {"m^3", 1}, {"m^2", 1}, {"m^2", 3}, {"m", 1}}).c_str()));
    PetscCall(h5_write_rows(comm, g, "pebbles", pebbles.data(), pebbles.size() / 4, 4, "m"));
  }
  H5Gclose(g);

  // Sleeper face bins: output-only accumulators, kept so that the maps continue across a restart.
  if (sc.sleeper_bins_u > 0) {
    PetscCall(h5_group(file, "sleeper_faces", "The sleeper face bins' energy accumulators (bins_u x bins_v per binned face), kept across restarts"));
    g = H5Gopen2(file, "sleeper_faces", H5P_DEFAULT);
    PetscCall(h5_attr_write(g, "bins_u", sc.sleeper_bins_u));
    PetscCall(h5_attr_write(g, "bins_v", sc.sleeper_bins_v));
    const std::size_t ns = rank == 0 ? sc.sleeper_slip.size() : 0;
    PetscCall(h5_write_rows(comm, g, "slip_energy", sc.sleeper_slip.data(), ns, 1, "J"));
    PetscCall(h5_write_rows(comm, g, "dashpot_energy", sc.sleeper_dashpot.data(), ns, 1, "J"));
    H5Gclose(g);
  }
  PetscCall(h5_close(file));
  if (debug_stall > 0) {
    // Tests kill the run here to show that a crash during a write leaves the last checkpoint intact.
    PetscCallMPI(MPI_Barrier(comm));
    if (rank == 0) {
      std::FILE* f = std::fopen((path + ".stalling").c_str(), "w");
      if (f) std::fclose(f);
    }
    usleep((useconds_t)(debug_stall * 1e6));
  }
  PetscCall(commit_file(comm, tmp, path));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode read_checkpoint_file(MPI_Comm comm, const std::string& path, CheckpointScalars& sc, BodyStore& bodies,
                                    std::vector<nbr::HistoryRecord>& recs, std::vector<std::int64_t>& block_lo,
                                    std::vector<std::int64_t>& block_hi, BondRows& bonds, std::vector<Wall>& walls,
                                    ShapeTable& shapes) {
  PetscFunctionBeginUser;
  int rank, size;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Comm_size(comm, &size));
  hid_t file;
  PetscCall(h5_open_read(comm, path, file));
  // A snapshot, or another program's HDF5 file, has no format version: say so with the option and
  // the file (every rank opens the same file, so all take the same branch).
  PetscCheck(H5Aexists(file, "format_version") > 0, comm, PETSC_ERR_FILE_UNEXPECTED,
             "Option -checkpoint_restart: '%s' is an HDF5 file but not a ballastdem checkpoint (it has no attribute "
             "'format_version'; a snapshot or another program's file?): restart from a file written by -checkpoint_file",
             path.c_str());
  std::int64_t version = 0;
  PetscCall(h5_attr_read(file, "format_version", version));
  PetscCheck(version >= kOldestCheckpointVersion && version <= kCheckpointVersion, comm, PETSC_ERR_FILE_UNEXPECTED,
             "Option -checkpoint_restart: '%s' has format version %lld, this build reads %lld to %lld", path.c_str(),
             (long long)version, (long long)kOldestCheckpointVersion, (long long)kCheckpointVersion);
  {
    // Attributes that older checkpoints lack keep the defaults of CheckpointScalars.
    sc = CheckpointScalars{};
    PetscErrorCode err = PETSC_SUCCESS;
    const char* missing = nullptr;  // a required attribute the file lacks
    hid_t where = file;
    const auto read = [&](const char* name, auto& v, bool optional) {
      using T = std::decay_t<decltype(v)>;
      if (err || missing || (optional && H5Aexists(where, name) <= 0)) return;
      if (H5Aexists(where, name) <= 0) {
        missing = name;
        return;
      }
      if constexpr (std::is_arithmetic_v<T>) err = h5_attr_read(where, name, v);
      else err = h5_attr_read_array(where, name, v.data(), (int)v.size());
    };
    CheckpointScalars::for_each_attribute(sc, read);
    const bool grouped = version >= 5;
    PetscCheck(!grouped || H5Lexists(file, "rank_dependent", H5P_DEFAULT) > 0, comm, PETSC_ERR_FILE_UNEXPECTED,
               "Option -checkpoint_restart: '%s' lacks the group 'rank_dependent' of its format version %lld (a damaged file?)",
               path.c_str(), (long long)version);
    if (grouped) where = H5Gopen2(file, "rank_dependent", H5P_DEFAULT);
    CheckpointScalars::for_each_rank_dependent(sc, read);
    if (grouped) H5Gclose(where);
    PetscCall(err);
    PetscCheck(!missing, comm, PETSC_ERR_FILE_UNEXPECTED,
               "Option -checkpoint_restart: '%s' lacks the attribute '%s' of its format version %lld (a damaged file?)",
               path.c_str(), missing, (long long)version);
    bool found = false;
    PetscCall(h5_attr_read_string(file, "provenance_options", sc.provenance_options, found));
    const std::string problem = scalar_problem(sc);
    PetscCheck(problem.empty(), comm, PETSC_ERR_FILE_UNEXPECTED, "Option -checkpoint_restart: '%s': %s (a damaged file?)",
               path.c_str(), problem.c_str());
  }
  {
    // Every dataset there with its rows and columns (the body fields: kRestart roles; the clump
    // fields only if the checkpoint has templates, as below).
    std::size_t n = (std::size_t)sc.n_global, templates = 0, pebbles = 0, unused = 0;
    PetscCall(expect_datasets(comm, file, path, "shapes", {{"properties", 7}}, templates, false));
    PetscCall(expect_datasets(comm, file, path, "shapes", {{"pebbles", 4}}, pebbles, false));
    std::vector<std::pair<const char*, std::size_t>> fields;
    BodyStore probe;
    probe.clump_fields = templates > 0;
    std::size_t tag_rows = 0, tag_cols = 0;
    probe.tag_field = dataset_shape(file, "bodies", "tag", tag_rows, tag_cols);  // a run of tagged bodies
    probe.for_each_field([&](const char* name, auto& vec, unsigned roles) {
      using T = typename std::decay_t<decltype(vec)>::value_type;
      if (!(roles & kRestart)) return;
      if constexpr (std::is_same_v<T, GlobalId>) fields.push_back({name, 1});
      else fields.push_back({name, (std::size_t)columns_of<T>()});
    });
    PetscCall(expect_datasets(comm, file, path, "bodies", fields, n, true));
    PetscCall(expect_datasets(comm, file, path, "contacts",
                              {{"lo", 1}, {"hi", 1}, {"parts_kind_sub", 4}, {"block_lo", 1}, {"block_hi", 1}, {"history", kHistCols}},
                              unused, false));
    PetscCall(expect_datasets(comm, file, path, "bonds",
                              {{"lo", 1}, {"hi", 1}, {"parts_kind_sub", 4}, {"block_lo", 1}, {"block_hi", 1}, {"state", kBondCols}},
                              unused, false));
    std::size_t walls_rows = 0, walls_cols = 0;  // (0, 3) when the scene has no walls
    if (dataset_shape(file, "walls", "state", walls_rows, walls_cols) && walls_rows > 0)
      PetscCall(expect_datasets(comm, file, path, "walls", {{"state", 3 * 6 + 4 * 2}}, unused, false));
  }

  hid_t g = H5Gopen2(file, "bodies", H5P_DEFAULT);
  std::size_t n = 0;
  PetscCall(h5_rows(g, "gid", n));
  PetscCheck((std::int64_t)n == sc.n_global, comm, PETSC_ERR_FILE_UNEXPECTED, "Checkpoint '%s': %zu body rows, header says %lld",
             path.c_str(), n, (long long)sc.n_global);
  const std::size_t first = n * rank / size, count = n * (rank + 1) / size - first;
  {
    // A sphere scene's checkpoint has no templates; its bodies then have no clump fields (older
    // checkpoints of sphere scenes still hold them: they are not read).
    hid_t sg = H5Gopen2(file, "shapes", H5P_DEFAULT);
    std::size_t templates = 0;
    PetscCall(h5_rows(sg, "properties", templates));
    H5Gclose(sg);
    bodies.clump_fields = templates > 0;
    bodies.tag_field = H5Lexists(g, "tag", H5P_DEFAULT) > 0;
  }
  bodies.n_owned = count;
  bodies.resize(count);
  PetscErrorCode err = PETSC_SUCCESS;
  bodies.for_each_field([&](const char* name, auto& vec, unsigned roles) {
    if (!(roles & kRestart) || err) return;
    using T = typename std::decay_t<decltype(vec)>::value_type;
    if constexpr (std::is_same_v<T, GlobalId>) {
      std::vector<std::int64_t> buf;
      err = h5_read_rows(comm, g, name, first, count, 1, buf);
      for (std::size_t i = 0; i < count && !err; ++i) vec[i] = buf[i];
    } else {
      constexpr int c = columns_of<T>();
      std::vector<double> buf;
      err = h5_read_rows(comm, g, name, first, count, c, buf);
      for (std::size_t i = 0; i < count && !err; ++i) unflatten(&buf[i * c], vec[i]);
    }
  });
  PetscCall(err);
  H5Gclose(g);

  g = H5Gopen2(file, "contacts", H5P_DEFAULT);
  std::size_t nr = 0;
  PetscCall(h5_rows(g, "lo", nr));
  const std::size_t rf = nr * rank / size, rc = nr * (rank + 1) / size - rf;
  std::vector<std::int64_t> lo, hi;
  std::vector<std::int32_t> parts;
  std::vector<double> hist;
  PetscCall(h5_read_rows(comm, g, "lo", rf, rc, 1, lo));
  PetscCall(h5_read_rows(comm, g, "hi", rf, rc, 1, hi));
  PetscCall(h5_read_rows(comm, g, "parts_kind_sub", rf, rc, 4, parts));
  PetscCall(h5_read_rows(comm, g, "block_lo", rf, rc, 1, block_lo));
  PetscCall(h5_read_rows(comm, g, "block_hi", rf, rc, 1, block_hi));
  PetscCall(h5_read_rows(comm, g, "history", rf, rc, kHistCols, hist));
  recs.resize(rc);
  for (std::size_t k = 0; k < rc; ++k) recs[k] = {row_to_key(lo[k], hi[k], &parts[4 * k]), row_to_hist(&hist[k * kHistCols])};
  H5Gclose(g);

  g = H5Gopen2(file, "bonds", H5P_DEFAULT);
  {
    std::size_t nbd = 0;
    PetscCall(h5_rows(g, "lo", nbd));
    const std::size_t bf = nbd * rank / size, bc = nbd * (rank + 1) / size - bf;
    std::vector<std::int64_t> blo, bhi;
    std::vector<std::int32_t> bparts;
    std::vector<double> state;
    PetscCall(h5_read_rows(comm, g, "lo", bf, bc, 1, blo));
    PetscCall(h5_read_rows(comm, g, "hi", bf, bc, 1, bhi));
    PetscCall(h5_read_rows(comm, g, "parts_kind_sub", bf, bc, 4, bparts));
    PetscCall(h5_read_rows(comm, g, "block_lo", bf, bc, 1, bonds.block_lo));
    PetscCall(h5_read_rows(comm, g, "block_hi", bf, bc, 1, bonds.block_hi));
    PetscCall(h5_read_rows(comm, g, "state", bf, bc, kBondCols, state));
    bonds.recs.resize(bc);
    for (std::size_t k = 0; k < bc; ++k)
      bonds.recs[k] = {row_to_key(blo[k], bhi[k], &bparts[4 * k]), row_to_bond(&state[k * kBondCols])};
  }
  H5Gclose(g);

  g = H5Gopen2(file, "walls", H5P_DEFAULT);
  std::size_t nw = 0;
  PetscCall(h5_rows(g, "state", nw));
  PetscCheck(nw == walls.size(), comm, PETSC_ERR_FILE_UNEXPECTED,
             "Checkpoint '%s' has %zu walls but the options define %zu (box/sleeper options must match)", path.c_str(), nw,
             walls.size());
  constexpr int kWallCols = 3 * 6 + 4 * 2;
  std::vector<double> wbuf;
  PetscCall(h5_read_rows(comm, g, "state", 0, nw, kWallCols, wbuf));
  for (std::size_t k = 0; k < nw; ++k) {
    const double* r = &wbuf[k * kWallCols];
    Wall& w = walls[k];
    unflatten(r, w.x); unflatten(r + 3, w.v); unflatten(r + 6, w.w); unflatten(r + 9, w.force); unflatten(r + 12, w.torque);
    unflatten(r + 15, w.x_ref); unflatten(r + 18, w.q); unflatten(r + 22, w.q_ref);
  }
  if (H5Lexists(g, "settlement_z0", H5P_DEFAULT) > 0) {  // older checkpoints have none
    std::vector<double> z0;
    PetscCall(h5_read_rows(comm, g, "settlement_z0", 0, nw, 1, z0));
    for (std::size_t k = 0; k < nw; ++k) walls[k].settlement_z0 = z0[k];
  }
  H5Gclose(g);

  g = H5Gopen2(file, "shapes", H5P_DEFAULT);
  {
    std::size_t nt = 0, np = 0;
    PetscCall(h5_rows(g, "properties", nt));
    PetscCall(h5_rows(g, "pebbles", np));
    std::vector<double> props, pebbles;
    PetscCall(h5_read_rows(comm, g, "properties", 0, nt, 7, props));
    PetscCall(h5_read_rows(comm, g, "pebbles", 0, np, 4, pebbles));
    shapes.assign(nt, ClumpShape{});
    std::size_t at = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      const double* r = &props[7 * t];
      ClumpShape& c = shapes[t];
      c.volume = r[1];
      c.area = r[2];
      c.inertia_per_mass = Vec3(r[3], r[4], r[5]);
      c.intermediate = r[6];
      for (std::size_t p = 0; p < (std::size_t)r[0]; ++p, ++at) {
        PetscCheck(at < np, comm, PETSC_ERR_FILE_UNEXPECTED, "Checkpoint '%s': shapes/pebbles has too few rows", path.c_str());
        c.center.emplace_back(pebbles[4 * at], pebbles[4 * at + 1], pebbles[4 * at + 2]);
        c.radius.push_back(pebbles[4 * at + 3]);
      }
    }
  }
  H5Gclose(g);

  sc.sleeper_bins_u = sc.sleeper_bins_v = 0;
  if (H5Lexists(file, "sleeper_faces", H5P_DEFAULT) > 0) {
    g = H5Gopen2(file, "sleeper_faces", H5P_DEFAULT);
    PetscCall(h5_attr_read(g, "bins_u", sc.sleeper_bins_u));
    PetscCall(h5_attr_read(g, "bins_v", sc.sleeper_bins_v));
    std::size_t ns = 0;
    PetscCall(h5_rows(g, "slip_energy", ns));
    PetscCall(h5_read_rows(comm, g, "slip_energy", 0, ns, 1, sc.sleeper_slip));
    PetscCall(h5_read_rows(comm, g, "dashpot_energy", 0, ns, 1, sc.sleeper_dashpot));
    H5Gclose(g);
  }
  PetscCall(h5_close(file));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
