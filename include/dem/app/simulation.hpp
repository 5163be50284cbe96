#pragma once
/*
 * Simulation: owns the stores, the walls, the communication plans and the modules the scene uses
 * (app/module.hpp), and runs the step sequence (docs/ARCHITECTURE.md), calling each phase's hook
 * of every module in their fixed order:
 *   1. kick (half) + drift of owned bodies and dynamic walls; the modules' after_drift
 *   2. collective rebuild decision: migrate (+ repartition), halo build, pair lists, the modules'
 *      bond lists; else halo forward
 *   3. forces: gravity, the modules' row forces (pair contacts in canonical order, bonds), their
 *      boundary forces (wall contacts), their body forces (local damping); exact wall-force reduction
 *   4. the second half kick is left pending (merged into the next step's first: leapfrog form);
 *      the modules' end_of_step (bonding at a step, the load-case protocol)
 *   5. series / snapshots / checkpoint / progress
 * It is the only class that calls every layer.
 */
#include "dem/app/bonding.hpp"
#include "dem/app/energy.hpp"
#include "dem/app/module.hpp"
#include "dem/app/progress_table.hpp"
#include "dem/app/sleeper_faces.hpp"
#include "dem/app/walls.hpp"
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"
#include "dem/core/pebble_store.hpp"
#include "dem/io/options.hpp"
#include "dem/io/particle_input.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/neighbor/pair_list.hpp"
#include "dem/parallel/decomposition.hpp"
#include "dem/parallel/halo.hpp"
#include "dem/util/fixed_point.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

namespace dem::io {
struct BondRows;  // io/checkpoint.hpp
}  // namespace dem::io

namespace dem {

namespace io { class SeriesWriter; class SnapshotIndex; struct SnapshotData; }
class GlueBonds;
class LoadCase;
class PairContacts;
class WallContacts;
class SleeperReport;

/// The bed as bed preparation sees it (Simulation::bed_report).
struct BedReport {
  double kinetic = 0.0;       ///< E_kin of bodies and dynamic walls [J]
  double potential = 0.0;     ///< sum m |g| h, h the centroid height above the box floor along gravity [J]
  double surface = 0.0;       ///< mean over a grid of columns (edge 2 x mean body radius) of the highest sphere or pebble top, columns under the sleeper left out [m]
  double sleeper_bottom = 0.0;  ///< lowest point of the sleeper's bounding box [m]; NaN without a sleeper
  double solid_volume = 0.0;  ///< true volume of the stones (template mesh; spheres 4/3 pi r^3) [m^3]
  double bulk_volume = 0.0;   ///< footprint x (surface - floor) minus the sleeper below the surface [m^3]
  double porosity = 0.0;      ///< 1 - solid / bulk
  /// Interior porosity (with `interior`), away from the loose layers at the walls and the surface:
  /// the window is the footprint inset by `window_inset` from each side wall, from the floor +
  /// inset to the surface - inset, and without the sleeper grown by the inset (the loose layer at
  /// its faces, as at the walls). Its volume and solid volume is counted on a fixed grid of points (spacing
  /// window_inset / 20, cell centres from the window's low corner): a point is solid if it lies in
  /// a pebble (sphere) of a stone, so stones cut by the window count with their part inside, and
  /// the integer count makes it the same on any rank count. The pebble union is the stone's shape
  /// as the contacts see it (within 3 % of the template volume at the default resolution).
  double window_inset = 0.0;     ///< 2 x the mean body radius (a mean stone size) [m]
  double window_solid = 0.0;     ///< solid volume in the window [m^3]
  double window_volume = 0.0;    ///< window grid points outside the grown sleeper x spacing^3 [m^3]
  double window_porosity = 0.0;  ///< 1 - window_solid / window_volume (0 if the window is empty)
};

class Simulation {
 public:
  Simulation();
  ~Simulation();

