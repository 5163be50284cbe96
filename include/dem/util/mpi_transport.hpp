#pragma once
/*
 * Halo messages between ranks of one node go through shared memory in one copy each way.
 *
 * Open MPI's shared-memory transport (btl vader) sends a message above its eager limit (4 KiB by
 * default) by a rendezvous: a handshake, then one copy by the kernel (CMA, process_vm_readv), a
 * system call per message. The full stone box's halo forward sends one message of ~19 kB a step
 * to each peer; on the project's 2-core virtual machine the rendezvous cost 11.5 us a step of
 * waiting and 4 us of posting, 5 % of a 2-rank step (docs/benchmarks.md, tenth session). Up to the
 * transport's largest fragment (btl_vader_max_send_size, 32 KiB) a message is then sent eagerly,
 * copied in and out of a shared fragment: 2.3 us of waiting. Larger messages keep the single
 * copy, which is as fast or faster there (S2's 61 kB, the track's).
 *
 * Only a default: a value the user gives (the environment, mpirun --mca, an MCA parameter file)
 * wins. Other MPI libraries ignore the variable. Called in main before MPI starts.
 */
#include <cstdlib>

namespace dem {

inline void prefer_eager_shared_memory_messages() { setenv("OMPI_MCA_btl_vader_eager_limit", "32768", /*overwrite=*/0); }

}  // namespace dem
