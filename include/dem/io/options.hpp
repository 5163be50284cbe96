#pragma once
/*
 * Run configuration: every parameter comes from the PETSc options database (command line and
 * -options_file), one prefix per module. All modules are read at start-up, active or not, so an
 * option of an inactive module is accepted; afterwards any option that no module (and not PETSc
 * itself) consumed is an error, so a misspelled option stops the run before step 1.
 * Reading an option records it in an OptionTable (name, default, unit, meaning, valid range):
 * -help prints that text, and docs/options.md's tables are generated from it (-options_markdown).
 */
#include "dem/core/types.hpp"
#include "dem/io/option_table.hpp"
#include "dem/parallel/decomposition.hpp"
#include "dem/physics/bond_geometry.hpp"
#include "dem/physics/bond_law.hpp"
#include "dem/physics/contact_law.hpp"
#include "dem/physics/train_load.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <cmath>
#include <array>
#include <string>
#include <vector>

namespace dem::io {

struct InputOptions {
  std::string file;             ///< -input_file: text file "x y z r" or "id x y z r" per line
  std::string stones;           ///< -input_stones: stone file (clumps; see particle_input.hpp)
  std::string generate;         ///< -input_generate lattice
  std::array<PetscInt, 3> gen_n{10, 10, 10};  ///< -input_lattice nx,ny,nz
  double gen_spacing = 0.011;   ///< -input_spacing [m]
  Vec3 gen_origin = Vec3(0.0055, 0.0055, 0.0055);  ///< -input_origin (first site) [m]
  double gen_rmin = 0.0025, gen_rmax = 0.005;      ///< -input_radius_min/max [m]
  double gen_jitter = 0.0;      ///< -input_jitter: max site displacement per axis [m]
  PetscInt gen_seed = 1;        ///< -input_seed
  Vec3 gen_velocity = Vec3::Zero();  ///< -input_velocity: initial velocity of every body [m/s]
  double gen_velocity_noise = 0.0;   ///< -input_velocity_noise: uniform random +-value per axis [m/s]
  double density = 2650.0;      ///< -input_density [kg/m^3]
  PetscBool lock_rotation = PETSC_FALSE;  ///< -input_lock_rotation: bodies never spin (tests, T7)
  double max_overlap = 0.75;    ///< -input_max_overlap: largest start overlap / smaller radius (0: unchecked)
};

struct BoxOptions {
  PetscBool walls = PETSC_TRUE;  ///< -box_walls: six planar walls on the box faces
  Vec3 lo = Vec3(0, 0, 0);       ///< -box_lo [m]
  Vec3 hi = Vec3(0.6, 0.35, 0.5);  ///< -box_hi [m]
};

struct DomainOptions {
  dem::par::PartitionMethod method = dem::par::PartitionMethod::Metis;  ///< -domain_partition metis|grid
  std::array<int, 3> grid{1, 1, 1};  ///< -domain_grid px,py,pz
  double max_imbalance = 1.25;       ///< -domain_max_imbalance
  PetscInt check_every = 10;         ///< -domain_check_every: rebuilds between imbalance checks
  PetscInt max_blocks = 1 << 20;     ///< -domain_max_blocks (fine blocks; METIS sees at most max(2^15, 256 x ranks) super-blocks)
  double margin = 0.0;               ///< -domain_margin: extra space around the box [m] (none on periodic axes)
  std::array<bool, 3> periodic{{false, false, false}};  ///< -domain_periodic x|y|z|xy|...: the box is the period on these axes
};

struct TimeOptions {
  double dt = 0.0;              ///< -time_dt [s]; 0 = automatic
  double safety = 0.2;          ///< -time_safety: f of the production estimate
  PetscBool force_dt = PETSC_FALSE;  ///< -time_force_dt: accept a dt above the f = 1 estimate
  PetscBool sphere_orientation = PETSC_TRUE;  ///< -time_sphere_orientation: integrate a sphere's orientation
  PetscInt steps = 1000;        ///< -time_steps
  double local_damping = 0.0;   ///< -time_local_damping: Cundall alpha in [0, 1)
  Vec3 gravity = Vec3(0, 0, -9.81);  ///< -time_gravity [m/s^2]
  double stop_at_rest = 0.0;    ///< -time_stop_at_rest r: end the run when E_kin < r * the bed's potential energy (0 = off)
  PetscInt rest_check_every = 200;  ///< -time_rest_check_every: steps between the checks of -time_stop_at_rest
  /// Compaction by shaking (bed preparation): the box frame accelerates, so the stones feel
  /// g + A sin(2 pi nu (t - from)) while from <= t < until (vibration of the box, seen from the box).
  Vec3 shake_acceleration = Vec3::Zero();  ///< -time_shake_acceleration A [m/s^2]
  double shake_frequency = 0.0;  ///< -time_shake_frequency nu [Hz]
  double shake_from = 0.0;       ///< -time_shake_from [s]
  double shake_until = 0.0;      ///< -time_shake_until [s]; 0 = no shaking
  bool shaking(double t) const { return t >= shake_from && t < shake_until && shake_frequency > 0.0; }
  /// Gravity the bodies feel at time t.
  Vec3 gravity_at(double t) const {
    if (!shaking(t)) return gravity;
    return gravity + shake_acceleration * std::sin(2.0 * M_PI * shake_frequency * (t - shake_from));
  }
};

/// -neighbor_pair_test: how the contact loop tests its listed pairs (app/modules/pair_contacts.cpp).
/// The same bits either way; auto picks by the size of the list's histories.
enum class PairTest { Auto, OnePass, Blocks };

struct NeighborOptions {
  double skin = 0.0005;  ///< -neighbor_skin [m]
  PetscBool sort = PETSC_TRUE;  ///< -neighbor_sort: re-sort bodies spatially at rebuilds
  PairTest pair_test = PairTest::Auto;  ///< -neighbor_pair_test
};

struct EnergyOptions {
  PetscBool track = PETSC_TRUE;  ///< -energy_track
  std::string debug_skip;        ///< -energy_debug_skip <term>: drop one term (tests only)
};

struct OutputOptions {
  std::string dir = "out";       ///< -output_dir
  PetscInt series_every = 100;   ///< -output_series_every [steps]
  PetscInt snapshot_every = 0;   ///< -output_snapshot_every [steps], 0 = final only
  PetscBool contacts = PETSC_TRUE;  ///< -output_contacts: per-contact fields in snapshots
  PetscBool snapshots = PETSC_TRUE; ///< -output_snapshots
  std::string final_dump;        ///< -output_final_dump: text dump "id radius x y z vx vy vz"
  PetscInt progress_every = 0;   ///< -output_progress_every [steps], 0 = off
  double progress_seconds = 5.0; ///< -output_progress_seconds [s]: a row at least this often (wall clock), 0 = off
  unsigned progress_columns = ~0u;  ///< -output_progress_columns: bits of app/progress_table.hpp's ProgressColumn
  /// Volume limits of the per-contact fields at track scale (docs/output.md, "Volume"):
  PetscInt contacts_every = 0;   ///< -output_contacts_every [steps]: contacts only in snapshots at multiples of this step (0 = in every snapshot)
  bool contacts_region_set = false;
  Vec3 contacts_region_lo = Vec3::Zero(), contacts_region_hi = Vec3::Zero();  ///< -output_contacts_region: contacts whose point lies in the box
  unsigned contact_fields = ~0u;  ///< -output_contact_fields: groups of ContactFieldGroup (default all)
};

/// Field groups of the per-contact output (-output_contact_fields); keys and point are always written.
enum ContactFieldGroup : unsigned {
  kFieldsGeometry = 1u << 0,  ///< normal (contacts); normal, area, radius, kn, ks, type, sub, face (bonds)
  kFieldsForce = 1u << 1,     ///< normal and shear force (+ moments of bonds)
  kFieldsEnergy = 1u << 2,    ///< strain, slip, dashpot energy
};

struct CheckpointOptions {
  PetscInt every = 0;            ///< -checkpoint_every [steps], 0 = off
  std::string file;              ///< -checkpoint_file (default <output_dir>/checkpoint.h5)
  std::string restart;           ///< -checkpoint_restart <file>
  double walltime = 0.0;         ///< -checkpoint_walltime [s]: checkpoint and stop after this
  double debug_stall = 0.0;      ///< -checkpoint_debug_stall [s]: sleep before the rename (tests)
  PetscBool at_end = PETSC_TRUE; ///< -checkpoint_at_end
};

struct SleeperOptions {
  PetscBool enable = PETSC_FALSE;  ///< -sleeper_enable
  Vec3 center = Vec3(0.3, 0.175, 0.4);    ///< -sleeper_center [m]
  Vec3 size = Vec3(0.3, 0.35, 0.2);       ///< -sleeper_size: full extents [m]
  double mass = 46.0;                     ///< -sleeper_mass [kg]; 0 = infinite (kinematic)
  std::string free = "z";                 ///< -sleeper_free: free directions, subset of xyzXYZ (X = rot x)
  Vec3 force = Vec3::Zero();              ///< -sleeper_force: constant applied force [N]
  Vec3 force_amplitude = Vec3::Zero();    ///< -sleeper_force_amplitude [N]
  double force_frequency = 0.0;           ///< -sleeper_force_frequency [Hz]
  Vec3 velocity = Vec3::Zero();           ///< -sleeper_velocity: prescribed velocity if kinematic [m/s]
  PetscBool bondable = PETSC_TRUE;        ///< -sleeper_bondable: its faces accept glue bonds
  std::array<PetscInt, 2> bins{12, 6};    ///< -sleeper_bins nu,nv: energy bins per face (app/sleeper_faces.hpp)
};

/// When the glue turns near-contacts into bonds (spec A13: after preparation, at rest).
enum class BondCreate : int {
  Start = 0,  ///< at the start of this run (fresh, or a restart from a prepared bed)
  Step = 1,   ///< when the run reaches -bond_create_step
  Never = 2,  ///< only when a driver calls Simulation::create_bonds()
  Cycles = 3, ///< at the start of the train load's cycles, the end of -train_hold (the load-case protocol)
};
/// Which radii enter the bond geometry (spec A11).
enum class BondRadiusSource : int { Particle = 0, Pebble = 1 };

/// The train load on the sleeper (spec §7, eqs 54-57).
struct TrainOptions {
  PetscBool enable = PETSC_FALSE;  ///< -train_load: apply it to the sleeper (downwards, -z)
  dem::phys::TrainLoad load;       ///< -train_axle_load, -train_speed, ... (physics/train_load.hpp)
  /// -train_start [s]: simulation time of the load's t = 0 (its ramp starts there). < 0 (default):
  /// when the load case starts — 0 on a fresh run, the checkpoint's time on a restart from a bed
  /// prepared without the train load, the stored origin on a restart of the case itself.
  double start = -1.0;
  /// -train_reset: when the cycles start (after ramp and hold, once the bonds formed) the energy
  /// budget restarts from the state then, the sleeper-face bins empty, and the settlement is
  /// measured from the sleeper's height then. Off: the budget runs on from the case's start.
  PetscBool reset = PETSC_TRUE;
  /// -train_stop_at_end: end the run normally (final series row, checkpoint) at the first step
  /// after the last of -train_cycles cycles, so a case needs no step count (-time_steps bounds it).
  PetscBool stop_at_end = PETSC_FALSE;
};

struct BondOptions {
  dem::phys::BondModel model = dem::phys::BondModel::None;  ///< -bond_model none|revised|classic
  BondCreate create = BondCreate::Start;           ///< -bond_create start|step|never|cycles
  PetscInt create_step = 0;                        ///< -bond_create_step
  double modulus = 39e6;                           ///< -bond_modulus: E* [Pa] (Table 2: 19 / 39 MPa)
  double stiffness_ratio = 1.5;                    ///< -bond_stiffness_ratio: eta = kbar_n / kbar_s
  PetscBool refine_bsn = PETSC_TRUE;               ///< -bond_refine_bsn: 7 sub-bonds for BS-N (spec §4.3)
  BondRadiusSource radius_source = BondRadiusSource::Particle;  ///< -bond_radius_source particle|pebble
  dem::phys::BondSection section = dem::phys::BondSection::Disk; ///< -bond_section disk|annulus
  double classic_radius_factor = 1.0;              ///< -bond_classic_radius_factor: lambda_bar
  double classic_modulus = 0.0;                    ///< -bond_classic_modulus: Ebar [Pa], 0 = -bond_modulus
  double classic_stiffness_ratio = 0.0;            ///< -bond_classic_stiffness_ratio: kappa_bar, 0 = eta
  dem::phys::BondStrength strength;                ///< -bond_tensile_strength, -bond_cohesion, ... (inf: unbreakable)
};

struct GlueOptions {
  double amount = 0.0;          ///< -glue_amount: kg of glue per m^3 of bed (spec §6)
  double density = 1100.0;      ///< -glue_density [kg/m^3]
  double bed_volume = 0.0;      ///< -glue_bed_volume [m^3]; 0 = box footprint x bed height - sleeper
  double bed_top = 0.0;         ///< -glue_bed_top: height of the bed surface [m]; 0 = top of the highest sphere
  double critical_size = 0.0;   ///< -glue_critical_size: D [m] given directly (overrides the glue layer)
  double max_relative_size = 0.25;  ///< -glue_max_relative_size: largest accepted D / R_min
};

/// A straight track section (shapes/track_profile.hpp, docs/track.md): N sleepers across the track (their
/// length along y) at a spacing along x, on a bed whose cross-section is a trapezoid (floor at
/// box_lo.z, crest at crest_height, slopes of `slope` horizontal per vertical). The track's walls
/// replace the box walls; the box stays the domain.
struct TrackOptions {
  PetscInt sleepers = 0;                   ///< -track_sleepers N (0: no track)
  double spacing = 0.6;                    ///< -track_spacing [m]
  Vec3 sleeper_size = Vec3(0.26, 2.6, 0.2);  ///< -track_sleeper_size: width (x), length (y), height (z) [m]
  double sleeper_bottom = 0.3;             ///< -track_sleeper_bottom: z of the sleepers' underside [m]
  double sleeper_mass = 280.0;             ///< -track_sleeper_mass [kg]; 0 = fixed
  std::string sleeper_free = "z";          ///< -track_sleeper_free: free directions (xyzXYZ)
  Vec3 sleeper_force = Vec3::Zero();       ///< -track_sleeper_force: constant force on each sleeper [N]
  double crest_halfwidth = 1.7;            ///< -track_crest_halfwidth: half the bed's top width [m]
  double crest_height = 0.5;               ///< -track_crest_height: z of the crest [m]
  double slope = 1.5;                      ///< -track_slope: horizontal run per unit rise of the side slopes
  PetscBool end_walls = PETSC_TRUE;        ///< -track_end_walls: planes at box_lo.x and box_hi.x
  unsigned glue_regions = 7u;              ///< -track_glue_regions crib,shoulder,under_sleeper | all (bits of shapes::TrackRegionBit)
  bool enabled() const { return sleepers > 0; }
};

/// A group of bodies (app/modules/body_groups.hpp): those whose global id is in `ids` ("1,4,10-20")
/// or whose centre lies in the region when the run, or a restart, starts.
struct BodySelection {
  std::vector<std::array<long long, 2>> ids;   ///< inclusive id ranges
  std::vector<std::array<long long, 2>> tags;  ///< inclusive ranges of the input file's tags
  bool region_set = false;
  Vec3 region_lo = Vec3::Zero(), region_hi = Vec3::Zero();
  bool empty() const { return ids.empty() && tags.empty() && !region_set; }
};

/// Bodies held fixed, moved at a prescribed velocity, or loaded (LAMMPS fix setforce / move /
/// addforce; PFC ball fix): -fix_*, -move_*, -load_*.
struct BodyGroupOptions {
  BodySelection fix, move, load;
  Vec3 move_velocity = Vec3::Zero();  ///< -move_velocity [m/s]
  Vec3 move_spin = Vec3::Zero();      ///< -move_spin [rad/s] (spheres)
  Vec3 load_force = Vec3::Zero();     ///< -load_force [N] per body
  Vec3 load_torque = Vec3::Zero();    ///< -load_torque [N m] per body
  /// -load_table: rows "t fx fy fz [tx ty tz]" (s, N, N m), linear in between, the end rows' values
  /// outside; replaces -load_force and -load_torque.
  std::vector<std::array<double, 7>> load_table;
  std::string load_table_file;
  bool any() const { return !fix.empty() || !move.empty() || !load.empty(); }
};

struct RunOptions {
  InputOptions input;
  BoxOptions box;
  DomainOptions domain;
  dem::phys::ContactLaw contact;  ///< k_n, k_s per pebble contact (already divided by the next)
  double pebbles_per_stone_contact = 1.0;  ///< -contact_pebbles_per_stone_contact M
  TimeOptions time;
  NeighborOptions neighbor;
  EnergyOptions energy;
  OutputOptions output;
  CheckpointOptions checkpoint;
  SleeperOptions sleeper;
  BondOptions bond;
  GlueOptions glue;
  TrainOptions train;
  TrackOptions track;
  BodyGroupOptions groups;
  /// Bonds will be created in this run (a model is chosen and there is glue).
  bool bonds_requested() const {
    return bond.model != dem::phys::BondModel::None && (glue.amount > 0.0 || glue.critical_size > 0.0);
  }
};

/// Read the engine's own option sections (collective), recording every option read (with the
/// default `opt` held before) in `table`; checks values and names the option in errors. A run's
/// whole set, the modules' sections too: dem::read_run_options (app/module_options.hpp).
PetscErrorCode read_engine_options(MPI_Comm comm, RunOptions& opt, OptionTable& table);

/// -options_markdown FILE: the option reference is to be written to FILE instead of a run (empty:
/// run). Recorded in `table` like every other option.
PetscErrorCode read_markdown_request(MPI_Comm comm, OptionTable& table, std::string& file);

/// Error out if any option was set that neither a module nor PETSc consumed (collective).
PetscErrorCode check_unused_options(MPI_Comm comm);

}  // namespace dem::io
