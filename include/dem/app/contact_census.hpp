#pragma once
/*
 * Contact counts and peak contact forces as the paper counts them (spec §10, A29; Figs 20-22):
 * a *contact* is a touching sphere pair or a bonded one, each once (a bonded pair that also
 * touches is one contact; a BS-N group of 7 sub-bonds with its touching contact is one); its
 * *force* is |F| of the contact force plus the bond force (a BS-N group: the sum of its sub-bonds).
 * Ballast-ballast contacts are counted per pebble pair and per stone pair; box-wall contacts are
 * counted apart, in neither of the paper's two categories.
 *
 * A pair is counted on the rank that owns its lower-id end: the contact lists and the bond lists
 * both keep it there (gid[a] < gid[b]; the pebbles of a stone share its rank, so the pebble
 * pairs of one stone pair are all on one rank), so each pair is seen once.
 */
#include "dem/core/body_store.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/neighbor/pair_list.hpp"

#include <mpi.h>
#include <petscsys.h>

#include <cstdint>
#include <vector>

namespace dem {

struct ContactCensus {
  long long ballast_ballast = 0;     ///< pebble (sphere) pairs of different stones, touching or bonded
  long long stone_pairs = 0;         ///< distinct stone pairs among them
  long long sleeper_ballast = 0;     ///< sphere-sleeper pairs touching or bonded (a BS-N group once)
  long long box_wall = 0;            ///< touching sphere-box wall contacts
  double max_force_ballast_ballast = 0.0;  ///< max over pairs of |contact + bond force| [N]
  double max_force_sleeper_ballast = 0.0;  ///< max over sphere-sleeper pairs of |contact + bond force| [N]
};

/// This rank's part (owned pairs). `body_of_row` maps a contact row to its local body (nullptr:
/// every row is its own body, a sphere scene); `sleeper` is the sleeper's wall index, or -1.
ContactCensus census_contacts(const BodyStore& rows, const std::int32_t* body_of_row, const nbr::PairList& pairs,
                              const nbr::WallPairList& wall_pairs, const nbr::BondLists& bonds, int sleeper);

/// Global census: counts summed, forces maxed (the same on every rank). Collective.
PetscErrorCode reduce_contact_census(MPI_Comm comm, const ContactCensus& mine, ContactCensus& all);

}  // namespace dem