  /// Read bodies (or a checkpoint), partition, build lists, compute initial forces. Collective.
  PetscErrorCode setup(MPI_Comm comm, const io::RunOptions& opt);
  /// Run `opt.time.steps` steps (counted from step 0, so a restart continues to the same end).
  PetscErrorCode run();
  /// Advance one step. Collective.
  PetscErrorCode step();
  /// Global energy report now. Collective.
  PetscErrorCode energy_report(EnergyReport& r);
  /// State of the bed for preparation (collective): kinetic and potential energy (above the box
  /// floor, along gravity), the surface height, solid and bulk volume and porosity.
  PetscErrorCode bed_report(BedReport& r, bool interior = false);
  /// Write a checkpoint to `path` (temporary name, then rename). Collective.
  PetscErrorCode write_checkpoint(const std::string& path);
  /// Write the final text dump "id radius x y z vx vy vz" (rank 0 gathers in id order). Collective.
  PetscErrorCode write_text_dump(const std::string& path);
  /// Write a snapshot file (bodies and per-contact fields). Collective.
  PetscErrorCode write_snapshot();
  /// The walls as triangles (planes clipped to the domain) into a snapshot (ParaView's walls grid).
  void append_wall_surfaces(io::SnapshotData& s) const;
  /// Glue the bed now (GlueBonds::create_bonds; -bond_create never leaves it to a driver). Once
  /// per run; refused in a scene without glue. Collective.
  PetscErrorCode create_bonds();

  // Read access for tests and output.
  const BodyStore& bodies() const { return bodies_; }
  bool has_clumps() const { return clumps(); }
  const ShapeTable& shapes() const { return shapes_; }
  /// Pebble-id stride of contact keys: 1 in sphere scenes, kPebbleStride with clumps.
  GlobalId pebble_stride() const { return clumps() ? kPebbleStride : 1; }
  /// The body fields the halo forward refreshes every step: a stone's orientation too.
  unsigned forward_roles() const { return clumps() ? kForward | kForwardClump : kForward; }
  const std::vector<Wall>& walls() const { return walls_; }
  /// Wall k's applied force at time t: its own and the train load's.
  Vec3 applied_force(std::size_t wall, double t) const;
  /// Simulation time of the train load's t = 0 (-train_start; TrainOptions::start); NaN without it.
  double train_origin() const;
  /// The train load's cycle number now (0-based; negative in ramp and hold; NaN without it). On a
  /// track: at the last sleeper, which the load reaches last, so the run's end after -train_cycles
  /// cycles comes when every sleeper had them all.
  double train_cycle() const;
  /// The train load's cycles have started (and the protocol's bonding and reset are done).
  bool cycles_started() const;
  /// Sleeper height when the cycles started [m]; NaN before. Settlement = this - the height now.
  double settlement_reference() const {
    const int s = sleeper_wall();
    return s >= 0 ? walls_[(std::size_t)s].settlement_z0 : std::numeric_limits<double>::quiet_NaN();
  }
  /// The contact lists (the PairContacts and WallContacts modules'; empty without walls).
  const nbr::PairList& pairs() const;
  const nbr::WallPairList& wall_pairs() const;
  /// The glue bonds' lists (empty in a scene without glue).
  const nbr::BondLists& bonds() const;
  bool bonds_created() const;
  /// Critical bonding size D of the glue, 0 before bonds are created [m].
  double critical_size() const { return glue().layer.critical; }
  const GlueReport& glue() const;
  /// Global bond census (each bond once; zero without glue). Collective.
  PetscErrorCode count_bonds(BondCensus& c, long long& broken);
  const par::BlockGrid& grid() const { return grid_; }
  const std::vector<int>& block_owner() const { return block_owner_; }
  const io::RunOptions& options() const { return opt_; }
  long long step_index() const { return step_; }
  double time() const { return time_; }
  double dt() const { return dt_; }
  long long rebuilds() const { return rebuilds_; }
  long long repartitions() const { return repartitions_; }
  /// A glue bond stretched beyond the halo's room (a warning was printed once).
  bool warned_stretched_bond() const { return warned_stretched_bond_; }
  MPI_Comm comm() const { return comm_; }
  /// Global count of touching contacts (sphere-sphere, sphere-wall). Collective.
  PetscErrorCode count_contacts(long long& pairs, long long& walls, double& max_force);
  /// Global body count and total momentum. Collective.
  PetscErrorCode totals(long long& n, Vec3& momentum);
  /// Force a repartition now (tests). Collective.
  PetscErrorCode repartition_now();
  /// Bytes per owned body held by this rank's stores and lists.
  double bytes_per_body();
  /// Full-step velocity and spin of owned body i (stored velocities are at the half step).
  Vec3 full_velocity(std::size_t i) const;
  Vec3 full_spin(std::size_t i) const;
  /// Angular momentum of owned body i about its centroid, world frame, at the full step.
  Vec3 full_angular_momentum(std::size_t i) const;
  /// Full-step velocity and spin of wall k.
  Vec3 wall_full_velocity(std::size_t k) const;
  Vec3 wall_full_spin(std::size_t k) const;
  /// The energy report of the last series row.
  const EnergyReport& last_report() const { return last_report_; }
  /// Sleeper contacts, bonds and accumulated energy bins by face, global (app/sleeper_faces.hpp);
  /// an empty table without a sleeper. Collective.
  PetscErrorCode sleeper_face_table(SleeperFaceTable& t);

