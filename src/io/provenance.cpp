#include "dem/io/provenance.hpp"

#include "dem/io/hdf5_util.hpp"

#include <ctime>
#include <sstream>
#include <vector>

namespace dem::io {

namespace {
Provenance g_provenance;

PetscErrorCode bcast_string(MPI_Comm comm, std::string& s) {
  PetscFunctionBeginUser;
  long long n = (long long)s.size();
  PetscCallMPI(MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, comm));
  s.resize((std::size_t)n);
  if (n > 0) PetscCallMPI(MPI_Bcast(s.data(), (int)n, MPI_CHAR, 0, comm));
  PetscFunctionReturn(PETSC_SUCCESS);
}
}  // namespace

PetscErrorCode collect_provenance(MPI_Comm comm) {
  PetscFunctionBeginUser;
  Provenance p;
  char* all = nullptr;
  PetscCall(PetscOptionsGetAll(nullptr, &all));
  p.options = all ? all : "";
  PetscCall(PetscFree(all));
  // An attribute lives in the object header (64 KiB): a longer option set is cut, and says so.
  constexpr std::size_t kMax = 60000;
  if (p.options.size() > kMax) p.options = p.options.substr(0, kMax) + " ... (cut)";
  p.version = code_version();
  char host[MPI_MAX_PROCESSOR_NAME] = "";
  int len = 0;
  PetscCallMPI(MPI_Get_processor_name(host, &len));
  p.host = std::string(host, (std::size_t)len);
  char date[32] = "";
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  p.date = date;
  int size = 1;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  p.ranks = size;
  // Rank 0's values everywhere: collective HDF5 files need the same attribute on every rank.
  PetscCall(bcast_string(comm, p.options));
  PetscCall(bcast_string(comm, p.host));
  PetscCall(bcast_string(comm, p.date));
  g_provenance = std::move(p);
  PetscFunctionReturn(PETSC_SUCCESS);
}

const Provenance& run_provenance() { return g_provenance; }

PetscErrorCode write_provenance(hid_t file) {
  PetscFunctionBeginUser;
  const Provenance& p = g_provenance;
  if (p.ranks == 0) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(h5_attr_write_string(file, "provenance_options", p.options));
  PetscCall(h5_attr_write_string(file, "provenance_version", p.version));
  PetscCall(h5_attr_write_string(file, "provenance_host", p.host));
  PetscCall(h5_attr_write_string(file, "provenance_date", p.date));
  PetscCall(h5_attr_write(file, "provenance_ranks", p.ranks));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void option_in(const std::string& options, const std::string& name, std::string& value, bool& found) {
  std::istringstream in(options);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  found = false;
  value.clear();
  // PETSc lists each option once, its last value: take the last occurrence anyway.
  for (std::size_t k = 0; k < words.size(); ++k) {
    if (words[k] != name) continue;
    found = true;
    const bool has_value = k + 1 < words.size() && !(words[k + 1].size() > 1 && words[k + 1][0] == '-' &&
                                                    !(words[k + 1][1] >= '0' && words[k + 1][1] <= '9') && words[k + 1][1] != '.');
    value = has_value ? words[k + 1] : "";
  }
}

}  // namespace dem::io
