#pragma once
/*
 * Initial bodies: read from a text file (one sphere a line, "x y z r" or "id x y z r", '#'
 * comments; the format of ../shared/bench/particles_S1.txt) or generated on a jittered lattice.
 * Both are parallel: each rank reads one byte range of the file (or generates one range of lattice
 * sites) and keeps what it parsed; the caller then migrates bodies to their owners. No rank ever
 * holds the whole set. Ids are the data-line number (1-based) unless the file gives them.
 */
#include "dem/core/types.hpp"
#include "dem/io/options.hpp"

#include <petscsys.h>

#include <functional>
#include <vector>

namespace dem::io {

struct BodySeed {
  GlobalId id;
  Vec3 x;
  double radius;
  Vec3 v;
};

/// Read this rank's share of a particle file. Collective: errors (missing or empty file,
/// malformed line with its number, radius <= 0, duplicate ids) are raised on every rank.
PetscErrorCode read_particle_file(MPI_Comm comm, const std::string& path, std::vector<BodySeed>& out);

/// Generate the jittered lattice of `opt` (independent of the rank count). Without `keep`: this
/// rank's share of the sites by index; with it: every site for which keep(position) holds.
PetscErrorCode generate_lattice(MPI_Comm comm, const InputOptions& opt, std::vector<BodySeed>& out,
                                const std::function<bool(const Vec3&)>& keep);

/// Deterministic uniform number in [0, 1) from (seed, stream, index): counter-based, so any rank
/// can draw any site's numbers without a sequential generator.
double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index);

}  // namespace dem::io
