#include "dem/io/output.hpp"

#include "dem/io/hdf5_util.hpp"
#include "dem/io/provenance.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace dem::io {

namespace {

/// One csv row of `n` numbers into `row`; false if the line does not hold exactly n.
bool parse_row(const char* line, std::size_t n, std::vector<double>& row) {
  row.clear();
  const char* p = line;
  while (*p && *p != '\n') {
    char* e;
    const double v = std::strtod(p, &e);
    if (e == p) break;
    row.push_back(v);
    p = e;
    if (*p == ',') ++p;
  }
  return row.size() == n;
}

void print_row(std::FILE* f, const std::vector<double>& row) {
  for (std::size_t k = 0; k < row.size(); ++k) std::fprintf(f, "%s%.17g", k ? "," : "", row[k]);
  std::fprintf(f, "\n");
}

}  // namespace

SeriesWriter::SeriesWriter(MPI_Comm comm, std::string dir, std::vector<std::string> columns, std::vector<std::string> units,
                           bool resume, long long resume_step)
    : comm_(comm), dir_(std::move(dir)), columns_(std::move(columns)), units_(std::move(units)), resume_(resume),
      resume_step_(resume_step) {
  MPI_Comm_rank(comm, &rank_);
  // A resumed run must not write again the row at its checkpoint's step (a chain that restarts a
  // run which had already reached its end): every rank needs the step of the last row it keeps.
  if (rank_ == 0 && resume_) {
    if (std::FILE* f = std::fopen((dir_ + "/series.csv").c_str(), "r")) {
      std::vector<char> line(1 << 16);
      std::vector<double> row;
      bool header = true;
      while (std::fgets(line.data(), (int)line.size(), f)) {
        if (header) { header = false; continue; }
        if (parse_row(line.data(), columns_.size(), row) && row[0] <= (double)resume_step_) last_step_ = (long long)row[0];
      }
      std::fclose(f);
    }
  }
  MPI_Bcast(&last_step_, 1, MPI_LONG_LONG, 0, comm_);
}

namespace {

/// The first "DIR/series.WHAT-K" (K = 1, 2, ...) with no .csv yet.
std::string free_stem(const std::string& dir, const char* what) {
  for (int k = 1;; ++k) {
    const std::string stem = dir + "/series." + what + "-" + std::to_string(k);
    std::FILE* g = std::fopen((stem + ".csv").c_str(), "r");
    if (!g) return stem;
    std::fclose(g);
  }
}

}  // namespace