  // Services for modules (app/module.hpp), all collective.
  /// A fresh neighbour build: positions become the Verlet references; records travel with bodies.
  PetscErrorCode rebuild();
  /// New work that the partition has not seen (the bonds): repartition now if the imbalance
  /// exceeds kNewWorkImbalance (or a lower -domain_max_imbalance), or the ballast-sleeper bonds sit
  /// on few ranks, and the new partition halves the excess (par::new_work_needs_partition,
  /// par::keep_new_work_partition); the lists are rebuilt after a repartition. A repartition moves
  /// bodies, not the trajectory (bitwise on any rank count), and bonds appear once, so the check is tight.
  PetscErrorCode rebalance_for_new_work();
  static constexpr double kNewWorkImbalance = 1.02;
  /// Bonds are stiff: the automatic time step follows the new estimate from the next step; a
  /// -time_dt above it is refused (unless -time_force_dt).
  PetscErrorCode retime_after_bonding();
  /// A new energy budget from the state now: accumulators to zero, baseline = the stored energies,
  /// the sleeper-face bins emptied (the load case's -train_reset).
  PetscErrorCode restart_energy_budget();
  double r_max() const { return r_max_; }         ///< largest (bounding) radius [m]
  double halo_width() const { return halo_width_; }  ///< block edge at least, order-key scale [m]
  /// The widest gap two bonded rows may have and still lie in neighbouring blocks on any partition:
  /// the blocks' smallest edge less twice the largest radius [m].
  double bonded_gap_room() const { return grid_.edge.minCoeff() - 2.0 * r_max_; }
  /// Box footprint x (top - floor) minus the part of box walls (the sleeper) inside it [m^3].
  double bed_volume_below(double top) const;

