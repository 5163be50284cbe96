#pragma once
/*
 * A module: a feature that exists only when a scene uses it (local damping, glue bonds, ...).
 * `Simulation` builds the modules a scene asks for once, at set-up, in a fixed order, and every
 * phase of the step calls the same hook of each module in that order (docs/ARCHITECTURE.md, "Modules").
 * A hook a module does not override does nothing; a scene without modules runs an empty list. One
 * virtual call per phase per step: the hot loops stay templated and inlined inside the module.
 *
 * A module owns its state and reads the shared scene through `Scene` (as a LAMMPS fix holds `lmp`):
 * the bodies and their contact rows, the walls, the grid, the options, time and step.
 */
#include "dem/app/energy.hpp"
#include "dem/app/sleeper_faces.hpp"
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"
#include "dem/core/pebble_store.hpp"
#include "dem/io/options.hpp"
#include "dem/io/particle_input.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/neighbor/pair_list.hpp"
#include "dem/parallel/decomposition.hpp"
#include "dem/physics/timestep.hpp"
#include "dem/physics/wall.hpp"
#include "dem/util/fixed_point.hpp"

#include <petscsys.h>

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace dem {

class Simulation;
namespace io {
struct CheckpointScalars;
struct BondRows;
struct SnapshotData;
}  // namespace io

/// A group of series columns and what gives their values at a row (collective): the run's own,
/// and those of the modules and the track when the scene has them.
struct SeriesGroup {
  std::vector<SeriesColumn> columns;
  std::function<PetscErrorCode(const EnergyReport& report, std::vector<double>& row)> values;
};

/// The shared state of a run as modules see it: references into the `Simulation` that owns it.
struct Scene {
  Simulation& engine;  ///< the services a module may ask for (a fresh neighbour build, the time step, ...)
  const io::RunOptions& opt;
  const MPI_Comm& comm;
  const int& rank;
  BodyStore& bodies;
  PebbleStore& pebbles;  ///< the contact rows of a clump scene
  const ShapeTable& shapes;
  std::vector<Wall>& walls;
  const par::BlockGrid& grid;
  /// Rank-local energy bins of the sleeper faces that the force loops fill (output only): the
  /// SleeperReport module's, nullptr without it.
  SleeperFaceEnergy* const& sleeper_faces;
  const long long& step;
  const double& time;
  const double& dt;

  /// The scene has multi-sphere clumps (its bodies carry the clump fields).
  bool clumps() const { return bodies.clump_fields; }
  /// The spheres the contact lists index: the bodies in a sphere scene, the pebbles with clumps.
  BodyStore& rows() const { return clumps() ? pebbles.rows : bodies; }
  /// Body (local index) of every contact row: a pebble's stone, nullptr in a sphere scene (whose
  /// rows are the bodies). A row reads its body's centroid (its lever-arm reference, spec §0),
  /// velocity, spin and orientation from the body table through it (PebbleStore keeps no copies).
  const std::int32_t* row_bodies() const { return clumps() ? pebbles.body.data() : nullptr; }
  /// Centroid of contact row k's body.
  const Vec3& centroid_of_row(std::size_t k) const { return bodies.x[body_of_row(k)]; }
  /// Pebble-id stride of contact keys: 1 in sphere scenes, kPebbleStride with clumps.
  GlobalId pebble_stride() const { return clumps() ? kPebbleStride : 1; }
  /// Local body of contact row k.
  std::size_t body_of_row(std::size_t k) const { return clumps() ? (std::size_t)pebbles.body[k] : k; }
  /// Block of contact row k's body (by its reference position: ownership as at the last rebuild).
  std::int64_t block_of_row(std::size_t k) const { return grid.block_of(bodies.x_ref[body_of_row(k)]); }
};

/// After the drift of a step (energy tracking on or off).
struct DriftContext {
  bool track;
  EnergyAccumulators& acc;
  const std::array<double, EnergyAccumulators::kCount>& mask;  ///< -energy_debug_skip: 0 for the skipped term
  /// The largest squared displacement of a contact row from its Verlet reference on this rank (the
  /// rebuild decision): the bodies', unless a module moves rows of its own (a clump's pebbles).
  double& max_displacement2;
};

/// The force phase: this evaluation's energy increments and the rank's exact wall sums.
struct ForceContext {
  bool track;  ///< energy is booked at this evaluation
  /// Rank-local increments of this evaluation, summed in phase order (pairs, row-force modules,
  /// walls): slip, dashpot, release, bond break.
  double* increments;
  EnergyAccumulators& acc;  ///< terms a module books at once (local damping)
  const std::array<double, EnergyAccumulators::kCount>& mask;
  std::vector<FixedVec3>& wall_force;   ///< this rank's contact force on each wall (fixed point)
  std::vector<FixedVec3>& wall_torque;  ///< and torque
};

/// The automatic time step's sums (spec T12).
struct StiffnessContext {
  std::vector<phys::BodyStiffness>& rows;  ///< per contact row
  std::vector<long long>& wall_contacts;   ///< per wall: its touching contacts on this rank
  std::vector<double>& wall;               ///< per wall: stiffness beyond its contacts' (summed over ranks)
};

/// The stored energies, exact sums of this rank (kReportFixedScale fixed point).
struct StoredEnergySums {
  Fixed128 contact_strain = 0;
  Fixed128 bond_strain = 0;
};

/// Touching contacts this rank is authoritative for, and the largest |F|^2 among them.
struct ContactCount {
  long long pairs = 0, walls = 0;
  double max_force2 = 0.0;
};

/// A checkpoint's contact records: each touching contact once (by the owner of its lower end, a
/// wall contact by its body's), with the blocks of its two ends' bodies (restart routing).
struct CheckpointContacts {
  std::vector<nbr::HistoryRecord>& records;
  std::vector<std::int64_t>& block_lo;
  std::vector<std::int64_t>& block_hi;
};

/// A snapshot being filled: a module adds its per-record fields (and groups) to `data`.
struct SnapshotContext {
  io::SnapshotData& data;
  bool with_contacts;                                ///< this snapshot has per-contact fields
  const std::function<bool(const Vec3&)>& in_region;  ///< -output_contacts_region
};

class Module {
 public:
  virtual ~Module() = default;
  Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;

  // Set-up.
  /// Halo room beyond 2 r_max the module needs at a fresh start, from the bodies about to be placed [m].
  virtual PetscErrorCode halo_room(const std::vector<io::BodySeed>&, double& room) { room = 0.0; return PETSC_SUCCESS; }
  /// The bodies are on their ranks, before the set-up's force evaluation (collective): a fresh run's
  /// after they are read, a restart's after its rebuild.
  virtual PetscErrorCode bodies_placed() { return PETSC_SUCCESS; }
  /// A restart: the module's scalars from the checkpoint (its records come through list_bond_records).
  virtual PetscErrorCode read_checkpoint(const io::CheckpointScalars&) { return PETSC_SUCCESS; }
  /// Set-up is done (series open, before the first row).
  virtual PetscErrorCode after_setup() { return PETSC_SUCCESS; }

  /// The set-up's force evaluation is done: what it must not have advanced goes back (contacts:
  /// their shear springs and energies; activity, normal and dashpot force stay).
  virtual void after_setup_evaluation() {}

  // The step, in phase order.
  virtual void after_drift(const DriftContext&) {}
  /// The halo is built (owned and ghost bodies in place with their order keys): contact rows
  /// derived from the bodies are made now, before the contact lists (a clump's pebbles; keys of
  /// Morton cell `key_cell`).
  virtual void after_halo_build(double /*key_cell*/) {}
  /// The ghosts `refreshed` (local indices, ascending) were refreshed (a step without rebuild):
  /// rows derived from them follow. The others no list reads (mark_ghosts_in_use).
  virtual void after_halo_forward(const std::vector<std::int32_t>& /*refreshed*/) {}
  /// Mark (in_use[i] = 1) every ghost body i the module's contact or bond lists read, once they are
  /// built: the halo forwards only the marked ones until the next build (par::prune_halo).
  virtual void mark_ghosts_in_use(std::vector<std::uint8_t>& /*in_use*/) const {}
  /// Contact histories through a rebuild. Before migration a module either hands them over as
  /// records (collect_contact_records, counted by travelling_contacts) or keeps them where they
  /// are, named by ids (keep_contacts: no copy; S2's pair contacts); migrate then asks it for the
  /// records of the contacts of bodies that leave (collect_leaving_records), and a repartition
  /// weighs the kept ones by their lo ends. After the halo, list_contacts builds the lists again
  /// from what it kept and the records sorted by key (what arrived, and the modules' own). A
  /// rebuild that does not happen after all (a rebalance that keeps the partition) ends with
  /// discard_kept_contacts.
  virtual std::size_t travelling_contacts() const { return 0; }
  virtual void collect_contact_records(std::vector<nbr::HistoryRecord>&) const {}
  virtual void keep_contacts() {}
  virtual void collect_leaving_records(const std::function<bool(GlobalId body)>& /*leaves*/,
                                       std::vector<nbr::HistoryRecord>&) const {}
  virtual void visit_kept_contact_lo_ends(const std::function<void(GlobalId lo)>&) const {}
  virtual void discard_kept_contacts() {}
  virtual void list_contacts(const std::vector<nbr::HistoryRecord>&) {}
  /// Bond records, the same way (they travel with both ends).
  virtual void collect_bond_records(std::vector<nbr::BondRecord>&) const {}
  /// The widest gap between the surfaces of two rows bonded to each other (unbroken bonds, current
  /// positions); -inf without such bonds. A bond reaches that much beyond a contact: the halo's
  /// ghost rule allows for it at the rebuild (Simulation::rebuild).
  virtual double widest_bonded_gap() const { return -std::numeric_limits<double>::infinity(); }
  virtual void list_bond_records(std::vector<nbr::BondRecord>&) {}
  /// Contact rows that are not bodies start the force phase from zero (a clump's pebbles).
  virtual void reset_row_forces() {}
  /// Forces between contact rows, in module order: the pair contacts, then the bonds.
  virtual void add_row_forces(ForceContext&) {}
  /// Forces of the boundaries on contact rows (wall contacts), after every row force.
  virtual void add_boundary_forces(ForceContext&) {}
  /// Contact rows that are not bodies add their sums onto their bodies (pebbles onto stones).
  virtual void reduce_row_forces() {}
  /// Forces on bodies, after the contact rows are summed onto their bodies.
  virtual void add_body_forces(ForceContext&) {}
  /// The step is done (step and time advanced).
  virtual PetscErrorCode end_of_step() { return PETSC_SUCCESS; }
  /// The run is to end normally after this step's output (the bed at rest).
  virtual bool stop_run() const { return false; }
  /// The run's loop is over, its last series row written, before the final snapshot (collective).
  virtual PetscErrorCode after_run() { return PETSC_SUCCESS; }
  /// The energy budget starts now (after the set-up force evaluation; -train_reset): rank-local
  /// energy tallies go to zero.
  virtual void restart_budget() {}

  // Time step, energy, output.
  virtual void add_stiffness(StiffnessContext&) const {}
  /// The per-row sums of every add_stiffness become per-body sums (rows that are not bodies).
  virtual void stiffness_per_body(std::vector<phys::BodyStiffness>& /*per_row*/) const {}
  virtual void add_stored_energy(StoredEnergySums&) const {}
  virtual void count_contacts(ContactCount&) const {}
  /// Series columns, after the run's own (in module order: the sleeper's, then the track's).
  virtual void add_series_groups(std::vector<SeriesGroup>&) {}
  virtual PetscErrorCode add_snapshot_fields(SnapshotContext&) { return PETSC_SUCCESS; }
  /// Fill the module's checkpoint scalars and records (collective).
  virtual PetscErrorCode write_checkpoint(io::CheckpointScalars&, io::BondRows&) { return PETSC_SUCCESS; }
  virtual void add_checkpoint_contacts(CheckpointContacts&) const {}
  /// Bytes this rank's module state holds.
  virtual double bytes() const { return 0.0; }
};

}  // namespace dem
