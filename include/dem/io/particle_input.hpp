#pragma once
/*
 * Initial bodies: read from a text file (one sphere a line, "x y z r" or "id x y z r", '#'
 * comments; the format of ../shared/bench/particles_S1.txt; "id x y z r tag" adds a tag, an integer
 * >= 0 that -fix_tags, -move_tags, -load_tags select) or generated on a jittered lattice.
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
  std::int64_t shape = -1;        ///< clump template (stone files), -1 = a sphere of `radius`
  double sieve_size = 0.0;        ///< a stone's intermediate dimension [m] (its template's scale)
  Quat q = Quat::Identity();      ///< a stone's orientation, body to world
  std::int64_t tag = -1;          ///< the file's tag column (>= 0), -1 when the file has none
};

/// A stone file's header: the templates it names (paths resolved against the file's directory)
/// and the stones' density.
struct StoneFileHeader {
  std::vector<std::string> templates;
  double density = 0.0;
  long long count = 0;
};

/// Read this rank's share of a particle file. Collective: errors (missing or empty file,
/// malformed line with its number, radius <= 0, duplicate ids) are raised on every rank.
PetscErrorCode read_particle_file(MPI_Comm comm, const std::string& path, std::vector<BodySeed>& out);

/// Read this rank's share of a stone file (bed_insertion.hpp writes it). shapes::read_stone_file
/// reads the same format whole on one process (the tools); this reader splits the stone lines over
/// the ranks by byte range, so no rank holds a full-track file:
///   ballastdem-stones 1 / template <path> (one per template, index order) / density <kg/m^3> /
///   stones <n> / n lines "id template sieve_size x y z qw qx qy qz [vx vy vz]".
/// Collective; errors name the file, the line and the value (unknown template index, sieve size
/// <= 0, a quaternion that is not unit within 1e-6, count mismatch, duplicate ids).
PetscErrorCode read_stone_file(MPI_Comm comm, const std::string& path, StoneFileHeader& header, std::vector<BodySeed>& out);

/// Generate the jittered lattice of `opt` (independent of the rank count). Without `keep`: this
/// rank's share of the sites by index; with it: every site for which keep(position) holds.
PetscErrorCode generate_lattice(MPI_Comm comm, const InputOptions& opt, std::vector<BodySeed>& out,
                                const std::function<bool(const Vec3&)>& keep);


}  // namespace dem::io
