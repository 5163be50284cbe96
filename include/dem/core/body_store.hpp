#pragma once
/*
 * BodyStore: the one table of per-body fields (structure of arrays), owned bodies first, ghosts
 * after them. Each field is declared once in for_each_field() with its communication roles; resize,
 * migration, the halo, HDF5 output and checkpoints all iterate that list (LAMMPS `fields_*` style).
 *
 * A body is a rigid body: mass, centroid, orientation, principal inertia, velocity and spin. The
 * spheres (pebbles) fixed in its frame are described by its `shape`: -1 is one sphere of `radius` at
 * the centroid; a shape id >= 0 is a clump template of the replicated ShapeTable (clump_shapes.hpp),
 * scaled by `scale`, whose pebbles the PebbleStore expands for the contact loops. A clump's
 * `radius` is its bounding radius (halo width, cell sizes), its rotation state the world angular
 * momentum `angmom` (an asymmetric body's spin is not a state: w = R I^-1 R^T L).
 */
#include "dem/core/types.hpp"

#include <cstddef>
#include <cstring>
#include <vector>

namespace dem {

/// Communication roles of a field (bit flags).
enum FieldRole : unsigned {
  kExchange = 1u << 0,  ///< travels with a migrating body
  kGhost = 1u << 1,     ///< copied to a new ghost at a halo build
  kForward = 1u << 2,   ///< refreshed on ghosts every step
  kRestart = 1u << 3,   ///< written to and read from checkpoints
  kOutput = 1u << 4,    ///< written in snapshots
  kForwardClump = 1u << 5,  ///< refreshed on ghosts every step only when the scene has clumps
};

struct BodyStore {
  std::size_t n_owned = 0;  ///< bodies [0, n_owned) are owned, the rest are ghosts
  /// The table has the clump fields (shape, scale, angular_momentum, orientation_reference). A
  /// sphere scene clears this before the first resize: it then stores, ships, checkpoints and
  /// outputs none of them (LAMMPS's per-style field lists).
  bool clump_fields = true;
  /// The table has the `tag` field: the bodies came from a particle or stone file with a tag
  /// column (or a checkpoint of such a run). Otherwise nothing stores or ships a tag.
  bool tag_field = false;

  std::vector<GlobalId> gid;
  std::vector<Vec3> x;        ///< centroid [m]
  std::vector<Vec3> v;        ///< velocity [m/s] (half-step inside a step, full-step between steps)
  std::vector<Vec3> w;        ///< spin [rad/s], world frame
  std::vector<Quat> q;        ///< orientation, body to world
  std::vector<Vec3> force;    ///< total force of the last evaluation [N]
  std::vector<Vec3> torque;   ///< total torque of the last evaluation [N m]
  std::vector<Vec3> force_damp;  ///< local damping part of `force` [N]
  std::vector<Vec3> x_ref;    ///< position at the last neighbour build (Verlet reference) [m]
  std::vector<double> radius; ///< radius of the body's sphere [m]
  std::vector<double> mass;   ///< [kg]
  std::vector<Vec3> inertia;  ///< principal moments of inertia [kg m^2]
  std::vector<double> inv_mass;     ///< 1/mass (the kicks multiply; divisions dominate otherwise)
  std::vector<double> inv_inertia;  ///< 1/I of a sphere's isotropic inertia
  std::vector<std::uint64_t> order_key;  ///< Morton code of x_ref (nbr/order_key.hpp), set at rebuilds
  // Clump fields (only with clump_fields):
  std::vector<std::int64_t> shape;  ///< clump template id, -1 = a single sphere
  std::vector<double> scale;        ///< length scale of the template (clumps; 1 for spheres)
  std::vector<Vec3> angmom;         ///< world angular momentum at the half step (clumps only) [kg m^2/s]
  std::vector<Quat> q_ref;          ///< orientation at the last neighbour build (clumps' pebble references)
  std::vector<std::int64_t> tag;    ///< the input file's tag (only with tag_field): -fix_tags, -move_tags, -load_tags
  std::vector<std::int8_t> image;   ///< periodic image code of a ghost (core/periodic.hpp); 0 for owned bodies

  std::size_t size() const { return gid.size(); }
  std::size_t n_ghost() const { return gid.size() - n_owned; }