PetscErrorCode SeriesWriter::open() {
  PetscFunctionBeginUser;
  opened_ = true;
  const std::string csv = dir_ + "/series.csv", h5 = dir_ + "/series.h5";
  if (resume_) {
    keep_rows();
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  // Another run's series stays: moved aside under the first free name, never truncated.
  if (std::FILE* f = std::fopen(csv.c_str(), "r")) {
    std::fclose(f);
    const std::string stem = free_stem(dir_, "previous");
    PetscCheck(std::rename(csv.c_str(), (stem + ".csv").c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE,
               "Option -output_dir %s: cannot move the earlier run's series.csv aside to %s.csv", dir_.c_str(), stem.c_str());
    std::rename(h5.c_str(), (stem + ".h5").c_str());  // absent h5: nothing to move
    PetscCall(PetscPrintf(PETSC_COMM_SELF, "series: %s held another run's series: moved to %s.csv|h5\n", dir_.c_str(), stem.c_str()));
  }
  keep_rows();
  PetscFunctionReturn(PETSC_SUCCESS);
}

void SeriesWriter::keep_rows() {
  const bool resume = resume_;
  const long long resume_step = resume_step_;
  const std::string csv = dir_ + "/series.csv";
  // Rewrite under a temporary name so a crash here cannot lose the rows kept: the rows of the run
  // we continue are streamed over (the csv is the durable copy), never held in memory.
  const std::string tmp = csv + ".tmp";
  std::FILE* out = std::fopen(tmp.c_str(), "w");
  if (!out) return;
  for (std::size_t k = 0; k < columns_.size(); ++k) std::fprintf(out, "%s%s", k ? "," : "", columns_[k].c_str());
  std::fprintf(out, "\n");
  if (resume) {
    if (std::FILE* f = std::fopen(csv.c_str(), "r")) {
      // Rows after the checkpoint's step (a restart from an earlier checkpoint: they are run
      // again) or of another layout are not lost: they go to series.dropped-K.csv, as they were.
      std::FILE* dropped = nullptr;
      std::string dropped_name;
      long long n_dropped = 0;
      std::vector<char> line(1 << 16);
      std::vector<double> row;
      bool header = true;
      std::string header_line;
      while (std::fgets(line.data(), (int)line.size(), f)) {
        if (header) {
          header = false;
          header_line = line.data();
          continue;
        }
        if (parse_row(line.data(), columns_.size(), row) && row[0] <= (double)resume_step) {
          print_row(out, row);
          ++n_rows_;
          continue;
        }
        if (!dropped) {
          dropped_name = free_stem(dir_, "dropped") + ".csv";
          dropped = std::fopen(dropped_name.c_str(), "w");
          if (dropped) std::fputs(header_line.c_str(), dropped);
        }
        if (dropped) std::fputs(line.data(), dropped);
        ++n_dropped;
      }
      std::fclose(f);
      if (dropped) {
        std::fclose(dropped);
        std::printf("series: %lld rows of %s/series.csv after step %lld (the checkpoint's) moved to %s\n", n_dropped,
                    dir_.c_str(), resume_step, dropped_name.c_str());
      }
    }
  }
  std::fclose(out);
  std::rename(tmp.c_str(), csv.c_str());
  if (resume) (void)rewrite_h5();  // the h5 of the rows kept (a failure shows at the next flush)
}

PetscErrorCode SeriesWriter::append(const std::vector<double>& row) {
  PetscFunctionBeginUser;
  last_step_ = (long long)row[0];
  PetscCall(on_root(comm_, "append a series row", [&] { return append_on_root(row); }));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::flush() {
  PetscFunctionBeginUser;
  PetscCall(on_root(comm_, "bring series.h5 up to series.csv", [&] { return flush_on_root(); }));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::append_on_root(const std::vector<double>& row) {
  PetscFunctionBeginUser;
  if (!opened_) PetscCall(open());
  const std::string csv = dir_ + "/series.csv";
  std::FILE* f = std::fopen(csv.c_str(), "a");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot append to '%s'", csv.c_str());
  print_row(f, row);
  std::fflush(f);
  std::fclose(f);
  ++n_rows_;
  if (rows_in_h5_ < 0) PetscCall(rewrite_h5());  // this run's first row: series.h5 from series.csv
  else {
    pending_.insert(pending_.end(), row.begin(), row.end());
    // A whole chunk at a time: every chunk is written once, complete (a flush's partial chunk is
    // completed by the next append).
    if ((rows_in_h5_ + pending_rows()) % kChunkRows == 0) PetscCall(append_h5());
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::flush_on_root() {
  PetscFunctionBeginUser;
  if (!opened_) PetscCall(open());
  if (rows_in_h5_ < 0) PetscCall(rewrite_h5());
  else if (pending_rows() > 0) PetscCall(append_h5());
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

/// Series columns are 1-D datasets of unlimited length, chunked by kChunkRows rows.
hid_t create_column(hid_t file, const std::string& name, hsize_t rows, hsize_t chunk_rows) {
  const hsize_t unlimited = H5S_UNLIMITED;
  hid_t space = H5Screate_simple(1, &rows, &unlimited);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk_rows);
  hid_t d = H5Dcreate2(file, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  H5Sclose(space);
  return d;
}

/// Write `count` values of `data` at rows [first, first + count) of column `d`.
herr_t write_column_rows(hid_t d, hsize_t first, hsize_t count, const double* data) {
  hid_t mem = H5Screate_simple(1, &count, nullptr);
  hid_t space = H5Dget_space(d);
  herr_t e = H5Sselect_hyperslab(space, H5S_SELECT_SET, &first, nullptr, &count, nullptr);
  if (e >= 0) e = H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, data);
  H5Sclose(space);
  H5Sclose(mem);
  return e;
}

}  // namespace

PetscErrorCode SeriesWriter::append_h5() {
  PetscFunctionBeginUser;
  const std::string path = dir_ + "/series.h5";
  const std::size_t nc = columns_.size();
  const hsize_t k = (hsize_t)pending_rows(), first = (hsize_t)rows_in_h5_;
  hid_t file;
  H5E_BEGIN_TRY { file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT); }
  H5E_END_TRY;
  // Not there, or not what this run wrote (removed or damaged from outside): series.csv has
  // every row, so series.h5 is made again from it.
  bool ok = file >= 0;
  std::vector<double> column(k);
  for (std::size_t c = 0; ok && c < nc; ++c) {
    hid_t d = H5Dopen2(file, columns_[c].c_str(), H5P_DEFAULT);
    hsize_t rows = 0;
    hid_t space = d >= 0 ? H5Dget_space(d) : -1;
    ok = space >= 0 && H5Sget_simple_extent_dims(space, &rows, nullptr) == 1 && rows == first;
    if (space >= 0) H5Sclose(space);
    const hsize_t grown = first + k;
    if (ok) ok = H5Dset_extent(d, &grown) >= 0;
    for (hsize_t r = 0; r < k; ++r) column[r] = pending_[r * nc + c];
    if (ok) ok = write_column_rows(d, first, k, column.data()) >= 0;
    if (d >= 0) H5Dclose(d);
  }
  if (file >= 0) PetscCall(h5_close(file));
  if (!ok) {
    PetscCall(PetscInfo(nullptr, "series: %s did not hold this run's %llu rows: made again from series.csv\n", path.c_str(),
                        (unsigned long long)first));
    PetscCall(rewrite_h5());
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  rows_in_h5_ += (long long)k;
  pending_.clear();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::rewrite_h5() {
  PetscFunctionBeginUser;
  const std::string csv = dir_ + "/series.csv", path = dir_ + "/series.h5", tmp = path + ".tmp";
  // The 1.10 file format: its chunk index for an unlimited dimension (an extensible array) and its
  // object headers make an append write ~2x the rows' bytes, the 1.8 format's B-trees ~6x
  // (docs/output.md). Readers need HDF5 >= 1.10 (Debian 10 and later, h5py, ParaView 5.x).
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_V110);
  hid_t file;
  H5E_BEGIN_TRY { file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl); }  // the message below says it
  H5E_END_TRY;
  H5Pclose(fapl);
  PetscCheck(file >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot create '%s'", tmp.c_str());
  PetscCall(h5_describe(file, "ballastdem series: one row per output step, one dataset per column (docs/output.md); "
                              "series.csv holds the same rows"));
  PetscCall(write_provenance(file));
  const hsize_t n = (hsize_t)n_rows_;
  const std::size_t nc = columns_.size();
  std::vector<hid_t> sets(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    sets[c] = create_column(file, columns_[c], n, kChunkRows);
    DEM_H5(sets[c], columns_[c].c_str());
  }
  // Stream the csv in blocks: each block's rows go to every column as one hyperslab.
  std::FILE* f = std::fopen(csv.c_str(), "r");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot read '%s'", csv.c_str());
  constexpr hsize_t kBlock = 64 * kChunkRows;
  std::vector<std::vector<double>> block(nc, std::vector<double>(kBlock));
  std::vector<char> line(1 << 16);
  std::vector<double> row;
  hsize_t done = 0, fill = 0;
  bool header = true;
  auto write_block = [&]() -> PetscErrorCode {
    PetscFunctionBeginUser;
    if (fill == 0) PetscFunctionReturn(PETSC_SUCCESS);
    for (std::size_t c = 0; c < nc; ++c) DEM_H5(write_column_rows(sets[c], done, fill, block[c].data()), columns_[c].c_str());
    done += fill;
    fill = 0;
    PetscFunctionReturn(PETSC_SUCCESS);
  };
  while (done + fill < n && std::fgets(line.data(), (int)line.size(), f)) {
    if (header) { header = false; continue; }
    if (!parse_row(line.data(), nc, row)) continue;
    for (std::size_t c = 0; c < nc; ++c) block[c][fill] = row[c];
    if (++fill == kBlock) PetscCall(write_block());
  }
  std::fclose(f);
  PetscCall(write_block());
  PetscCheck(done == n, PETSC_COMM_SELF, PETSC_ERR_FILE_READ, "'%s' holds %llu rows, %llu expected", csv.c_str(),
             (unsigned long long)done, (unsigned long long)n);
  for (std::size_t c = 0; c < nc; ++c) PetscCall(h5_set_units(sets[c], columns_[c].c_str(), units_[c].c_str()));
  for (hid_t d : sets) H5Dclose(d);
  PetscCall(h5_close(file));
  PetscCheck(std::rename(tmp.c_str(), path.c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot rename '%s'", tmp.c_str());
  rows_in_h5_ = n_rows_;
  pending_.clear();
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

/// Global row counts of this snapshot's bodies, pebbles, contacts and bonds, and this rank's first
/// contact and bond row (the line cells' connectivity is global).
struct SnapshotRows {
  long long total[4] = {0, 0, 0, 0};
  long long first_body = 0, first_pebble = 0, first_contact = 0, first_bond = 0;
};

SnapshotRows count_rows(MPI_Comm comm, const SnapshotData& s) {
  const long long local[4] = {(long long)s.id.size(), (long long)s.pebble_radius.size(), (long long)s.contact_lo.size(),
                              (long long)s.bond_lo.size()};
  SnapshotRows r;
  long long before[4] = {0, 0, 0, 0};
  MPI_Exscan(local, before, 4, MPI_LONG_LONG, MPI_SUM, comm);
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) before[0] = before[1] = before[2] = before[3] = 0;  // MPI_Exscan leaves rank 0's buffer undefined
  MPI_Allreduce(local, r.total, 4, MPI_LONG_LONG, MPI_SUM, comm);
  r.first_body = before[0];
  r.first_pebble = before[1];
  r.first_contact = before[2];
  r.first_bond = before[3];
  return r;
}

/// Cells of `n` rows starting at global row `first`, `nodes` points each: row k joins points
/// nodes k .. nodes k + nodes - 1 (vertex cells: 1; line cells of `ends`: 2).
std::vector<std::int64_t> cells(std::size_t n, long long first, int nodes) {
  std::vector<std::int64_t> c(nodes * n);
  for (std::size_t k = 0; k < nodes * n; ++k) c[k] = nodes * first + (std::int64_t)k;
  return c;
}

}  // namespace

PetscErrorCode write_snapshot_file(MPI_Comm comm, const std::string& dir, const SnapshotData& s, std::string& path,
                                   SnapshotEntry& entry) {
  PetscFunctionBeginUser;
  char name[64];
  std::snprintf(name, sizeof name, "snap_%09lld.h5", s.step);
  path = dir + "/" + name;
  const std::string tmp = path + ".tmp";
  hid_t file;
  PetscCall(h5_create(comm, tmp, "ballastdem snapshot: bodies, pebbles, contacts, bonds and walls at one step (attributes step, time [s], provenance_*)", file));
  PetscCall(h5_attr_write(file, "step", (std::int64_t)s.step));
  PetscCall(h5_attr_write(file, "time", s.time));
  PetscCall(write_provenance(file));
  const SnapshotRows rows = count_rows(comm, s);
  PetscCall(h5_group(file, "bodies",
                        "One row per body (sphere or stone), in rank order: its state at this step; vertex: the ParaView cells of the centroids."));
  hid_t g = H5Gopen2(file, "bodies", H5P_DEFAULT);
  const std::size_t nb = s.id.size();
  {
    const std::vector<std::int64_t> vertex = cells(nb, rows.first_body, 1);  // ParaView's vertex cells
    PetscCall(h5_write_rows(comm, g, "vertex", vertex.data(), nb, 1, "none"));
  }
  PetscCall(h5_write_rows(comm, g, "id", s.id.data(), nb, 1, "none"));
  PetscCall(h5_write_rows(comm, g, "position", s.position.data(), nb, 3, "m"));
  PetscCall(h5_write_rows(comm, g, "velocity", s.velocity.data(), nb, 3, "m/s"));
  PetscCall(h5_write_rows(comm, g, "spin", s.spin.data(), nb, 3, "rad/s"));
  PetscCall(h5_write_rows(comm, g, "radius", s.radius.data(), nb, 1, "m"));
  PetscCall(h5_write_rows(comm, g, "rank", s.rank.data(), nb, 1, "none"));
  if (s.with_clumps) {
    PetscCall(h5_write_rows(comm, g, "orientation", s.orientation.data(), nb, 4, "1"));
    PetscCall(h5_write_rows(comm, g, "shape", s.shape.data(), nb, 1, "none"));
  }
  if (s.with_tags) PetscCall(h5_write_rows(comm, g, "tag", s.tag.data(), nb, 1, "none"));
  H5Gclose(g);
  if (s.with_clumps) {
    PetscCall(h5_group(file, "pebbles",
                        "One row per pebble of every stone: the spheres a stone is made of, where its contacts act (ParaView: the stones as they are)."));
    g = H5Gopen2(file, "pebbles", H5P_DEFAULT);
    const std::size_t np = s.pebble_radius.size();
    PetscCall(h5_write_rows(comm, g, "body", s.pebble_body.data(), np, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "position", s.pebble_position.data(), np, 3, "m"));
    PetscCall(h5_write_rows(comm, g, "velocity", s.pebble_velocity.data(), np, 3, "m/s"));
    PetscCall(h5_write_rows(comm, g, "radius", s.pebble_radius.data(), np, 1, "m"));
    const std::vector<std::int64_t> vertex = cells(np, rows.first_pebble, 1);
    PetscCall(h5_write_rows(comm, g, "vertex", vertex.data(), np, 1, "none"));
    H5Gclose(g);
  }
  if (s.with_contacts) {
    PetscCall(h5_group(file, "contacts",
                        "One row per unbonded contact (pair or wall; hi < 0 is wall -(hi+1)): keys, point, per-contact forces and energies; ends/line: ParaView line cells centre to centre."));
    g = H5Gopen2(file, "contacts", H5P_DEFAULT);
    const std::size_t nc = s.contact_lo.size();
    PetscCall(h5_write_rows(comm, g, "lo", s.contact_lo.data(), nc, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "hi", s.contact_hi.data(), nc, 1, "none"));
    if (s.with_clumps) {
      PetscCall(h5_write_rows(comm, g, "pebble_lo", s.contact_pebble_lo.data(), nc, 1, "none"));
      PetscCall(h5_write_rows(comm, g, "pebble_hi", s.contact_pebble_hi.data(), nc, 1, "none"));
    }
    PetscCall(h5_write_rows(comm, g, "point", s.contact_point.data(), nc, 3, "m"));
    // Line cells for ParaView: centre to centre (io/xdmf.hpp).
    PetscCall(h5_write_rows(comm, g, "ends", s.contact_ends.data(), 2 * nc, 3, "m"));
    const std::vector<std::int64_t> line = cells(nc, rows.first_contact, 2);
    PetscCall(h5_write_rows(comm, g, "line", line.data(), nc, 2, "none"));
    // Field groups (-output_contact_fields): keys and point always, the rest on request.
    if (s.fields & kFieldsGeometry) PetscCall(h5_write_rows(comm, g, "normal", s.contact_normal.data(), nc, 3, "1"));
    if (s.fields & kFieldsForce) {
      PetscCall(h5_write_rows(comm, g, "normal_force", s.contact_fn.data(), nc, 1, "N"));
      PetscCall(h5_write_rows(comm, g, "shear_force", s.contact_fs.data(), nc, 3, "N"));
    }
    if (s.fields & kFieldsEnergy) {
      PetscCall(h5_write_rows(comm, g, "strain_energy", s.contact_strain.data(), nc, 1, "J"));
      PetscCall(h5_write_rows(comm, g, "slip_energy", s.contact_slip.data(), nc, 1, "J"));
      PetscCall(h5_write_rows(comm, g, "dashpot_energy", s.contact_dashpot.data(), nc, 1, "J"));
    }
    H5Gclose(g);
  }
  if (s.with_bonds) {
    PetscCall(h5_group(file, "bonds",
                        "One row per glue bond (type 0 BB-C, 1 BB-N, 2 BS-C, 3 BS-N; hi < 0 is wall -(hi+1)): geometry, stiffness, forces, moments and energies; ends/line: ParaView line cells."));
    g = H5Gopen2(file, "bonds", H5P_DEFAULT);
    const std::size_t nbd = s.bond_lo.size();
    PetscCall(h5_write_rows(comm, g, "lo", s.bond_lo.data(), nbd, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "hi", s.bond_hi.data(), nbd, 1, "none"));
    if (s.with_clumps) {
      PetscCall(h5_write_rows(comm, g, "pebble_lo", s.bond_pebble_lo.data(), nbd, 1, "none"));
      PetscCall(h5_write_rows(comm, g, "pebble_hi", s.bond_pebble_hi.data(), nbd, 1, "none"));
    }
    PetscCall(h5_write_rows(comm, g, "point", s.bond_point.data(), nbd, 3, "m"));
    PetscCall(h5_write_rows(comm, g, "ends", s.bond_ends.data(), 2 * nbd, 3, "m"));
    const std::vector<std::int64_t> line = cells(nbd, rows.first_bond, 2);
    PetscCall(h5_write_rows(comm, g, "line", line.data(), nbd, 2, "none"));
    if (s.fields & kFieldsGeometry) {
      PetscCall(h5_write_rows(comm, g, "type", s.bond_type.data(), nbd, 1, "none"));
      PetscCall(h5_write_rows(comm, g, "sub", s.bond_sub.data(), nbd, 1, "none"));
      PetscCall(h5_write_rows(comm, g, "face", s.bond_face.data(), nbd, 1, "none"));
      PetscCall(h5_write_rows(comm, g, "normal", s.bond_normal.data(), nbd, 3, "1"));
      PetscCall(h5_write_rows(comm, g, "area", s.bond_area.data(), nbd, 1, "m^2"));
      PetscCall(h5_write_rows(comm, g, "radius", s.bond_radius.data(), nbd, 1, "m"));
      PetscCall(h5_write_rows(comm, g, "normal_stiffness", s.bond_kn.data(), nbd, 1, "Pa/m"));
      PetscCall(h5_write_rows(comm, g, "shear_stiffness", s.bond_ks.data(), nbd, 1, "Pa/m"));
    }
    if (s.fields & kFieldsForce) {
      PetscCall(h5_write_rows(comm, g, "normal_force", s.bond_fn.data(), nbd, 1, "N"));
      PetscCall(h5_write_rows(comm, g, "shear_force", s.bond_fs.data(), nbd, 3, "N"));
      PetscCall(h5_write_rows(comm, g, "twisting_moment", s.bond_mt.data(), nbd, 1, "N m"));
      PetscCall(h5_write_rows(comm, g, "bending_moment", s.bond_mb.data(), nbd, 3, "N m"));
    }
    if (s.fields & kFieldsEnergy) {
      PetscCall(h5_write_rows(comm, g, "strain_energy", s.bond_strain.data(), nbd, 1, "J"));
      PetscCall(h5_write_rows(comm, g, "dashpot_energy", s.bond_dashpot.data(), nbd, 1, "J"));
    }
    H5Gclose(g);
  }
  {
    int rank;
    MPI_Comm_rank(comm, &rank);
    PetscCall(h5_group(file, "walls",
                        "One row per wall (names attribute): position and contact force; mesh_*: the wall surfaces as triangles for ParaView, each carrying its wall force."));
    g = H5Gopen2(file, "walls", H5P_DEFAULT);
    const std::size_t nw = rank == 0 ? s.wall_names.size() : 0;
    PetscCall(h5_write_rows(comm, g, "position", s.wall_position.data(), nw, 3, "m"));
    PetscCall(h5_write_rows(comm, g, "force", s.wall_force.data(), nw, 3, "N"));
    std::string names;
    for (std::size_t k = 0; k < s.wall_names.size(); ++k) names += (k ? "," : "") + s.wall_names[k];
    PetscCall(h5_attr_write_string(g, "names", names));
    // The surfaces (rank 0's rows; identical on every rank): each triangle carries its wall's force.
    const std::size_t npt = rank == 0 ? s.wall_mesh_points.size() / 3 : 0;
    const std::size_t ntri = rank == 0 ? s.wall_mesh_wall.size() : 0;
    std::vector<double> tri_force(3 * ntri);
    for (std::size_t t = 0; t < ntri; ++t)
      for (int d = 0; d < 3; ++d) tri_force[3 * t + d] = s.wall_force[3 * s.wall_mesh_wall[t] + d];
    PetscCall(h5_write_rows(comm, g, "mesh_points", s.wall_mesh_points.data(), npt, 3, "m"));
    PetscCall(h5_write_rows(comm, g, "mesh_triangles", s.wall_mesh_triangles.data(), ntri, 3, "none"));
    PetscCall(h5_write_rows(comm, g, "mesh_wall", s.wall_mesh_wall.data(), ntri, 1, "none"));
    PetscCall(h5_write_rows(comm, g, "mesh_force", tri_force.data(), ntri, 3, "N"));
    H5Gclose(g);
  }
  for (const auto& write_group : s.module_groups) PetscCall(write_group(comm, file));
  PetscCall(h5_close(file));
  PetscCall(commit_file(comm, tmp, path));
  entry = SnapshotEntry{};
  entry.step = s.step;
  entry.time = s.time;
  entry.bodies = rows.total[0];
  entry.pebbles = rows.total[1];
  entry.contacts = s.with_contacts ? rows.total[2] : 0;
  entry.bonds = s.with_bonds ? rows.total[3] : 0;
  entry.wall_points = (long long)s.wall_mesh_points.size() / 3;
  entry.wall_triangles = (long long)s.wall_mesh_wall.size();
  entry.fields = s.fields;
  entry.clumps = s.with_clumps;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
