#include "dem/io/options.hpp"
#include "dem/io/progress_columns.hpp"

#include "dem/io/checkpoint.hpp"
#include "dem/io/option_values.hpp"
#include "option_readers.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace dem::io {

namespace {

/// The options every sleeper body has, read once for the box test's sleeper (-sleeper_*) and for
/// each sleeper of a track (-track_sleeper_*), so that the two families cannot drift apart. The
/// families differ only in their prefix, their defaults (the structs') and what mass 0 means.
struct SleeperBody {
  const char* prefix;          ///< "-sleeper_" or "-track_sleeper_"
  const char* zero_mass;       ///< what mass 0 makes the sleeper, in error messages: "infinite", "fixed"
  const char* zero_mass_note;  ///< and how it moves then
  Vec3& size;
  double& mass;
  std::string& free;
  Vec3& force;
};

PetscErrorCode sleeper_body_options(const Reader& in, const SleeperBody& s) {
  PetscFunctionBeginUser;
  const std::string p = s.prefix;
  PetscCall(vec3_option(in, {p + "size", "m", "full extents: width (x), length (y, along the sleeper), height (z); inertia m/12·(ly²+lz², lx²+lz², lx²+ly²)",
                             "> 0 on every axis"}, s.size));
  PetscCall(real_option(in, {p + "mass", "kg", "mass per sleeper; 0 = " + std::string(s.zero_mass) + " (" + s.zero_mass_note + ")",
                             "≥ 0; > 0 with `-train_load`"}, s.mass));
  PetscCall(string_option(in, {p + "free", "", "free DOFs of a dynamic sleeper: `x y z` translations, `X Y Z` rotations; the others stay fixed",
                               "only characters `xyzXYZ`"}, s.free));
  PetscCall(vec3_option(in, {p + "force", "N", "constant force on each dynamic sleeper (e.g. seating during bed preparation); gravity is not "
                             "applied to sleepers, by design (physics spec A16): the load stands for the track's weight", ""}, s.force));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode check_sleeper_body(MPI_Comm comm, const SleeperBody& s) {
  PetscFunctionBeginUser;
  DEM_CHECK_COLLECTIVE(s.mass >= 0, comm, "Option %smass must be >= 0 (0 = %s), got %g", s.prefix, s.zero_mass, s.mass);
  DEM_CHECK_COLLECTIVE(s.free.find_first_not_of("xyzXYZ") == std::string::npos, comm, "Option %sfree: '%s' has characters other than xyzXYZ",
                       s.prefix, s.free.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace

PetscErrorCode read_options(MPI_Comm comm, RunOptions& o) {
  OptionTable table;
  return read_options(comm, o, table);
}

PetscErrorCode read_options(MPI_Comm comm, RunOptions& o, OptionTable& table) {
  PetscFunctionBeginUser;

  PetscOptionsBegin(comm, nullptr, "Bodies: file or generated lattice", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(string_option(in, {"-input_file", "", "text file of spheres, one a line (format below)",
                               "readable regular file, non-empty, ≥ 1 data line *(setup)*; at most one of `-input_file`, `-input_stones`, "
                               "`-input_generate`"}, o.input.file));
  PetscCall(string_option(in, {"-input_stones", "", "stone file of `ballast_bed` (`docs/stones.md`): clump templates and one stone a line, "
                               "`id template sieve_size x y z qw qx qy qz`", "a valid stone file *(setup)*; at most one source of bodies"},
                          o.input.stones));
  PetscCall(string_option(in, {"-input_generate", "", "generate bodies instead of reading a file",
                               "empty or `lattice`; *(setup)* a fresh run needs `-input_file`, `-input_stones` or `-input_generate lattice`"},
                          o.input.generate));
  PetscCall(int_list_option(in, {"-input_lattice", "sites", "lattice sites per axis nx,ny,nz; site s = ix + nx·(iy + ny·iz), id = s + 1",
                                 "each > 0 *(setup, when generating)*"}, o.input.gen_n));
  PetscCall(real_option(in, {"-input_spacing", "m", "lattice spacing", ""}, o.input.gen_spacing));
  PetscCall(vec3_option(in, {"-input_origin", "m", "first lattice site", ""}, o.input.gen_origin));
  PetscCall(real_option(in, {"-input_radius_min", "m", "smallest generated radius (radius uniform in [min, max))",
                             "0 < min ≤ max (checked with any input)"}, o.input.gen_rmin));
  PetscCall(real_option(in, {"-input_radius_max", "m", "largest generated radius", "0 < min ≤ max (checked with any input)"}, o.input.gen_rmax));
  PetscCall(real_option(in, {"-input_jitter", "m", "random site displacement, uniform ± value per axis", ""}, o.input.gen_jitter));
  PetscCall(int_option(in, {"-input_seed", "", "seed of the counter-based generator (radius, jitter, velocity noise); the result does not "
                            "depend on the rank count", ""}, o.input.gen_seed));
  PetscCall(vec3_option(in, {"-input_velocity", "m/s", "initial velocity of every body; with `-input_file` or `-input_stones` it is *added* "
                             "to the file's velocities", ""}, o.input.gen_velocity));
  PetscCall(real_option(in, {"-input_velocity_noise", "m/s", "random initial velocity, uniform ± value per axis (lattice only)", ""},
                        o.input.gen_velocity_noise));
  PetscCall(real_option(in, {"-input_density", "kg/m³", "solid density: m = ρ·4/3·π·r³, I = 0.4·m·r² (a stone file's own density wins)",
                             "> 0"}, o.input.density));
  PetscCall(bool_option(in, {"-input_lock_rotation", "", "bodies never spin (inverse inertia set to 0)", ""}, o.input.lock_rotation));
  PetscCall(real_option(in, {"-input_max_overlap", "", "a fresh start refuses two bodies (spheres, or pebbles of two stones) that overlap by "
                             "more than this fraction of the smaller radius, naming both (coincident or nested bodies are an input error, "
                             "not a stiff start); 0: no check", "≥ 0"}, o.input.max_overlap));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.input.max_overlap >= 0, comm, "Option -input_max_overlap must be >= 0, got %g", o.input.max_overlap);
  DEM_CHECK_COLLECTIVE(o.input.density > 0, comm, "Option -input_density must be > 0, got %g", o.input.density);
  // Checked whatever the input: a value that makes no sense is refused, not ignored.
  DEM_CHECK_COLLECTIVE(o.input.gen_rmin > 0 && o.input.gen_rmax >= o.input.gen_rmin, comm,
                       "Options -input_radius_min %g / -input_radius_max %g: need 0 < min <= max", o.input.gen_rmin, o.input.gen_rmax);
  DEM_CHECK_COLLECTIVE(o.input.generate.empty() || o.input.generate == "lattice", comm,
                       "Option -input_generate: unknown generator '%s' (known: lattice)", o.input.generate.c_str());
  DEM_CHECK_COLLECTIVE((int)!o.input.file.empty() + (int)!o.input.stones.empty() + (int)!o.input.generate.empty() <= 1, comm,
                       "Options -input_file '%s', -input_stones '%s', -input_generate '%s': give only one source of bodies",
                       o.input.file.c_str(), o.input.stones.c_str(), o.input.generate.c_str());

  PetscOptionsBegin(comm, nullptr, "Box walls", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(bool_option(in, {"-box_walls", "", "six planar walls on the box faces (walls 0–5: x_lo, x_hi, y_lo, y_hi, z_lo, z_hi)", ""},
                        o.box.walls));
  PetscCall(vec3_option(in, {"-box_lo", "m", "lower box corner", "hi > lo on every axis"}, o.box.lo));
  PetscCall(vec3_option(in, {"-box_hi", "m", "upper box corner", "hi > lo on every axis"}, o.box.hi));
  PetscOptionsEnd();
  for (int d = 0; d < 3; ++d)
    DEM_CHECK_COLLECTIVE(o.box.hi[d] > o.box.lo[d], comm, "Options -box_lo/-box_hi: hi must exceed lo on every axis (axis %d: %g <= %g)", d,
                         o.box.hi[d], o.box.lo[d]);

  PetscOptionsBegin(comm, nullptr, "Decomposition", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(enum_option(in, {"-domain_partition", "", "block partitioner: `metis` (METIS graph partition of the block grid; block weight 10 "
                             "per body + 1 per contact or bond; repartitions when unbalanced) or `grid` (fixed px×py×pz split by block "
                             "coordinates; never repartitioned)", ""}, {"metis", "grid"}, o.domain.method));
  PetscCall(int_list_option(in, {"-domain_grid", "ranks", "ranks per axis px,py,pz for `-domain_partition grid`",
                                 "each ≥ 1; px·py·pz = number of ranks *(partition, with `grid` on > 1 rank)*"}, o.domain.grid));
  PetscCall(real_option(in, {"-domain_max_imbalance", "", "repartition when max/mean rank weight exceeds this (METIS, > 1 rank); checked once "
                             "at set-up after the first neighbour build of a fresh run, then every `-domain_check_every` rebuilds", "≥ 1"},
                        o.domain.max_imbalance));
  PetscCall(int_option(in, {"-domain_check_every", "rebuilds", "neighbour rebuilds between imbalance checks", "≥ 1"}, o.domain.check_every));
  PetscCall(int_option(in, {"-domain_max_blocks", "blocks", "upper bound on the number of (fine) blocks: the block edge starts at the halo "
                            "width (2·r_max + skin, more with glue) and grows ×1.25 until the count fits; METIS sees at most "
                            "max(2^15, 256 × ranks) super-blocks", "≥ 1"}, o.domain.max_blocks));
  PetscCall(real_option(in, {"-domain_margin", "m", "extra space around the box for the domain and block grid (none along a periodic axis)",
                             ""}, o.domain.margin));
  {
    std::string axes;
    PetscCall(string_option(in, {"-domain_periodic", "", "periodic axes, any of `x`, `y`, `z` (e.g. `x` for a track's ends): the box is the "
                                 "period there, bodies leaving one face come in at the other, contacts and bonds act through the faces, "
                                 "and the box walls across those axes (and a track's end walls) are left out. Results stay bitwise "
                                 "identical on any rank count and across restarts (docs/ARCHITECTURE.md, \"Periodic axes\")",
                                 "only `x`, `y`, `z`; the box must be ≥ 3 halo widths (2 r_max + skin, or the glue's room) long on each "
                                 "periodic axis *(setup)*"}, axes));
    for (char ch : axes) {
      const std::size_t d = std::string("xyz").find(ch);
      PetscCheck(d != std::string::npos, comm, PETSC_ERR_USER_INPUT, "Option -domain_periodic %s: '%c' is not an axis (give any of x, y, z)",
                 axes.c_str(), ch);
      o.domain.periodic[d] = true;
    }
  }
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.domain.max_imbalance >= 1.0, comm, "Option -domain_max_imbalance must be >= 1, got %g", o.domain.max_imbalance);
  DEM_CHECK_COLLECTIVE(o.domain.max_blocks >= 1, comm, "Option -domain_max_blocks must be >= 1, got %d", (int)o.domain.max_blocks);
  DEM_CHECK_COLLECTIVE(o.domain.grid[0] >= 1 && o.domain.grid[1] >= 1 && o.domain.grid[2] >= 1, comm,
                       "Option -domain_grid needs positive entries, got %d,%d,%d", o.domain.grid[0], o.domain.grid[1], o.domain.grid[2]);
  DEM_CHECK_COLLECTIVE(o.domain.check_every >= 1, comm, "Option -domain_check_every must be >= 1, got %d", (int)o.domain.check_every);

  auto& c = o.contact;
  PetscOptionsBegin(comm, nullptr, "Linear contact law", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(real_option(in, {"-contact_kn", "N/m", "normal stiffness k_n", "> 0"}, c.kn));
  PetscCall(real_option(in, {"-contact_ks", "N/m", "shear stiffness k_s", "> 0"}, c.ks));
  PetscCall(real_option(in, {"-contact_friction", "", "Coulomb coefficient μ", "≥ 0"}, c.friction));
  {
    PetscBool set = PETSC_FALSE;
    double beta = c.beta_n;
    PetscCall(any_real_option(in, {"-contact_damping_ratio", "", "sets both β_n and β_s (`ratio` dashpot)", "[0, 1]"}, "(unset)", beta, &set));
    if (set) c.beta_n = c.beta_s = beta;
  }
  PetscCall(real_option(in, {"-contact_damping_normal", "", "normal damping ratio β_n; read after `-contact_damping_ratio`, so it overrides it",
                             "[0, 1]"}, c.beta_n));
  PetscCall(real_option(in, {"-contact_damping_shear", "", "shear damping ratio β_s; overrides `-contact_damping_ratio`", "[0, 1]"}, c.beta_s));
  PetscCall(enum_option(in, {"-contact_dashpot", "", "dashpot form (table below)", ""}, {"ratio", "mass_proportional"}, c.dashpot));
  PetscCall(real_option(in, {"-contact_gamma_n", "1/s", "normal dashpot rate γ_n (`mass_proportional`)", "≥ 0"}, c.gamma_n));
  PetscCall(real_option(in, {"-contact_gamma_s", "1/s", "shear dashpot rate γ_s (`mass_proportional`)", "≥ 0"}, c.gamma_s));
  PetscCall(enum_option(in, {"-contact_coulomb", "", "normal force used in the Coulomb limit", ""}, {"spring", "total"}, c.coulomb));
  PetscCall(enum_option(in, {"-contact_torque_arm", "", "lever arm of force and relative velocity", ""}, {"contact_point", "radius"}, c.arm));
  PetscCall(enum_option(in, {"-contact_shear_rotation", "", "how the stored shear force follows the turning contact plane", ""},
                        {"rotate", "project"}, c.rotation));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(c.kn > 0, comm, "Option -contact_kn must be > 0, got %g", c.kn);
  DEM_CHECK_COLLECTIVE(c.ks > 0, comm, "Option -contact_ks must be > 0, got %g", c.ks);
  DEM_CHECK_COLLECTIVE(c.friction >= 0, comm, "Option -contact_friction must be >= 0, got %g", c.friction);
  DEM_CHECK_COLLECTIVE(c.beta_n >= 0 && c.beta_n <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_normal) must be in [0, 1], got %g", c.beta_n);
  DEM_CHECK_COLLECTIVE(c.beta_s >= 0 && c.beta_s <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_shear) must be in [0, 1], got %g", c.beta_s);
  DEM_CHECK_COLLECTIVE(c.gamma_n >= 0 && c.gamma_s >= 0, comm, "Options -contact_gamma_n %g / -contact_gamma_s %g must be >= 0", c.gamma_n, c.gamma_s);

  PetscOptionsBegin(comm, nullptr, "Time integration", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(real_option(in, {"-time_dt", "s", "time step; 0 = automatic: `-time_safety` × the f = 1 estimate, re-estimated at every neighbour "
                             "rebuild and used from the next step", "≥ 0; a fixed dt above the f = 1 estimate at start-up (or of the bonded "
                             "bed) is refused unless `-time_force_dt` *(setup)*"}, o.time.dt));
  PetscCall(real_option(in, {"-time_safety", "", "safety factor f of the automatic step", "(0, 1]"}, o.time.safety));
  PetscCall(bool_option(in, {"-time_force_dt", "", "accept a `-time_dt` above the f = 1 estimate", ""}, o.time.force_dt));
  PetscCall(int_option(in, {"-time_steps", "steps", "last step, counted from step 0 (a restart continues to the same end)", "≥ 0"}, o.time.steps));
  PetscCall(real_option(in, {"-time_local_damping", "", "Cundall local damping α: F_ld = −α·|F|·sign(v) per component (the same for torque)",
                             "[0, 1)"}, o.time.local_damping));
  PetscCall(real_option(in, {"-time_stop_at_rest", "", "bed preparation, 0 = off: end the run (normally: last series row, snapshot, "
                             "checkpoint) at the first check where E_kin < r × the bed's potential energy Σ m|g|h (h above the box floor); "
                             "armed only once E_kin ≥ r E_pot has been seen, so a bed that starts at rest is not declared settled before "
                             "it falls. Prints the surface, solid and bulk volume, the porosity and the interior porosity (docs/stones.md) "
                             "and, with a sleeper, the ballast depth below it", "[0, 1); the issue's criterion is 1e-6"},
                        o.time.stop_at_rest));
  PetscCall(int_option(in, {"-time_rest_check_every", "steps", "cadence of the `-time_stop_at_rest` check", "≥ 1"}, o.time.rest_check_every));
  PetscCall(vec3_option(in, {"-time_gravity", "m/s²", "gravity", ""}, o.time.gravity));
  PetscCall(vec3_option(in, {"-time_shake_acceleration", "m/s²", "compaction by shaking: amplitude A of the box's acceleration; the bodies feel "
                             "g + A·sin(2πν(t − from)) while `-time_shake_from` ≤ t < `-time_shake_until` (the box frame accelerates; the "
                             "sleeper keeps its own load), and its work is booked as body work. The rest check waits until the shaking "
                             "has stopped", ""}, o.time.shake_acceleration));
  PetscCall(real_option(in, {"-time_shake_frequency", "Hz", "frequency ν of the shaking", "≥ 0"}, o.time.shake_frequency));
  PetscCall(real_option(in, {"-time_shake_from", "s", "start of the shaking: A·sin(2πν(t − from)) while from ≤ t < until (absolute time, e.g. "
                             "once the stones have landed)", "≥ 0, < until"}, o.time.shake_from));
  PetscCall(real_option(in, {"-time_shake_until", "s", "end of the shaking, 0 = no shaking (a whole number of periods after `from` ends at "
                             "sin = 0)", "≥ 0; > 0 needs ν > 0"}, o.time.shake_until));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.time.dt >= 0, comm, "Option -time_dt must be >= 0 (0 = automatic), got %g", o.time.dt);
  DEM_CHECK_COLLECTIVE(o.time.safety > 0 && o.time.safety <= 1, comm, "Option -time_safety must be in (0, 1], got %g", o.time.safety);
  DEM_CHECK_COLLECTIVE(o.time.steps >= 0, comm, "Option -time_steps must be >= 0, got %d", (int)o.time.steps);
  DEM_CHECK_COLLECTIVE(o.time.local_damping >= 0 && o.time.local_damping < 1, comm, "Option -time_local_damping must be in [0, 1), got %g", o.time.local_damping);
  DEM_CHECK_COLLECTIVE(o.time.stop_at_rest >= 0 && o.time.stop_at_rest < 1, comm, "Option -time_stop_at_rest must be in [0, 1), got %g",
                       o.time.stop_at_rest);
  DEM_CHECK_COLLECTIVE(o.time.shake_frequency >= 0 && std::isfinite(o.time.shake_frequency), comm,
                       "Option -time_shake_frequency must be >= 0, got %g", o.time.shake_frequency);
  DEM_CHECK_COLLECTIVE(o.time.shake_until >= 0 && std::isfinite(o.time.shake_until), comm,
                       "Option -time_shake_until must be >= 0, got %g", o.time.shake_until);
  DEM_CHECK_COLLECTIVE(o.time.shake_from >= 0 && std::isfinite(o.time.shake_from) && (o.time.shake_until == 0 || o.time.shake_from < o.time.shake_until),
                       comm, "Option -time_shake_from must be >= 0 and below -time_shake_until %g, got %g", o.time.shake_until,
                       o.time.shake_from);
  DEM_CHECK_COLLECTIVE(o.time.shake_until == 0 || o.time.shake_frequency > 0, comm,
                       "Option -time_shake_until %g needs -time_shake_frequency > 0", o.time.shake_until);
  DEM_CHECK_COLLECTIVE(o.time.rest_check_every >= 1, comm, "Option -time_rest_check_every must be >= 1, got %d", (int)o.time.rest_check_every);

  PetscOptionsBegin(comm, nullptr, "Neighbour search", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(real_option(in, {"-neighbor_skin", "m", "Verlet skin; lists are rebuilt when a body or a wall point has moved more than skin/2 "
                             "since the last build", "> 0"}, o.neighbor.skin));
  PetscCall(bool_option(in, {"-neighbor_sort", "", "re-sort owned bodies in Z-order at rebuilds (memory locality only; results unchanged)", ""},
                        o.neighbor.sort));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.neighbor.skin > 0, comm, "Option -neighbor_skin must be > 0, got %g", o.neighbor.skin);

  PetscOptionsBegin(comm, nullptr, "Energy budget", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(bool_option(in, {"-energy_track", "", "accumulate the path terms; with `false` the accumulated columns stay 0 and `residual` is "
                             "meaningless", ""}, o.energy.track));
  PetscCall(string_option(in, {"-energy_debug_skip", "", "drop one accumulated term (tests: the residual must show it)",
                               "`body_work`, `boundary_work`, `slip`, `dashpot`, `local_damping`, `release`, `bond_break` *(setup)*"},
                          o.energy.debug_skip));
  PetscOptionsEnd();

  PetscOptionsBegin(comm, nullptr, "Output", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(string_option(in, {"-output_dir", "", "output folder, created (`mkdir -p`) by rank 0", "must be creatable *(setup)*"}, o.output.dir));
  PetscCall(int_option(in, {"-output_series_every", "steps", "steps between series rows (also step 0 of a fresh run and the last step)", "≥ 1"},
                       o.output.series_every));
  PetscCall(int_option(in, {"-output_snapshot_every", "steps", "steps between snapshots; ≤ 0 = final snapshot only", ""},
                       o.output.snapshot_every));
  PetscCall(bool_option(in, {"-output_snapshots", "", "write `snap_*.h5` and `snapshots.xmf`", ""}, o.output.snapshots));
  PetscCall(bool_option(in, {"-output_contacts", "", "write the `/contacts` group in snapshots", ""}, o.output.contacts));
  PetscCall(string_option(in, {"-output_final_dump", "", "LAMMPS-style text dump of the final state (`id radius x y z vx vy vz`); the path is "
                               "used as given (not under `-output_dir`)", "its folder exists and is writable (checked at start-up)"}, o.output.final_dump));
  PetscCall(int_option(in, {"-output_progress_every", "steps", "steps between progress rows on stdout (besides `-output_progress_seconds`); "
                            "≤ 0 = off", ""}, o.output.progress_every));
  PetscCall(real_option(in, {"-output_progress_seconds", "s", "a progress row on stdout when this much wall time has passed since the last "
                             "(rank 0's clock, checked every 100 steps); 0 = off", "≥ 0"}, o.output.progress_seconds));
  PetscCall(bits_option(in, {"-output_progress_columns", "", "columns of the progress table (those the scene lacks are left out: no train "
                             "load, no `cycle`; no sleeper, no `settlement`; no glue, no `bonds`)", ""},
                        std::vector<const char*>(kProgressColumnNames.begin(), kProgressColumnNames.end()), o.output.progress_columns));
  PetscCall(int_option(in, {"-output_contacts_every", "steps", "the `/contacts` and `/bonds` groups only in snapshots whose step is a multiple "
                            "of this; 0 = in every snapshot (volume limit at track scale, `docs/output.md`, \"Volume\")", "≥ 0"},
                       o.output.contacts_every));
  {
    PetscReal r[6] = {0, 0, 0, 0, 0, 0};
    PetscBool set = PETSC_FALSE;
    PetscCall(real_list_option(in, {"-output_contacts_region", "m", "only contacts and bonds whose point lies in the box xlo,ylo,zlo,xhi,yhi,zhi",
                                    "hi > lo on every axis"}, "(everywhere)", r, 6, &set));
    if (set) {
      o.output.contacts_region_set = true;
      o.output.contacts_region_lo = Vec3(r[0], r[1], r[2]);
      o.output.contacts_region_hi = Vec3(r[3], r[4], r[5]);
      for (int d = 0; d < 3; ++d)
        PetscCheck(r[d] < r[d + 3], comm, PETSC_ERR_USER_INPUT, "Option -output_contacts_region: hi must exceed lo on every axis (axis %d: %g >= %g)", d,
                   r[d], r[d + 3]);
    }
  }
  PetscCall(bits_option(in, {"-output_contact_fields", "", "field groups written: `geometry` (contact normal; bond type, sub, face, normal, "
                             "area, radius, stiffnesses), `force` (normal and shear force; bond moments), `energy` (strain, slip, dashpot "
                             "energy); keys (`lo`, `hi`, pebble indices) and `point` always", ""},
                        {"geometry", "force", "energy"}, o.output.contact_fields));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.output.series_every >= 1, comm, "Option -output_series_every must be >= 1, got %d", (int)o.output.series_every);
  DEM_CHECK_COLLECTIVE(o.output.contacts_every >= 0, comm, "Option -output_contacts_every must be >= 0, got %d", (int)o.output.contacts_every);
  DEM_CHECK_COLLECTIVE(o.output.progress_seconds >= 0, comm, "Option -output_progress_seconds must be >= 0, got %g", o.output.progress_seconds);

  PetscOptionsBegin(comm, nullptr, "Checkpoint and restart", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(int_option(in, {"-checkpoint_every", "steps", "steps between checkpoints; ≤ 0 = off", ""}, o.checkpoint.every));
  PetscCall(string_option(in, {"-checkpoint_file", "", "checkpoint path, empty = `<output_dir>/checkpoint.h5`; every checkpoint replaces it; "
                               "the folder is not created", "its folder exists and is writable (checked at start-up)"}, o.checkpoint.file));
  PetscCall(string_option(in, {"-checkpoint_restart", "", "restart from this checkpoint",
                               "file exists, is HDF5, `format_version` " + std::to_string(kOldestCheckpointVersion) + " to " + std::to_string(kCheckpointVersion) +
                                   ", body count = header, wall count = walls defined by the options *(setup)*"}, o.checkpoint.restart));
  PetscCall(real_option(in, {"-checkpoint_walltime", "s", "checkpoint and stop once the time loop has run this long (rank 0's clock, checked "
                             "every 100 steps); 0 = off", ""}, o.checkpoint.walltime));
  PetscCall(real_option(in, {"-checkpoint_debug_stall", "s", "sleep between closing `PATH.tmp` and the rename, after creating `PATH.stalling` "
                             "(tests)", ""}, o.checkpoint.debug_stall));
  PetscCall(bool_option(in, {"-checkpoint_at_end", "", "write a checkpoint after the last step", ""}, o.checkpoint.at_end));
  PetscOptionsEnd();
  if (o.checkpoint.file.empty()) o.checkpoint.file = o.output.dir + "/checkpoint.h5";

  auto& s = o.sleeper;
  const SleeperBody sleeper{"-sleeper_", "infinite", "kinematic: moves with `-sleeper_velocity`", s.size, s.mass, s.free, s.force};
  PetscOptionsBegin(comm, nullptr, "Sleeper (finite box wall)", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(bool_option(in, {"-sleeper_enable", "", "add the sleeper", ""}, s.enable));
  PetscCall(vec3_option(in, {"-sleeper_center", "m", "centre of the sleeper", ""}, s.center));
  PetscCall(sleeper_body_options(in, sleeper));
  PetscCall(vec3_option(in, {"-sleeper_force_amplitude", "N", "amplitude A of the sinusoidal force: F(t) = F + A·sin(2π·ν·t)", ""},
                        s.force_amplitude));
  PetscCall(real_option(in, {"-sleeper_force_frequency", "Hz", "frequency ν of the sinusoidal force; 0 = constant force only", ""}, s.force_frequency));
  PetscCall(vec3_option(in, {"-sleeper_velocity", "m/s", "prescribed velocity when kinematic (mass 0)", ""}, s.velocity));
  PetscCall(bool_option(in, {"-sleeper_bondable", "", "its faces accept glue bonds (ballast–sleeper bonds BS-C, BS-N); box walls never bond",
                             ""}, s.bondable));
  PetscCall(int_list_option(in, {"-sleeper_bins", "", "energy bins nu,nv per sleeper face (docs/output.md, \"Sleeper faces\"): nu along the "
                                 "sleeper (its y axis), nv across it (x on the bottom, z on the sides); about 29 mm × 50 mm (bottom) and "
                                 "29 mm × 33 mm (sides) on the default 0.3 × 0.35 × 0.2 m sleeper, one stone size. Output only; a restart "
                                 "needs the checkpoint's values", "each in [1, 10000]"}, s.bins));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(s.bins[0] > 0 && s.bins[1] > 0 && s.bins[0] <= 10000 && s.bins[1] <= 10000, comm,
                       "Option -sleeper_bins %d,%d: both counts must be in [1, 10000]", (int)s.bins[0], (int)s.bins[1]);
  PetscCall(check_sleeper_body(comm, sleeper));
  DEM_CHECK_COLLECTIVE(s.size.minCoeff() > 0, comm, "Option -sleeper_size must be > 0 on every axis");

  auto& tr = o.train.load;
  PetscOptionsBegin(comm, nullptr, "Train load on the sleeper", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(bool_option(in, {"-train_load", "", "apply the train load to the sleeper (or to every track sleeper, delayed by x_k / v)",
                             "needs the sleeper (`-sleeper_enable`) or a track, with dynamic sleepers (`-sleeper_mass` or `-track_sleeper_mass` > 0)"}, o.train.enable));
  PetscCall(real_option(in, {"-train_axle_load", "N", "axle load P₀ (17 t × 9.81, A23)", "≥ 0"}, tr.axle_load));
  PetscCall(real_option(in, {"-train_speed", "m/s", "train speed v (300 km/h)", "> 0"}, tr.speed));
  PetscCall(real_option(in, {"-train_amplitude", "", "Gaussian amplitude factor A", "≥ 0"}, tr.amplitude));
  PetscCall(real_option(in, {"-train_width", "m²", "Gaussian width W = 2w²", "> 0"}, tr.width));
  {
    PetscReal centres[2] = {tr.centre1, tr.centre2};
    PetscCall(real_list_option(in, {"-train_centres", "m", "axle positions c1,c2 of the two Gaussians", ""}, format_list(centres, 2),
                               centres, 2));
    tr.centre1 = centres[0];
    tr.centre2 = centres[1];
  }
  PetscCall(real_option(in, {"-train_length", "m", "loaded length: one cycle lasts T = length / v", "> 0"}, tr.length));
  PetscCall(real_option(in, {"-train_fconst", "N", "constant part f_const", "≥ 0"}, tr.f_const));
  PetscCall(int_option(in, {"-train_cycles", "", "number of cycles, 0 = no limit", "≥ 0"}, tr.cycles));
  PetscCall(real_option(in, {"-train_ramp", "s", "ramp from 0 to f(0)", "≥ 0"}, tr.ramp));
  PetscCall(real_option(in, {"-train_hold", "s", "hold f(0) before the first cycle", "≥ 0"}, tr.hold));
  PetscCall(real_option(in, {"-train_start", "s", "simulation time of the load's t = 0 (ramp, hold and cycles count from it; no train load "
                             "before it). Negative: when the load case starts — 0 on a fresh run; on a restart, the origin stored in the "
                             "checkpoint if the run that wrote it had the train load (a restarted case keeps its cycles), otherwise the "
                             "checkpoint's time (a case that starts from a prepared bed)", ""}, o.train.start));
  PetscCall(bool_option(in, {"-train_reset", "", "when the cycles start (after ramp and hold, after the bonding of `-bond_create cycles`): "
                             "restart the energy budget from the state then, empty the sleeper-face bins and take the sleeper's height as "
                             "the settlement reference (series column `settlement`). Done once per case (a restart of the case does not "
                             "repeat it). false: the budget runs on from the case's start (the settlement reference is still taken)", ""},
                        o.train.reset));
  PetscCall(bool_option(in, {"-train_stop_at_end", "", "end the run normally (final series row, snapshot, checkpoint) at the first step after "
                             "the last cycle, so a load case needs no step count (`-time_steps` stays an upper bound)",
                             "needs `-train_load` and `-train_cycles` > 0"}, o.train.stop_at_end));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(tr.speed > 0 && tr.length > 0 && tr.width > 0, comm,
                       "Options -train_speed %g, -train_length %g, -train_width %g must be > 0", tr.speed, tr.length, tr.width);
  DEM_CHECK_COLLECTIVE(tr.axle_load >= 0 && tr.f_const >= 0 && tr.amplitude >= 0, comm,
                       "Options -train_axle_load %g, -train_fconst %g, -train_amplitude %g must be >= 0", tr.axle_load,
                       tr.f_const, tr.amplitude);
  DEM_CHECK_COLLECTIVE(tr.cycles >= 0 && tr.ramp >= 0 && tr.hold >= 0, comm,
                       "Options -train_cycles %lld, -train_ramp %g, -train_hold %g must be >= 0", tr.cycles, tr.ramp, tr.hold);
  DEM_CHECK_COLLECTIVE(!o.train.stop_at_end || (o.train.enable && tr.cycles > 0), comm,
                       "Option -train_stop_at_end needs -train_load and -train_cycles > 0 (got %lld cycles)", tr.cycles);

  auto& t = o.track;
  const SleeperBody track_sleeper{"-track_sleeper_", "fixed", "kinematic, at rest", t.sleeper_size, t.sleeper_mass, t.sleeper_free,
                                  t.sleeper_force};
  PetscOptionsBegin(comm, nullptr, "Track section (N sleepers on a bed with shoulders and slopes)", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(int_option(in, {"-track_sleepers", "", "number of sleepers; 0 = no track",
                            "[0, 100000]; N × spacing must equal the box length in x"}, t.sleepers));
  PetscCall(real_option(in, {"-track_spacing", "m", "sleeper spacing along x (sleeper k centred at box_lo.x + (k + ½)·spacing)",
                             "> sleeper width"}, t.spacing));
  PetscCall(sleeper_body_options(in, track_sleeper));
  PetscCall(real_option(in, {"-track_sleeper_bottom", "m", "z of the sleepers' underside", "above the floor, sleeper inside the box"},
                        t.sleeper_bottom));
  PetscCall(real_option(in, {"-track_crest_halfwidth", "m", "half the bed's top width (half a sleeper length + the shoulder)",
                             "≥ half the sleeper length"}, t.crest_halfwidth));
  PetscCall(real_option(in, {"-track_crest_height", "m", "z of the bed's crest", "above the floor"}, t.crest_height));
  PetscCall(real_option(in, {"-track_slope", "", "side slopes: horizontal run per unit rise", "≥ 0; the toe must fit the box width"}, t.slope));
  PetscCall(bool_option(in, {"-track_end_walls", "", "planar walls at box_lo.x and box_hi.x (false: open ends; bodies leaving the domain stop "
                             "the run); ignored with periodic ends (`-domain_periodic x`)", ""}, t.end_walls));
  PetscCall(bits_option(in, {"-track_glue_regions", "", "where glue bonds form: `crib` (between the sleepers and above their underside), "
                             "`shoulder` (|y − axis| > half the sleeper length), `under_sleeper` (in a sleeper's footprint, below its "
                             "underside); a bond's point is its spheres' midpoint, or the sphere's centre for a sphere–sleeper bond", ""},
                        {"crib", "shoulder", "under_sleeper"}, t.glue_regions));
  PetscOptionsEnd();
  if (t.enabled()) {
    const double len = o.box.hi.x() - o.box.lo.x(), width = o.box.hi.y() - o.box.lo.y();
    const double toe = t.crest_halfwidth + t.slope * (t.crest_height - o.box.lo.z());
    DEM_CHECK_COLLECTIVE(t.spacing > 0 && t.sleeper_size.minCoeff() > 0 && t.sleeper_size.x() < t.spacing, comm,
                         "Options -track_spacing %g / -track_sleeper_size %g,%g,%g: need sizes > 0 and a sleeper narrower than the spacing",
                         t.spacing, t.sleeper_size.x(), t.sleeper_size.y(), t.sleeper_size.z());
    DEM_CHECK_COLLECTIVE(std::abs(len - (double)t.sleepers * t.spacing) <= 1e-9 * len, comm,
                         "Options -track_sleepers %d x -track_spacing %g = %g m must equal the box length along x (-box_lo/-box_hi: %g m)",
                         (int)t.sleepers, t.spacing, (double)t.sleepers * t.spacing, len);
    DEM_CHECK_COLLECTIVE(t.slope >= 0 && t.crest_height > o.box.lo.z() && t.crest_halfwidth >= 0.5 * t.sleeper_size.y(), comm,
                         "Options -track_slope %g >= 0, -track_crest_height %g above the floor %g, -track_crest_halfwidth %g >= half the "
                         "sleeper length %g are needed",
                         t.slope, t.crest_height, o.box.lo.z(), t.crest_halfwidth, 0.5 * t.sleeper_size.y());
    DEM_CHECK_COLLECTIVE(2.0 * toe <= width * (1.0 + 1e-12), comm,
                         "Track: the bed's toe is %g m wide (crest half-width %g + slope %g x height %g, both sides) but the box is %g m "
                         "wide along y: widen -box_lo/-box_hi",
                         2.0 * toe, t.crest_halfwidth, t.slope, t.crest_height - o.box.lo.z(), width);
    DEM_CHECK_COLLECTIVE(t.sleeper_bottom > o.box.lo.z() && t.sleeper_bottom + t.sleeper_size.z() <= o.box.hi.z(), comm,
                         "Option -track_sleeper_bottom %g: the sleepers (height %g) must lie between the floor %g and the box top %g",
                         t.sleeper_bottom, t.sleeper_size.z(), o.box.lo.z(), o.box.hi.z());
    PetscCall(check_sleeper_body(comm, track_sleeper));
    DEM_CHECK_COLLECTIVE(!o.sleeper.enable, comm, "Options -track_sleepers %d and -sleeper_enable: a track has its own sleepers; drop -sleeper_enable",
                         (int)t.sleepers);
  }
  DEM_CHECK_COLLECTIVE(t.sleepers >= 0 && t.sleepers <= 100000, comm, "Option -track_sleepers must be in [0, 100000], got %d", (int)t.sleepers);
  DEM_CHECK_COLLECTIVE(!o.train.enable || o.sleeper.enable || t.enabled(), comm,
                       "Option -train_load needs the sleeper (-sleeper_enable) or a track (-track_sleepers)");
  DEM_CHECK_COLLECTIVE(!o.train.enable || (t.enabled() ? t.sleeper_mass : o.sleeper.mass) > 0, comm,
                       "Option -train_load needs dynamic sleepers (%s > 0, got %g)", t.enabled() ? "-track_sleeper_mass" : "-sleeper_mass",
                       t.enabled() ? t.sleeper_mass : o.sleeper.mass);

  auto& b = o.bond;
  PetscOptionsBegin(comm, nullptr, "Glue bonds (parallel bond models)", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(enum_option(in, {"-bond_model", "", "parallel-bond model: `revised` (the seed paper's four types, spec §4), `classic` "
                             "(Potyondy–Cundall / PFC, spec §2.1)", ""}, {"none", "revised", "classic"}, b.model));
  PetscCall(enum_option(in, {"-bond_create", "", "when the glue bonds the bed: `start` = at set-up (on a restart from an unbonded bed: after "
                             "the preparation); `step` = at the end of step `-bond_create_step` (0: after step 1; on a restart past it: "
                             "after the first step); `never` = only when a driver calls `Simulation::create_bonds()`; `cycles` = when the "
                             "train load's cycles start, at the end of `-train_hold` (the load-case protocol). Once per run (remembered "
                             "in checkpoints)", "`cycles` needs `-train_load`"}, {"start", "step", "never", "cycles"}, b.create));
  PetscCall(int_option(in, {"-bond_create_step", "steps", "step for `-bond_create step`", "≥ 0"}, b.create_step));
  PetscCall(real_option(in, {"-bond_modulus", "Pa", "bond modulus E*: k̄_n = E*/L_b (Table 2: 19 MPa for 33 kg/m³, 39 MPa for 48 kg/m³)",
                             "> 0"}, b.modulus));
  PetscCall(real_option(in, {"-bond_stiffness_ratio", "", "normal-to-shear bond stiffness ratio η = k̄_n/k̄_s", "> 0"}, b.stiffness_ratio));
  PetscCall(bool_option(in, {"-bond_refine_bsn", "", "ballast–sleeper noncontact (BS-N) bonds as 7 sub-bonds of radius ρ_c/3; `false`: one "
                             "disk of radius ρ_c", ""}, b.refine_bsn));
  PetscCall(enum_option(in, {"-bond_radius_source", "", "radii R₁, R₂ of the bond geometry: the body's volume-equivalent radius or the "
                             "touching pebble's (A11; the same for one-sphere bodies)", ""}, {"particle", "pebble"}, b.radius_source));
  PetscCall(enum_option(in, {"-bond_section", "", "cross-section for I, J of contact bonds: disk of radius √(S/π) (A7) or the annulus between "
                             "overlap circle and bond rim", ""}, {"disk", "annulus"}, b.section));
  PetscCall(real_option(in, {"-bond_classic_radius_factor", "", "classic: λ̄, r̄ = λ̄·min(R_A, R_B) (λ̄·R_A to the sleeper)", "> 0"},
                        b.classic_radius_factor));
  PetscCall(real_option(in, {"-bond_classic_modulus", "Pa", "classic: Ē*, k̄_n = Ē*/(R_A + R_B) (Ē*/R_A to the sleeper); 0 = `-bond_modulus`",
                             "≥ 0 (negative: error)"}, b.classic_modulus));
  PetscCall(real_option(in, {"-bond_classic_stiffness_ratio", "", "classic: κ̄* = k̄_n/k̄_s; 0 = `-bond_stiffness_ratio`", "≥ 0 (negative: error)"},
                        b.classic_stiffness_ratio));
  // Strengths default to infinity (unbreakable, spec A19); PETSc reads "inf" as well.
  PetscCall(any_real_option(in, {"-bond_tensile_strength", "Pa", "tensile strength σ̄_c; default: unbreakable (A19); `inf` is accepted", "> 0"},
                            format_real(b.strength.tensile), b.strength.tensile));
  PetscCall(any_real_option(in, {"-bond_cohesion", "Pa", "cohesion c̄ of the shear strength τ̄_c = c̄ − σ̄₀ tan φ̄; default: unbreakable", "> 0"},
                            format_real(b.strength.cohesion), b.strength.cohesion));
  {
    double deg = b.strength.friction_angle * 180.0 / M_PI;
    PetscCall(real_option(in, {"-bond_friction_angle", "deg", "friction angle φ̄ of the bond shear strength", "[0, 90)"}, deg));
    b.strength.friction_angle = deg * M_PI / 180.0;
  }
  PetscCall(real_option(in, {"-bond_moment_factor", "", "β̄, weight of the moments in the rim stresses", "[0, 1]"}, b.strength.moment_factor));
  PetscOptionsEnd();
  // 0 stands for the revised model's value (the documented default); a negative value is an error.
  DEM_CHECK_COLLECTIVE(b.classic_modulus >= 0, comm, "Option -bond_classic_modulus must be >= 0 (0: the -bond_modulus), got %g",
                       b.classic_modulus);
  DEM_CHECK_COLLECTIVE(b.classic_stiffness_ratio >= 0, comm,
                       "Option -bond_classic_stiffness_ratio must be >= 0 (0: the -bond_stiffness_ratio), got %g", b.classic_stiffness_ratio);
  if (b.classic_modulus == 0.0) b.classic_modulus = b.modulus;
  if (b.classic_stiffness_ratio == 0.0) b.classic_stiffness_ratio = b.stiffness_ratio;
  DEM_CHECK_COLLECTIVE(b.modulus > 0, comm, "Option -bond_modulus must be > 0, got %g", b.modulus);
  DEM_CHECK_COLLECTIVE(b.stiffness_ratio > 0, comm, "Option -bond_stiffness_ratio must be > 0, got %g", b.stiffness_ratio);
  DEM_CHECK_COLLECTIVE(b.classic_radius_factor > 0, comm, "Option -bond_classic_radius_factor must be > 0, got %g", b.classic_radius_factor);
  DEM_CHECK_COLLECTIVE(b.create_step >= 0, comm, "Option -bond_create_step must be >= 0, got %d", (int)b.create_step);
  DEM_CHECK_COLLECTIVE(b.create != BondCreate::Cycles || o.train.enable, comm,
                       "Option -bond_create cycles bonds the bed when the train load's cycles start: it needs -train_load");
  DEM_CHECK_COLLECTIVE(b.strength.tensile > 0 && b.strength.cohesion > 0, comm,  // NaN fails too
                       "Options -bond_tensile_strength %g / -bond_cohesion %g must be > 0", b.strength.tensile, b.strength.cohesion);
  DEM_CHECK_COLLECTIVE(b.strength.friction_angle >= 0 && b.strength.friction_angle < 0.5 * M_PI, comm,
                       "Option -bond_friction_angle must be in [0, 90) degrees, got %g", b.strength.friction_angle * 180.0 / M_PI);
  DEM_CHECK_COLLECTIVE(b.strength.moment_factor >= 0 && b.strength.moment_factor <= 1, comm,
                       "Option -bond_moment_factor must be in [0, 1], got %g", b.strength.moment_factor);

  auto& gl = o.glue;
  PetscOptionsBegin(comm, nullptr, "Glue layer", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(real_option(in, {"-glue_amount", "kg/m³", "glue amount c_g per m³ of ballast bed (bulk volume, A20)", "≥ 0; must be 0 with `-bond_model none`"},
                        gl.amount));
  PetscCall(real_option(in, {"-glue_density", "kg/m³", "density ρ_g of the cured glue", "> 0"}, gl.density));
  PetscCall(real_option(in, {"-glue_bed_volume", "m³", "bed volume V_bed; 0 = box footprint × (surface − `-box_lo` z) − the sleeper's bounding box below "
                             "the surface (a track: the trapezoid's cross-section below the bed top × the length − the sleepers)", "≥ 0"},
                        gl.bed_volume));
  PetscCall(real_option(in, {"-glue_bed_top", "m", "height of the bed surface; 0 (or less) = top of the highest sphere", ""}, gl.bed_top));
  PetscCall(real_option(in, {"-glue_critical_size", "m", "D given directly, overriding the glue layer; 0 = from the glue layer",
                             "≥ 0; must be 0 with `-bond_model none`"}, gl.critical_size));
  PetscCall(real_option(in, {"-glue_max_relative_size", "", "largest accepted D / smallest radius",
                             "(0, 1]; D above it stops the run at creation *(setup)*"}, gl.max_relative_size));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(gl.amount >= 0, comm, "Option -glue_amount must be >= 0 kg/m^3, got %g", gl.amount);
  DEM_CHECK_COLLECTIVE(gl.density > 0, comm, "Option -glue_density must be > 0, got %g", gl.density);
  DEM_CHECK_COLLECTIVE(gl.bed_volume >= 0, comm, "Option -glue_bed_volume must be >= 0, got %g", gl.bed_volume);
  DEM_CHECK_COLLECTIVE(gl.critical_size >= 0, comm, "Option -glue_critical_size must be >= 0, got %g", gl.critical_size);
  DEM_CHECK_COLLECTIVE(gl.max_relative_size > 0 && gl.max_relative_size <= 1, comm,
                       "Option -glue_max_relative_size must be in (0, 1], got %g", gl.max_relative_size);
  DEM_CHECK_COLLECTIVE(b.model != dem::phys::BondModel::None || (gl.amount == 0.0 && gl.critical_size == 0.0), comm,
                       "Option -glue_amount %g / -glue_critical_size %g given with -bond_model none: choose revised or classic",
                       gl.amount, gl.critical_size);
  PetscCall(read_body_group_options(comm, table, o.groups));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode read_markdown_request(MPI_Comm comm, OptionTable& table, std::string& file) {
  PetscFunctionBeginUser;
  PetscOptionsBegin(comm, nullptr, "Option reference", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(string_option(in, {"-options_markdown", "", "write this table of options as Markdown to the file and stop before any simulation: "
                               "`build/ballast_dem -options_markdown docs/options.md` regenerates the tables between the file's "
                               "`generated` markers (its prose stays); a new file gets the tables alone", ""}, file));
  PetscOptionsEnd();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode check_unused_options(MPI_Comm comm) {
  PetscFunctionBeginUser;
  PetscInt n = 0;
  char** names = nullptr;
  char** values = nullptr;
  PetscCall(PetscOptionsLeftGet(nullptr, &n, &names, &values));
  // Options PETSc reads late (at finalize or on demand) are not ours to judge.
  static const char* petsc_prefixes[] = {"log", "options_", "malloc", "info", "help", "on_error", "fp_trap",
                                         "checkstack", "no_signal_handler", "objects_dump", "viewer", "mpi",
                                         "debugger", "start_in_debugger", "stop_for_debugger", "history",
                                         "nox", "use_gpu", "device", "petsc", "memory_view", "check_pointer",
                                         "skip_petscrc", "display", "x_virtual", "error_output", "v"};
  int bad = 0;
  for (PetscInt k = 0; k < n; ++k) {
    bool ours = true;
    for (const char* p : petsc_prefixes) {
      const std::size_t len = std::strlen(p);
      if (std::strncmp(names[k], p, len) == 0 && (p[len - 1] == '_' || names[k][len] == '\0' || names[k][len] == '_')) ours = false;
    }
    if (!ours) continue;
    PetscCall(PetscPrintf(comm, "ERROR: unknown option -%s %s (misspelled? see docs/options.md or -help)\n", names[k],
                          values[k] ? values[k] : ""));
    ++bad;
  }
  PetscCall(PetscOptionsLeftRestore(nullptr, &n, &names, &values));
  PetscCheck(bad == 0, comm, PETSC_ERR_USER_INPUT, "%d unknown option(s); the run stops before step 1", bad);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::io