  /// Visit every field as (name, vector, roles).
  template <class Visitor>
  void for_each_field(Visitor&& visit) {
    visit("gid", gid, kExchange | kGhost | kRestart | kOutput);
    visit("position", x, kExchange | kGhost | kForward | kRestart | kOutput);
    visit("velocity", v, kExchange | kGhost | kForward | kRestart | kOutput);
    visit("spin", w, kExchange | kGhost | kForward | kRestart | kOutput);
    // A sphere's contacts do not depend on its orientation: it is forwarded only for clumps.
    visit("orientation", q, kExchange | kGhost | kForwardClump | kRestart | kOutput);
    visit("force", force, kExchange | kRestart);
    visit("torque", torque, kExchange | kRestart);
    // Local (Cundall) damping force of the last evaluation: the trapezoidal work of the next drift.
    visit("damping_force", force_damp, kExchange | kRestart);
    // The Verlet reference decides pair listing and ownership at a rebuild, also for ghosts.
    visit("verlet_reference", x_ref, kExchange | kGhost | kRestart);
    visit("radius", radius, kExchange | kGhost | kRestart | kOutput);
    visit("mass", mass, kExchange | kGhost | kRestart);
    visit("inertia", inertia, kExchange | kGhost | kRestart);
    visit("inverse_mass", inv_mass, kExchange | kRestart);
    visit("inverse_inertia", inv_inertia, kExchange | kRestart);
    // Derived from x_ref at every rebuild on every rank (owned and ghosts): never communicated.
    visit("order_key", order_key, 0u);
    if (clump_fields) {
      visit("shape", shape, kExchange | kGhost | kRestart | kOutput);
      visit("scale", scale, kExchange | kGhost | kRestart | kOutput);
      visit("angular_momentum", angmom, kExchange | kRestart);
      visit("orientation_reference", q_ref, kExchange | kGhost | kRestart);
    }
    // Group membership by tag is decided on the owner: the tag travels with a body, never to ghosts.
    if (tag_field) visit("tag", tag, kExchange | kRestart | kOutput);
    // Set by the halo for each ghost it receives (a body may arrive as a plain ghost and as an
    // image); never communicated as a field.
    visit("image", image, 0u);
  }

  /// Units of a field as files record them (UDUNITS spelling; "1" dimensionless, "none" an id or
  /// code); nullptr for a name that is not a field. Kept beside for_each_field: a new field with
  /// kRestart or kOutput needs its units here (a checkpoint without them is refused as a bug).
  static const char* units_of(const char* field) {
    static const struct { const char* name; const char* units; } table[] = {
        {"gid", "none"}, {"position", "m"}, {"velocity", "m/s"}, {"spin", "rad/s"}, {"orientation", "1"},
        {"force", "N"}, {"torque", "N m"}, {"damping_force", "N"}, {"verlet_reference", "m"}, {"radius", "m"},
        {"mass", "kg"}, {"inertia", "kg m^2"}, {"inverse_mass", "1/kg"}, {"inverse_inertia", "1/(kg m^2)"},
        {"order_key", "none"}, {"shape", "none"}, {"scale", "1"}, {"angular_momentum", "kg m^2/s"},
        {"orientation_reference", "1"}, {"tag", "none"}, {"image", "none"}};
    for (const auto& f : table)
      if (std::strcmp(f.name, field) == 0) return f.units;
    return nullptr;
  }

  void resize(std::size_t n) {
    for_each_field([n](const char*, auto& vec, unsigned) { vec.resize(n); });
  }
  void reserve(std::size_t n) {
    for_each_field([n](const char*, auto& vec, unsigned) { vec.reserve(n); });
  }
  /// Drop all ghosts (keeps owned bodies).
  void clear_ghosts() { resize(n_owned); }

  /// The raw rows of one field: row i is bytes [i * size, (i + 1) * size) from data.
  struct Column {
    char* data;
    std::size_t size;
  };
  /// The fields with any of `roles`, in for_each_field order (valid until the next resize).
  std::vector<Column> columns(unsigned roles) {
    std::vector<Column> out;
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (r & roles) out.push_back({reinterpret_cast<char*>(vec.data()), sizeof(typename std::decay_t<decltype(vec)>::value_type)});
    });
    return out;
  }

  /// Bytes one body occupies in a message carrying fields with any of `roles`.
  std::size_t packed_size(unsigned roles) {
    std::size_t s = 0;
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (r & roles) s += sizeof(typename std::decay_t<decltype(vec)>::value_type);
    });
    return s;
  }
  /// Append body i's fields with `roles` to buf.
  void pack(std::size_t i, unsigned roles, std::vector<char>& buf) {
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (!(r & roles)) return;
      using T = typename std::decay_t<decltype(vec)>::value_type;
      const std::size_t off = buf.size();
      buf.resize(off + sizeof(T));
      std::memcpy(buf.data() + off, &vec[i], sizeof(T));
    });
  }
  /// Read one body's fields with `roles` from p into slot i; returns the advanced pointer.
  const char* unpack(std::size_t i, unsigned roles, const char* p) {
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (!(r & roles)) return;
      using T = typename std::decay_t<decltype(vec)>::value_type;
      std::memcpy(static_cast<void*>(&vec[i]), p, sizeof(T));
      p += sizeof(T);
    });
    return p;
  }
  /// Keep owned bodies whose `keep[i]` is true, in order (ghosts are dropped).
  void compact_owned(const std::vector<char>& keep);
  /// Reorder owned bodies by `order` (a permutation of [0, n_owned)); ghosts are dropped.
  void permute_owned(const std::vector<std::size_t>& order);
  /// Bytes held by the table (capacity), for memory reports.
  std::size_t bytes() ;
};

}  // namespace dem
