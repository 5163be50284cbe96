#include "dem/io/hdf5_util.hpp"

#include <vector>

#include "dem/util/error.hpp"

#include <cerrno>
#include <malloc.h>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

namespace dem::io {

PetscErrorCode h5_create(MPI_Comm comm, const std::string& path, const char* description, hid_t& file) {
  PetscFunctionBeginUser;
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  DEM_H5(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), "H5Pset_fapl_mpio");
  file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  PetscCheck(file >= 0, comm, PETSC_ERR_FILE_OPEN, "Cannot create HDF5 file '%s'", path.c_str());
  PetscCall(h5_describe(file, description));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_open_read(MPI_Comm comm, const std::string& path, hid_t& file) {
  PetscFunctionBeginUser;
  int exists = 0;
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) {
    struct stat st;
    exists = stat(path.c_str(), &st) == 0;
  }
  PetscCallMPI(MPI_Bcast(&exists, 1, MPI_INT, 0, comm));
  PetscCheck(exists, comm, PETSC_ERR_FILE_OPEN, "Cannot open '%s': no such file", path.c_str());
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  DEM_H5(H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL), "H5Pset_fapl_mpio");
  H5E_BEGIN_TRY { file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl); }
  H5E_END_TRY;
  H5Pclose(fapl);
  PetscCheck(file >= 0, comm, PETSC_ERR_FILE_OPEN, "Cannot open '%s' as HDF5 (corrupt or not HDF5)", path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_close(hid_t file) {
  PetscFunctionBeginUser;
  DEM_H5(H5Fclose(file), "H5Fclose");
  h5_release_free_lists();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_bound_free_lists() {
  PetscFunctionBeginUser;
  // Global and per-list limits (bytes) of the regular, array, block and factory free lists. The
  // defaults (1/1, 4/1, 16/1 MB and 16/1 MB) let a long run keep up to ~40 MB of freed HDF5 blocks;
  // 256 kB each is ample for reuse within one file write, and h5_release_free_lists empties them.
  constexpr int kGlobal = 256 * 1024, kList = 64 * 1024;
  DEM_H5(H5set_free_list_limits(kGlobal, kList, kGlobal, kList, kGlobal, kList), "H5set_free_list_limits");
  PetscFunctionReturn(PETSC_SUCCESS);
}

void h5_release_free_lists() {
  (void)H5garbage_collect();
#ifdef __GLIBC__
  // And the heap's free pages back to the system, so the resident size follows what is in use
  // rather than the high-water mark of the last file write.
  (void)malloc_trim(0);
#endif
}

PetscErrorCode h5_group(hid_t loc, const char* name, const char* description) {
  PetscFunctionBeginUser;
  hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(g >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot create HDF5 group '%s'", name);
  const PetscErrorCode err = h5_describe(g, description);
  H5Gclose(g);
  PetscCall(err);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_describe(hid_t loc, const char* description) {
  PetscFunctionBeginUser;
  PetscCheck(description && *description, PETSC_COMM_SELF, PETSC_ERR_PLIB, "HDF5 object written without a description");
  PetscCall(h5_attr_write_string(loc, "description", description));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_set_units(hid_t dset, const char* name, const char* units) {
  PetscFunctionBeginUser;
  PetscCheck(units && *units, PETSC_COMM_SELF, PETSC_ERR_PLIB, "HDF5 dataset '%s' written without units", name);
  PetscCall(h5_attr_write_string(dset, "units", units));
  PetscFunctionReturn(PETSC_SUCCESS);
}

std::string h5_column_units(std::initializer_list<std::pair<const char*, int>> runs) {
  std::string u;
  for (const auto& [units, n] : runs)
    for (int k = 0; k < n; ++k) u += (u.empty() ? "" : ",") + std::string(units);
  return u;
}

template <class T>
PetscErrorCode h5_write_rows(MPI_Comm comm, hid_t loc, const char* name, const T* data, std::size_t rows, int cols,
                             const char* units) {
  PetscFunctionBeginUser;
  unsigned long long mine = rows, offset = 0, total = 0;
  PetscCallMPI(MPI_Exscan(&mine, &offset, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm));
  int rank;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0) offset = 0;
  PetscCallMPI(MPI_Allreduce(&mine, &total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm));
  const int rank_dims = cols == 1 ? 1 : 2;
  hsize_t gdims[2] = {(hsize_t)total, (hsize_t)cols};
  hid_t fspace = H5Screate_simple(rank_dims, gdims, nullptr);
  hid_t dset = H5Dcreate2(loc, name, h5_type<T>(), fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(dset >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot create dataset '%s'", name);
  hsize_t start[2] = {(hsize_t)offset, 0}, count[2] = {(hsize_t)rows, (hsize_t)cols};
  hid_t mspace = H5Screate_simple(rank_dims, count, nullptr);
  if (rows > 0) DEM_H5(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr), name);
  else {
    H5Sselect_none(fspace);
    H5Sselect_none(mspace);
  }
  hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
  DEM_H5(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
  static const T dummy{};
  // An empty dataset has no storage to write to (HDF5 reports an address overflow).
  if (total > 0) DEM_H5(H5Dwrite(dset, h5_type<T>(), mspace, fspace, xfer, rows > 0 ? data : &dummy), name);
  H5Pclose(xfer);
  H5Sclose(mspace);
  H5Sclose(fspace);
  const PetscErrorCode err = h5_set_units(dset, name, units);
  H5Dclose(dset);
  PetscCall(err);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode h5_rows(hid_t loc, const char* name, std::size_t& rows) {
  PetscFunctionBeginUser;
  rows = 0;
  if (H5Lexists(loc, name, H5P_DEFAULT) <= 0) PetscFunctionReturn(PETSC_SUCCESS);
  hid_t dset = H5Dopen2(loc, name, H5P_DEFAULT);
  hid_t space = H5Dget_space(dset);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  rows = (std::size_t)dims[0];
  H5Sclose(space);
  H5Dclose(dset);
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class T>
PetscErrorCode h5_read_rows(MPI_Comm comm, hid_t loc, const char* name, std::size_t first, std::size_t count, int cols,
                            std::vector<T>& out) {
  PetscFunctionBeginUser;
  // Every failure is collective: a damaged dataset (a header HDF5 cannot convert, a short extent)
  // stops every rank with one message instead of one rank's error aborting the job.
  int ok = H5Lexists(loc, name, H5P_DEFAULT) > 0;
  out.resize(count * cols);
  if (ok) {
    hid_t dset = H5Dopen2(loc, name, H5P_DEFAULT);
    hid_t fspace = dset >= 0 ? H5Dget_space(dset) : -1;
    ok = dset >= 0 && fspace >= 0;
    const int rank_dims = ok ? H5Sget_simple_extent_ndims(fspace) : 0;
    hsize_t dims[2] = {0, 0};
    if (ok) ok = rank_dims >= 1 && rank_dims <= 2 && H5Sget_simple_extent_dims(fspace, dims, nullptr) >= 0;
    if (ok) ok = first + count <= dims[0] && (rank_dims == 1 ? cols == 1 : dims[1] == (hsize_t)cols);
    if (ok) {
      hsize_t start[2] = {(hsize_t)first, 0}, cnt[2] = {(hsize_t)count, (hsize_t)cols};
      hid_t mspace = H5Screate_simple(rank_dims, cnt, nullptr);
      if (count > 0) ok = H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr) >= 0;
      else {
        H5Sselect_none(fspace);
        H5Sselect_none(mspace);
      }
      hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
      H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE);
      T dummy{};
      if (ok && dims[0] > 0) ok = H5Dread(dset, h5_type<T>(), mspace, fspace, xfer, count > 0 ? out.data() : &dummy) >= 0;
      H5Pclose(xfer);
      H5Sclose(mspace);
    }
    if (fspace >= 0) H5Sclose(fspace);
    if (dset >= 0) H5Dclose(dset);
  }
  int all = ok;
  PetscCallMPI(MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, comm));
  if (!all) {
    char file[1024] = "?", group[512] = "";
    H5Fget_name(loc, file, sizeof file);
    H5Iget_name(loc, group, sizeof group);
    SETERRQ(comm, PETSC_ERR_FILE_READ, "'%s': cannot read dataset %s/%s (missing, of another shape or type, or damaged)", file,
            std::strcmp(group, "/") == 0 ? "" : group, name);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class T>
PetscErrorCode h5_write_root(MPI_Comm comm, hid_t loc, const char* name, const T* data, const std::vector<hsize_t>& dims,
                             const char* units) {
  PetscFunctionBeginUser;
  int rank;
  MPI_Comm_rank(comm, &rank);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  hid_t fspace = H5Screate_simple((int)dims.size(), dims.data(), nullptr);
  hid_t dset = H5Dcreate2(loc, name, h5_type<T>(), fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(dset >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot create dataset '%s'", name);
  hid_t mspace = H5Screate_simple((int)dims.size(), dims.data(), nullptr);
  if (rank != 0) {
    H5Sselect_none(fspace);
    H5Sselect_none(mspace);
  }
  hid_t xfer = H5Pcreate(H5P_DATASET_XFER);
  DEM_H5(H5Pset_dxpl_mpio(xfer, H5FD_MPIO_COLLECTIVE), "H5Pset_dxpl_mpio");
  static const T dummy{};
  if (total > 0) DEM_H5(H5Dwrite(dset, h5_type<T>(), mspace, fspace, xfer, rank == 0 ? data : &dummy), name);
  H5Pclose(xfer);
  H5Sclose(mspace);
  H5Sclose(fspace);
  const PetscErrorCode err = h5_set_units(dset, name, units);
  H5Dclose(dset);
  PetscCall(err);
  PetscFunctionReturn(PETSC_SUCCESS);
}

template PetscErrorCode h5_write_root<double>(MPI_Comm, hid_t, const char*, const double*, const std::vector<hsize_t>&, const char*);
template PetscErrorCode h5_write_root<std::int64_t>(MPI_Comm, hid_t, const char*, const std::int64_t*, const std::vector<hsize_t>&, const char*);
template PetscErrorCode h5_write_rows<double>(MPI_Comm, hid_t, const char*, const double*, std::size_t, int, const char*);
template PetscErrorCode h5_write_rows<std::int64_t>(MPI_Comm, hid_t, const char*, const std::int64_t*, std::size_t, int, const char*);
template PetscErrorCode h5_write_rows<std::int32_t>(MPI_Comm, hid_t, const char*, const std::int32_t*, std::size_t, int, const char*);
template PetscErrorCode h5_read_rows<double>(MPI_Comm, hid_t, const char*, std::size_t, std::size_t, int, std::vector<double>&);
template PetscErrorCode h5_read_rows<std::int64_t>(MPI_Comm, hid_t, const char*, std::size_t, std::size_t, int,
                                                   std::vector<std::int64_t>&);
template PetscErrorCode h5_read_rows<std::int32_t>(MPI_Comm, hid_t, const char*, std::size_t, std::size_t, int,
                                                   std::vector<std::int32_t>&);

namespace {
template <class T>
PetscErrorCode attr_write(hid_t loc, const char* name, const T* v, int n) {
  PetscFunctionBeginUser;
  hsize_t dims = (hsize_t)n;
  hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dims, nullptr);
  hid_t a = H5Acreate2(loc, name, h5_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(a >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot create attribute '%s'", name);
  DEM_H5(H5Awrite(a, h5_type<T>(), v), name);
  H5Aclose(a);
  H5Sclose(space);
  PetscFunctionReturn(PETSC_SUCCESS);
}
template <class T>
PetscErrorCode attr_read(hid_t loc, const char* name, T* v) {
  PetscFunctionBeginUser;
  PetscCheck(H5Aexists(loc, name) > 0, PETSC_COMM_SELF, PETSC_ERR_FILE_UNEXPECTED, "Missing attribute '%s'", name);
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  DEM_H5(H5Aread(a, h5_type<T>(), v), name);
  H5Aclose(a);
  PetscFunctionReturn(PETSC_SUCCESS);
}
}  // namespace

PetscErrorCode h5_attr_write(hid_t loc, const char* name, double v) { return attr_write(loc, name, &v, 1); }
PetscErrorCode h5_attr_write(hid_t loc, const char* name, std::int64_t v) { return attr_write(loc, name, &v, 1); }
PetscErrorCode h5_attr_write_array(hid_t loc, const char* name, const double* v, int n) { return attr_write(loc, name, v, n); }
PetscErrorCode h5_attr_write_string(hid_t loc, const char* name, const std::string& v) {
  PetscFunctionBeginUser;
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, v.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  PetscCheck(a >= 0, PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "Cannot create attribute '%s'", name);
  DEM_H5(H5Awrite(a, type, v.c_str()), name);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  PetscFunctionReturn(PETSC_SUCCESS);
}
PetscErrorCode h5_attr_read_string(hid_t loc, const char* name, std::string& v, bool& found) {
  PetscFunctionBeginUser;
  v.clear();
  found = H5Aexists(loc, name) > 0;
  if (!found) PetscFunctionReturn(PETSC_SUCCESS);
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  hid_t type = H5Aget_type(a);
  const std::size_t n = H5Tget_size(type);
  std::vector<char> buf(n + 1, '\0');
  hid_t mem = H5Tcopy(H5T_C_S1);
  H5Tset_size(mem, n);
  DEM_H5(H5Aread(a, mem, buf.data()), name);
  H5Tclose(mem);
  H5Tclose(type);
  H5Aclose(a);
  v = buf.data();
  PetscFunctionReturn(PETSC_SUCCESS);
}
PetscErrorCode h5_attr_read(hid_t loc, const char* name, double& v) { return attr_read(loc, name, &v); }
PetscErrorCode h5_attr_read(hid_t loc, const char* name, std::int64_t& v) { return attr_read(loc, name, &v); }
PetscErrorCode h5_attr_read_array(hid_t loc, const char* name, double* v, int n) {
  (void)n;
  return attr_read(loc, name, v);
}

namespace {
/// While rank 0 writes alone: keep the first message of an error instead of letting the run's
/// handler abort the job over a rank-local error, so that on_root can raise it on every rank.
PetscErrorCode keep_first_message(MPI_Comm, int, const char*, const char*, PetscErrorCode n, PetscErrorType p,
                                  const char* mess, void* ctx) {
  std::string& first = *static_cast<std::string*>(ctx);
  if (p == PETSC_ERROR_INITIAL && first.empty() && mess) first = mess;
  return n;
}
}  // namespace

PetscErrorCode on_root(MPI_Comm comm, const char* what, const std::function<PetscErrorCode()>& write) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  int err = 0;
  std::string message;
  if (rank == 0) {
    PetscCall(PetscPushErrorHandler(keep_first_message, &message));
    err = (int)write();
    PetscCall(PetscPopErrorHandler());
  }
  PetscCallMPI(MPI_Bcast(&err, 1, MPI_INT, 0, comm));
  if (err == 0) PetscFunctionReturn(PETSC_SUCCESS);
  int n = (int)message.size();
  PetscCallMPI(MPI_Bcast(&n, 1, MPI_INT, 0, comm));
  message.resize((std::size_t)n);
  if (n > 0) PetscCallMPI(MPI_Bcast(message.data(), n, MPI_CHAR, 0, comm));
  SETERRQ(comm, PETSC_ERR_FILE_WRITE, "rank 0 could not %s: %s", what, message.c_str());
}

PetscErrorCode commit_file(MPI_Comm comm, const std::string& tmp, const std::string& final_path) {
  PetscFunctionBeginUser;
  int rank, ok = 1;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  PetscCallMPI(MPI_Barrier(comm));
  if (rank == 0) ok = std::rename(tmp.c_str(), final_path.c_str()) == 0;
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm));
  PetscCheck(ok, comm, PETSC_ERR_FILE_WRITE, "Cannot rename '%s' to '%s'", tmp.c_str(), final_path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode make_dir(MPI_Comm comm, const std::string& dir) {
  PetscFunctionBeginUser;
  int rank, ok = 1;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  if (rank == 0) {
    std::string cur;
    for (std::size_t k = 0; k <= dir.size(); ++k) {
      if (k == dir.size() || dir[k] == '/') {
        if (!cur.empty() && mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) ok = 0;
      }
      if (k < dir.size()) cur += dir[k];
    }
  }
  // mkdir's EEXIST also means "a file of that name": the path must end up a folder.
  int is_dir = 1;
  if (rank == 0 && ok) {
    struct stat st {};
    is_dir = stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm));
  PetscCallMPI(MPI_Bcast(&is_dir, 1, MPI_INT, 0, comm));
  PetscCheck(ok, comm, PETSC_ERR_FILE_WRITE, "Option -output_dir: cannot create folder '%s'", dir.c_str());
  PetscCheck(is_dir, comm, PETSC_ERR_USER_INPUT, "Option -output_dir '%s' is a file, not a folder: choose another path", dir.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode check_file_folder(MPI_Comm comm, const char* option, const std::string& path) {
  PetscFunctionBeginUser;
  int rank, ok = 1;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::size_t slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  if (rank == 0) {
    struct stat st {};
    ok = stat(folder.c_str(), &st) == 0 && S_ISDIR(st.st_mode) && access(folder.c_str(), W_OK | X_OK) == 0;
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm));
  PetscCheck(ok, comm, PETSC_ERR_FILE_OPEN,
             "Option %s '%s': the folder '%s' does not exist or is not writable (it is not created); create it or choose "
             "another path",
             option, path.c_str(), folder.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
