#pragma once
/*
 * Thin helpers over parallel HDF5: every rank contributes `rows` rows of a 2-D dataset and the
 * rows are laid out in rank order (offsets from an exclusive scan), written collectively. Files
 * are created under a temporary name and renamed after a successful close, so a crash never leaves
 * a corrupt file under the final name.
 */
#include <hdf5.h>
#include <petscsys.h>
#include "dem/util/error.hpp"

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <utility>
#include <string>
#include <vector>

namespace dem::io {

template <class T> hid_t h5_type();
template <> inline hid_t h5_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> inline hid_t h5_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> inline hid_t h5_type<std::int32_t>() { return H5T_NATIVE_INT32; }

/// Create `path` for collective writing (MPI-IO), its root group described. Collective.
PetscErrorCode h5_create(MPI_Comm comm, const std::string& path, const char* description, hid_t& file);
/// Open `path` read-only for collective reading. Collective.
PetscErrorCode h5_open_read(MPI_Comm comm, const std::string& path, hid_t& file);
/// Close `file` and hand HDF5's free lists back to the heap (h5_release_free_lists).
PetscErrorCode h5_close(hid_t file);
/// Bound HDF5's internal free lists for the whole run. Call once, after MPI is up.
PetscErrorCode h5_bound_free_lists();
/// Free the memory HDF5 keeps on its free lists (H5garbage_collect). Called after every file this
/// code closes: the lists keep one block per distinct size, and the series rewrite and the
/// snapshots ask for a new size each time (the sieve buffer follows the growing row count), so
/// without it rank 0's memory stepped up by 100-250 kB per rewrite up to the lists' 16 MB cap
/// (issue 21's soak).
void h5_release_free_lists();
/// Create group `name` with its `description` attribute (collective).
PetscErrorCode h5_group(hid_t loc, const char* name, const char* description);
/// The `description` attribute of an object (a file's root group, a group).
PetscErrorCode h5_describe(hid_t loc, const char* description);
/// The `units` attribute of the open dataset `dset` (named `name` in messages); a missing or empty
/// `units` is a bug here.
PetscErrorCode h5_set_units(hid_t dset, const char* name, const char* units);

/// The units of a dataset whose columns differ: one entry per column, comma-separated, from runs of
/// (units, columns), e.g. {{"N", 3}, {"1", 3}} -> "N,N,N,1,1,1".
std::string h5_column_units(std::initializer_list<std::pair<const char*, int>> runs);

/// Write a (global rows) x cols dataset in `units`; this rank's `rows` rows go after those of
/// lower ranks.
template <class T>
PetscErrorCode h5_write_rows(MPI_Comm comm, hid_t loc, const char* name, const T* data, std::size_t rows, int cols,
                             const char* units);

/// Write a dataset of shape `dims` in `units` whose whole content rank 0 holds (a replicated table
/// such as the sleeper face bins); the other ranks' `data` is not read. Collective.
template <class T>
PetscErrorCode h5_write_root(MPI_Comm comm, hid_t loc, const char* name, const T* data, const std::vector<hsize_t>& dims,
                             const char* units);

/// Read rows [first, first+count) of a dataset with `cols` columns. Collective.
template <class T>
PetscErrorCode h5_read_rows(MPI_Comm comm, hid_t loc, const char* name, std::size_t first, std::size_t count, int cols,
                            std::vector<T>& out);
/// Number of rows of a dataset (0 if it does not exist).
PetscErrorCode h5_rows(hid_t loc, const char* name, std::size_t& rows);

/// Scalar attributes on an object (the same value from every rank).
PetscErrorCode h5_attr_write(hid_t loc, const char* name, double v);
PetscErrorCode h5_attr_write(hid_t loc, const char* name, std::int64_t v);
PetscErrorCode h5_attr_write_array(hid_t loc, const char* name, const double* v, int n);
PetscErrorCode h5_attr_write_string(hid_t loc, const char* name, const std::string& v);
/// A fixed-length string attribute; `found` false (and v empty) when the attribute is absent.
PetscErrorCode h5_attr_read_string(hid_t loc, const char* name, std::string& v, bool& found);
PetscErrorCode h5_attr_read(hid_t loc, const char* name, double& v);
PetscErrorCode h5_attr_read(hid_t loc, const char* name, std::int64_t& v);
PetscErrorCode h5_attr_read_array(hid_t loc, const char* name, double* v, int n);

/// Run `write` on rank 0 alone (a file only rank 0 writes: the series, the snapshot index) and
/// tell every rank whether it worked, so that a failure there (a full disk, a folder renamed by
/// another run) stops all ranks with one message instead of leaving the others waiting in their
/// next collective. Collective.
PetscErrorCode on_root(MPI_Comm comm, const char* what, const std::function<PetscErrorCode()>& write);

/// Rename tmp to final on rank 0 after every rank closed the file. Collective.
PetscErrorCode commit_file(MPI_Comm comm, const std::string& tmp, const std::string& final_path);

/// mkdir -p on rank 0. Collective.
PetscErrorCode make_dir(MPI_Comm comm, const std::string& dir);
/// The folder of the file `path` that `option` names exists and is writable: checked at start-up,
/// so a run never loses its work at the first write. Collective.
PetscErrorCode check_file_folder(MPI_Comm comm, const char* option, const std::string& path);

}  // namespace dem::io
