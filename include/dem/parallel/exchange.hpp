#pragma once
/*
 * Point-to-point exchange of byte buffers with a known set of peer ranks (the halo neighbours in
 * the time loop, every rank at a repartition). Sizes go first, then the data; messages are posted
 * non-blocking so the order of peers cannot deadlock.
 */
#include <petscsys.h>
#include "dem/util/error.hpp"

#include <vector>

namespace dem::par {

/// Collective over the ranks in `peers` (each peer must list this rank too).
/// send[k] goes to peers[k]; recv[k] receives from peers[k].
PetscErrorCode exchange_buffers(MPI_Comm comm, const std::vector<int>& peers,
                                const std::vector<std::vector<char>>& send,
                                std::vector<std::vector<char>>& recv, int tag);

/// Every rank sends send[r] to rank r (r = 0..size-1, own slot ignored). Collective on comm.
PetscErrorCode exchange_all(MPI_Comm comm, std::vector<std::vector<char>>& send,
                            std::vector<std::vector<char>>& recv, int tag);

}  // namespace dem::par
