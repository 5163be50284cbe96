#include "dem/util/fixed_point.hpp"

namespace dem {

int allreduce_fixed(MPI_Comm comm, Fixed128* values, int n) {
  int size;
  MPI_Comm_size(comm, &size);
  if (size == 1) return MPI_SUCCESS;
  std::vector<Fixed128> all((std::size_t)n * size);
  int rc = MPI_Allgather(values, n * (int)sizeof(Fixed128), MPI_BYTE, all.data(), n * (int)sizeof(Fixed128), MPI_BYTE, comm);
  if (rc != MPI_SUCCESS) return rc;
  for (int k = 0; k < n; ++k) {
    Fixed128 s = 0;
    for (int r = 0; r < size; ++r) s += all[(std::size_t)r * n + k];
    values[k] = s;
  }
  return MPI_SUCCESS;
}

}  // namespace dem
