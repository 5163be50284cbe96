#include "dem/parallel/exchange.hpp"

namespace dem::par {

PetscErrorCode exchange_buffers(MPI_Comm comm, const std::vector<int>& peers,
                                const std::vector<std::vector<char>>& send,
                                std::vector<std::vector<char>>& recv, int tag) {
  PetscFunctionBeginUser;
  const std::size_t np = peers.size();
  recv.assign(np, {});
  std::vector<long long> send_n(np), recv_n(np);
  std::vector<MPI_Request> req(2 * np);
  for (std::size_t k = 0; k < np; ++k) {
    send_n[k] = (long long)send[k].size();
    PetscCallMPI(MPI_Irecv(&recv_n[k], 1, MPI_LONG_LONG, peers[k], tag, comm, &req[k]));
  }
  for (std::size_t k = 0; k < np; ++k)
    PetscCallMPI(MPI_Isend(&send_n[k], 1, MPI_LONG_LONG, peers[k], tag, comm, &req[np + k]));
  PetscCallMPI(MPI_Waitall((int)req.size(), req.data(), MPI_STATUSES_IGNORE));
  req.clear();
  for (std::size_t k = 0; k < np; ++k) {
    recv[k].resize((std::size_t)recv_n[k]);
    if (recv_n[k] > 0) {
      req.emplace_back();
      PetscCallMPI(MPI_Irecv(recv[k].data(), (int)recv_n[k], MPI_BYTE, peers[k], tag + 1, comm, &req.back()));
    }
  }
  for (std::size_t k = 0; k < np; ++k) {
    if (send_n[k] > 0) {
      req.emplace_back();
      PetscCallMPI(MPI_Isend(send[k].data(), (int)send_n[k], MPI_BYTE, peers[k], tag + 1, comm, &req.back()));
    }
  }
  if (!req.empty()) PetscCallMPI(MPI_Waitall((int)req.size(), req.data(), MPI_STATUSES_IGNORE));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode exchange_all(MPI_Comm comm, std::vector<std::vector<char>>& send,
                            std::vector<std::vector<char>>& recv, int tag) {
  PetscFunctionBeginUser;
  int size, rank;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  std::vector<int> peers;
  std::vector<std::vector<char>> s;
  for (int r = 0; r < size; ++r) {
    if (r == rank) continue;
    peers.push_back(r);
    s.push_back(std::move(send[r]));
  }
  std::vector<std::vector<char>> rr;
  PetscCall(exchange_buffers(comm, peers, s, rr, tag));
  recv.assign(size, {});
  for (std::size_t k = 0; k < peers.size(); ++k) recv[peers[k]] = std::move(rr[k]);
  recv[rank] = std::move(send[rank]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::par
