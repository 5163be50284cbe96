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

SeriesWriter::SeriesWriter(MPI_Comm comm, std::string dir, std::vector<std::string> columns, bool resume,
                           long long resume_step)
    : comm_(comm), dir_(std::move(dir)), columns_(std::move(columns)), resume_(resume), resume_step_(resume_step) {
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
  if (rank_ != 0) PetscFunctionReturn(PETSC_SUCCESS);
  if (!opened_) PetscCall(open());
  const std::string csv = dir_ + "/series.csv";
  std::FILE* f = std::fopen(csv.c_str(), "a");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot append to '%s'", csv.c_str());
  print_row(f, row);
  std::fflush(f);
  std::fclose(f);
  ++n_rows_;
  const long long behind = n_rows_ - std::max(0LL, rows_in_h5_);
  if (rows_in_h5_ < 0 || behind >= std::max(64LL, n_rows_ / 8)) PetscCall(rewrite_h5());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::flush() {
  PetscFunctionBeginUser;
  if (rank_ != 0) PetscFunctionReturn(PETSC_SUCCESS);
  if (!opened_) PetscCall(open());
  if (rows_in_h5_ != n_rows_) PetscCall(rewrite_h5());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SeriesWriter::rewrite_h5() {
  PetscFunctionBeginUser;
  const std::string csv = dir_ + "/series.csv", path = dir_ + "/series.h5", tmp = path + ".tmp";
  hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(file >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot create '%s'", tmp.c_str());
  PetscCall(write_provenance(file));
  const hsize_t n = (hsize_t)n_rows_;
  const std::size_t nc = columns_.size();
  std::vector<hid_t> sets(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    hid_t space = H5Screate_simple(1, &n, nullptr);
    sets[c] = H5Dcreate2(file, columns_[c].c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Sclose(space);
    DEM_H5(sets[c], columns_[c].c_str());
  }
  // Stream the csv in blocks: each block's rows go to every column as one hyperslab.
  std::FILE* f = std::fopen(csv.c_str(), "r");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot read '%s'", csv.c_str());
  constexpr hsize_t kBlock = 4096;
  std::vector<std::vector<double>> block(nc, std::vector<double>(kBlock));
  std::vector<char> line(1 << 16);
  std::vector<double> row;
  hsize_t done = 0, fill = 0;
  bool header = true;
  auto write_block = [&]() -> PetscErrorCode {
    PetscFunctionBeginUser;
    if (fill == 0) PetscFunctionReturn(PETSC_SUCCESS);
    hid_t mem = H5Screate_simple(1, &fill, nullptr);
    for (std::size_t c = 0; c < nc; ++c) {
      hid_t space = H5Dget_space(sets[c]);
      H5Sselect_hyperslab(space, H5S_SELECT_SET, &done, nullptr, &fill, nullptr);
      DEM_H5(H5Dwrite(sets[c], H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, block[c].data()), columns_[c].c_str());
      H5Sclose(space);
    }
    H5Sclose(mem);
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
  for (hid_t d : sets) H5Dclose(d);
  DEM_H5(H5Fclose(file), "close series");
  PetscCheck(std::rename(tmp.c_str(), path.c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot rename '%s'", tmp.c_str());
  rows_in_h5_ = n_rows_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode write_snapshot_file(MPI_Comm comm, const std::string& dir, const SnapshotData& s, std::string& path) {
  PetscFunctionBeginUser;
  char name[64];
  std::snprintf(name, sizeof name, "snap_%09lld.h5", s.step);
  path = dir + "/" + name;
  const std::string tmp = path + ".tmp";
  hid_t file;
  PetscCall(h5_create(comm, tmp, file));
  PetscCall(h5_attr_write(file, "step", (std::int64_t)s.step));
  PetscCall(h5_attr_write(file, "time", s.time));
  PetscCall(write_provenance(file));
  PetscCall(h5_group(file, "bodies"));
  hid_t g = H5Gopen2(file, "bodies", H5P_DEFAULT);
  const std::size_t nb = s.id.size();
  PetscCall(h5_write_rows(comm, g, "id", s.id.data(), nb, 1));
  PetscCall(h5_write_rows(comm, g, "position", s.position.data(), nb, 3));
  PetscCall(h5_write_rows(comm, g, "velocity", s.velocity.data(), nb, 3));
  PetscCall(h5_write_rows(comm, g, "spin", s.spin.data(), nb, 3));
  PetscCall(h5_write_rows(comm, g, "radius", s.radius.data(), nb, 1));
  PetscCall(h5_write_rows(comm, g, "rank", s.rank.data(), nb, 1));
  if (s.with_clumps) {
    PetscCall(h5_write_rows(comm, g, "orientation", s.orientation.data(), nb, 4));
    PetscCall(h5_write_rows(comm, g, "shape", s.shape.data(), nb, 1));
  }
  H5Gclose(g);
  if (s.with_contacts) {
    PetscCall(h5_group(file, "contacts"));
    g = H5Gopen2(file, "contacts", H5P_DEFAULT);
    const std::size_t nc = s.contact_lo.size();
    PetscCall(h5_write_rows(comm, g, "lo", s.contact_lo.data(), nc, 1));
    PetscCall(h5_write_rows(comm, g, "hi", s.contact_hi.data(), nc, 1));
    if (s.with_clumps) {
      PetscCall(h5_write_rows(comm, g, "pebble_lo", s.contact_pebble_lo.data(), nc, 1));
      PetscCall(h5_write_rows(comm, g, "pebble_hi", s.contact_pebble_hi.data(), nc, 1));
    }
    PetscCall(h5_write_rows(comm, g, "point", s.contact_point.data(), nc, 3));
    // Field groups (-output_contact_fields): keys and point always, the rest on request.
    if (s.fields & kFieldsGeometry) PetscCall(h5_write_rows(comm, g, "normal", s.contact_normal.data(), nc, 3));
    if (s.fields & kFieldsForce) {
      PetscCall(h5_write_rows(comm, g, "normal_force", s.contact_fn.data(), nc, 1));
      PetscCall(h5_write_rows(comm, g, "shear_force", s.contact_fs.data(), nc, 3));
    }
    if (s.fields & kFieldsEnergy) {
      PetscCall(h5_write_rows(comm, g, "strain_energy", s.contact_strain.data(), nc, 1));
      PetscCall(h5_write_rows(comm, g, "slip_energy", s.contact_slip.data(), nc, 1));
      PetscCall(h5_write_rows(comm, g, "dashpot_energy", s.contact_dashpot.data(), nc, 1));
    }
    H5Gclose(g);
  }
  if (s.with_bonds) {
    PetscCall(h5_group(file, "bonds"));
    g = H5Gopen2(file, "bonds", H5P_DEFAULT);
    const std::size_t nbd = s.bond_lo.size();
    PetscCall(h5_write_rows(comm, g, "lo", s.bond_lo.data(), nbd, 1));
    PetscCall(h5_write_rows(comm, g, "hi", s.bond_hi.data(), nbd, 1));
    if (s.with_clumps) {
      PetscCall(h5_write_rows(comm, g, "pebble_lo", s.bond_pebble_lo.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "pebble_hi", s.bond_pebble_hi.data(), nbd, 1));
    }
    PetscCall(h5_write_rows(comm, g, "point", s.bond_point.data(), nbd, 3));
    if (s.fields & kFieldsGeometry) {
      PetscCall(h5_write_rows(comm, g, "type", s.bond_type.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "sub", s.bond_sub.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "face", s.bond_face.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "normal", s.bond_normal.data(), nbd, 3));
      PetscCall(h5_write_rows(comm, g, "area", s.bond_area.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "radius", s.bond_radius.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "normal_stiffness", s.bond_kn.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "shear_stiffness", s.bond_ks.data(), nbd, 1));
    }
    if (s.fields & kFieldsForce) {
      PetscCall(h5_write_rows(comm, g, "normal_force", s.bond_fn.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "shear_force", s.bond_fs.data(), nbd, 3));
      PetscCall(h5_write_rows(comm, g, "twisting_moment", s.bond_mt.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "bending_moment", s.bond_mb.data(), nbd, 3));
    }
    if (s.fields & kFieldsEnergy) {
      PetscCall(h5_write_rows(comm, g, "strain_energy", s.bond_strain.data(), nbd, 1));
      PetscCall(h5_write_rows(comm, g, "dashpot_energy", s.bond_dashpot.data(), nbd, 1));
    }
    H5Gclose(g);
  }
  {
    int rank;
    MPI_Comm_rank(comm, &rank);
    PetscCall(h5_group(file, "walls"));
    g = H5Gopen2(file, "walls", H5P_DEFAULT);
    const std::size_t nw = rank == 0 ? s.wall_names.size() : 0;
    PetscCall(h5_write_rows(comm, g, "position", s.wall_position.data(), nw, 3));
    PetscCall(h5_write_rows(comm, g, "force", s.wall_force.data(), nw, 3));
    std::string names;
    for (std::size_t k = 0; k < s.wall_names.size(); ++k) names += (k ? "," : "") + s.wall_names[k];
    PetscCall(h5_attr_write_string(g, "names", names));
    H5Gclose(g);
  }
  for (const auto& write_group : s.module_groups) PetscCall(write_group(comm, file));
  PetscCall(h5_close(file));
  PetscCall(commit_file(comm, tmp, path));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode write_xdmf(MPI_Comm comm, const std::string& dir, const std::vector<std::pair<long long, double>>& snaps,
                          const std::vector<long long>& counts) {
  PetscFunctionBeginUser;
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank != 0) PetscFunctionReturn(PETSC_SUCCESS);
  const std::string path = dir + "/snapshots.xmf", tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  PetscCheck(f, PETSC_COMM_SELF, PETSC_ERR_FILE_OPEN, "Cannot write '%s'", tmp.c_str());
  std::fprintf(f, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n");
  std::fprintf(f, "  <Grid Name=\"bodies\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    char file[64];
    std::snprintf(file, sizeof file, "snap_%09lld.h5", snaps[k].first);
    const long long n = counts[k];
    std::fprintf(f, "   <Grid Name=\"step %lld\" GridType=\"Uniform\">\n    <Time Value=\"%.10g\"/>\n", snaps[k].first, snaps[k].second);
    std::fprintf(f, "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%lld\"/>\n", n);
    std::fprintf(f, "    <Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"%lld 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">%s:/bodies/position</DataItem></Geometry>\n", n, file);
    const char* attrs[][3] = {{"velocity", "Vector", "3"}, {"spin", "Vector", "3"}, {"radius", "Scalar", "1"}};
    for (auto& a : attrs) {
      const bool vec = a[2][0] == '3';
      std::fprintf(f, "    <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"Node\"><DataItem Dimensions=\"%lld%s\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">%s:/bodies/%s</DataItem></Attribute>\n",
                   a[0], a[1], n, vec ? " 3" : "", file, a[0]);
    }
    std::fprintf(f, "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\"%lld\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">%s:/bodies/id</DataItem></Attribute>\n", n, file);
    std::fprintf(f, "    <Attribute Name=\"rank\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\"%lld\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">%s:/bodies/rank</DataItem></Attribute>\n", n, file);
    std::fprintf(f, "   </Grid>\n");
  }
  std::fprintf(f, "  </Grid>\n </Domain>\n</Xdmf>\n");
  std::fclose(f);
  PetscCheck(std::rename(tmp.c_str(), path.c_str()) == 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot rename '%s'", tmp.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