 private:
  /// The modules this scene uses, in their fixed order (once, at set-up).
  /// `initial_walls`: the walls as the options build them (a restart moves walls_ after).
  void build_modules(bool bonded_bed, const std::vector<Wall>& initial_walls);
  PetscErrorCode setup_fresh();
  PetscErrorCode setup_restart();
  PetscErrorCode check_restart_bodies();  ///< a checkpoint's bodies are sane, or the first bad one is named
  /// A restart of a bonded bed: the glue options named now must be those the bonds were made with
  /// (`stored`: the checkpoint's provenance_options).
  PetscErrorCode check_glue_options(const std::string& stored) const;
  /// A fresh start: no two bodies overlap by more than -input_max_overlap of the smaller radius.
  PetscErrorCode check_start_overlaps();
  /// With the six box walls: every body's centre inside the box, and no radius beyond the box's
  /// extent (collective error naming the lowest such id).
  PetscErrorCode check_bodies_in_box();
  par::WorkWeights work_weights() const { return par::work_weights(clumps()); }
  /// Block -> rank map from METIS on the bodies' positions and, at a restart, the blocks of the
  /// contacts and bonds read with them (the lo end's block; a bond to a wall weighs as one).
  /// Collective.
  PetscErrorCode partition_by_positions(const std::vector<Vec3>& positions, const std::vector<std::int64_t>& contact_blocks = {},
                                        const io::BondRows* bonds = nullptr);
  PetscErrorCode reduce_wall_forces();
  bool any_moving_wall() const;
  /// Rebuild from the given records without new references (a restart, after a repartition).
  /// `widest_bonded_gap`: measure_bonded_gap() of the lists the records came from, NaN where there
  /// were none (a restart).
  PetscErrorCode rebuild_from(std::vector<nbr::HistoryRecord> records, std::vector<nbr::BondRecord> bond_records,
                              double widest_bonded_gap = std::numeric_limits<double>::quiet_NaN());
  /// The sphere-box ghost rule of the next halo (par::build_halo's r_max and extra): r_max, and how
  /// far the widest bonded gap reaches beyond the contact reach; r_max 0 (the block boxes alone)
  /// where bodies are bonded and that gap is not known (NaN: a restart's first rebuild).
  PetscErrorCode sphere_box_rule(const std::vector<nbr::BondRecord>& bond_records, double widest_bonded_gap, double& r_max,
                                 double& extra);
  /// From now on forward only the ghosts the modules' lists read (par::prune_halo): at the first
  /// forward after a build, once every list (the bonds created after it too) is made. Collective.
  PetscErrorCode prune_halo_to_lists();
  /// The widest gap between bonded rows over all ranks (Module::widest_bonded_gap), from the
  /// current lists. Collective.
  PetscErrorCode measure_bonded_gap(double& widest);
  /// Records of the current lists that travel with bodies: contact histories, the modules' bonds.
  void collect_travelling_records(std::vector<nbr::HistoryRecord>& records, std::vector<nbr::BondRecord>& bond_records) const;
  PetscErrorCode migrate(bool all_to_all, std::vector<nbr::HistoryRecord>& records, std::vector<nbr::BondRecord>& bond_records);
  /// Repartition if the imbalance exceeds `threshold` (0: -domain_max_imbalance; checked every
  /// -domain_check_every rebuilds, or now with check_now; always with force) and, with
  /// must_halve_excess, only if the new partition removes at least half the excess over 1 (a
  /// partition METIS cannot improve much is not worth moving the bodies). Migrates bodies and the
  /// records. The contacts weigh at their records' lo ends, or at `contact_lo_ends` where given
  /// (the set-up's contacts, which have no history to carry yet).
  PetscErrorCode maybe_repartition(std::vector<nbr::HistoryRecord>& records, std::vector<nbr::BondRecord>& bond_records,
                                   bool force, bool check_now, double threshold = 0.0, bool must_halve_excess = false,
                                   const std::vector<GlobalId>* contact_lo_ends = nullptr);
  /// METIS constraints of the next partition: 2 (the total, the ballast-sleeper bonds apart) in a
  /// stone scene with such bonds on some rank (`wall_bonds_here`: this rank's), else 1. Collective.
  PetscErrorCode partition_constraints(long long wall_bonds_here, int& ncon) const;
  PetscErrorCode compute_forces(bool accumulate, bool reset_owned);
  /// Bodies from the -input_stones file (templates into shapes_). Collective.
  PetscErrorCode read_stones(std::vector<io::BodySeed>& seeds, double& density);
  /// The scene has multi-sphere clumps: its bodies carry the clump fields (set at set-up).
  bool clumps() const { return bodies_.clump_fields; }
  BodyStore& rows() { return clumps() ? pebbles_.rows : bodies_; }
  void kick_walls(double half_dt);
  template <bool kClumps> double kick_drift(double kick_dt);
  PetscErrorCode stop_at_drift_fault(long long gid);  ///< collective: the error naming the body and the step
  PetscErrorCode estimate_time_step(double& dt_f1);
  PetscErrorCode stored_energy(EnergyStored& s);
  /// Axis-aligned bounding boxes of the box walls (the sleeper), the sleeper's place in the bed.
  std::vector<Eigen::AlignedBox3d> sleeper_bounds() const;
  /// Volume of the axis-aligned region [lo, hi] minus the box walls' (the sleeper's) bounding boxes in it [m^3].
  double box_volume_minus_sleeper(const Vec3& lo, const Vec3& hi) const;
  using SeriesGroup = dem::SeriesGroup;  ///< app/module.hpp
  /// Index of the box test's sleeper among the walls, -1 without it.
  int sleeper_wall() const;
  std::vector<SeriesGroup> make_series_groups();
  PetscErrorCode write_series_row();
  /// Standard output (app/progress.cpp): the start-up banner and the progress table's rows.
  void choose_progress_columns();
  PetscErrorCode print_banner();
  PetscErrorCode progress_row();
  std::int64_t block_of(std::size_t i) const { return grid_.block_of(bodies_.x_ref[i]); }
  /// Periodic axes: owned bodies beyond the period come back into it (x and x_ref), at rebuilds.
  void wrap_periodic();
  /// Periodic axes need at least 3 blocks (collective error otherwise).
  PetscErrorCode check_periodic_grid();

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  io::RunOptions opt_;
  BodyStore bodies_;
  ShapeTable shapes_;                               ///< clump templates (replicated)
  PebbleStore pebbles_;                             ///< contact rows of a clump scene
  std::vector<Wall> walls_;
  bool has_dynamic_wall_ = false;
  par::BlockGrid grid_;
  std::vector<int> block_owner_;
  par::HaloPlan halo_;
  bool halo_pruned_ = false;  ///< halo_ forwards only the ghosts the lists read (par::prune_halo)
  bool warned_stretched_bond_ = false;  ///< a bond's gap exceeded the halo's room (measure_bonded_gap)
  double r_max_ = 0.0, halo_width_ = 0.0;
  long long n_global_ = 0;
  long long step_ = 0;
  double time_ = 0.0, dt_ = 0.0;
  double dt_estimate_ = 0.0;                        ///< the f = 1 value of the last estimate_time_step (kept in checkpoints)
  bool auto_dt_ = true;
  long long rebuilds_ = 0, rebuilds_since_check_ = 0, repartitions_ = 0;
  EnergyBudget budget_;                             ///< tallies, baseline and scale of the energy budget
  std::unique_ptr<io::SeriesWriter> series_;
  std::vector<SeriesGroup> series_groups_;           ///< the columns of series_, in order
  std::unique_ptr<io::SnapshotIndex> snapshot_index_;  ///< snapshots.xmf and snapshots.index
  double dt_next_ = 0.0;                            ///< time step from the next step on
  double pending_half_dt_ = 0.0;                    ///< velocities lack this much of a kick by the last forces
  long long moved_total_local_ = 0;
  std::vector<Vec3> wall_dx_;                       ///< wall displacement of the current step
  std::vector<FixedVec3> wall_force_fixed_, wall_torque_fixed_;  ///< this rank's wall sums
  bool wall_forces_current_ = false;
  bool stop_requested_ = false;
  /// The progress table and its last row (rank 0's wall clock, the step and time then).
  struct ProgressState {
    ProgressTable table;
    double start = 0.0, wall = 0.0, time = 0.0;  ///< rank 0's clock at the run's start and at the last row
    long long step = 0, rows = 0;
  } progress_;
  /// A body the last drift found non-finite or outside the domain (gid < 0: none), and the message.
  struct DriftFault {
    long long gid = -1;
    char message[320] = "";
    void clear() { gid = -1; message[0] = '\0'; }
  } drift_fault_;
  long long first_step_ = 0;
  EnergyReport last_report_;
  long long last_row_step_ = -1;                    ///< step of the last series row
  SleeperFaceEnergy* sleeper_bins_ = nullptr;       ///< the sleeper report's face bins, filled by the force loops
  /// What the modules see of the run (declared after everything it refers to).
  Scene scene_{*this, opt_, comm_, rank_, bodies_, pebbles_, shapes_, walls_, grid_, sleeper_bins_, step_, time_, dt_};
  /// The modules the scene uses, built once at set-up in the order of build_modules(); every phase
  /// calls its hook of each in this order.
  std::vector<std::unique_ptr<Module>> modules_;
  PairContacts* pair_contacts_ = nullptr;  ///< the pair-contact module (every scene)
  WallContacts* wall_contacts_ = nullptr;  ///< the wall-contact module, if the scene has walls
  GlueBonds* glue_bonds_ = nullptr;  ///< the glue-bond module among modules_, if the scene has glue
  LoadCase* load_case_ = nullptr;    ///< the load-case module among modules_, with -train_enable
  SleeperReport* sleeper_report_ = nullptr;  ///< the sleeper-report module, with the box test's sleeper
};

/// Seconds on a steady clock (differences only): the run's timings and wall-clock decisions.
double wall_clock();
/// Block SIGTERM and SIGINT in the calling thread: called first in main, so every thread MPI starts
/// inherits the mask and a signal to the process waits for the main thread's handler.
void block_stop_signals();
/// Install the SIGTERM/SIGINT handler and unblock both in the calling thread.
void install_signal_handlers();
/// Set by SIGTERM (and SIGINT): the run writes a checkpoint and exits cleanly at the next step.
bool termination_requested();

}  // namespace dem
