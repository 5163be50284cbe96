#include "dem/parallel/migration.hpp"

namespace dem::par {

MigrationPlan::MigrationPlan(int rank, int size, std::vector<int> peers, const std::vector<int>& new_owner,
                             const BodyStore& bodies, long long step)
    : peers_(std::move(peers)), keep_(bodies.n_owned, 1) {
  std::vector<int> slot((std::size_t)size, -1);
  for (std::size_t k = 0; k < peers_.size(); ++k) slot[(std::size_t)peers_[k]] = (int)k;
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    const int dest = new_owner[i];
    if (dest == rank) continue;
    // Between rebuilds a body moves less than skin / 2, so its new owner is always a halo peer.
    if (slot[(std::size_t)dest] < 0)
      DEM_ABORT("body %lld at step %lld must move to rank %d, which is not a neighbour of rank %d", (long long)bodies.gid[i], step,
                dest, rank);
    keep_[i] = 0;
    leaving_rows_.push_back(i);
    leaving_slot_.push_back(slot[(std::size_t)dest]);
    slot_of_[bodies.gid[i]] = slot[(std::size_t)dest];
  }
}

}  // namespace dem::par
