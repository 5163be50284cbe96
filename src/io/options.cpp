// io::read_engine_options: the engine's own option sections (bodies, box walls, decomposition, time
// integration, neighbour search, energy budget, output, checkpoints), in the order -help and
// docs/options.md show them; the modules' sections follow (app/module_options.hpp).
#include "dem/io/options.hpp"
#include "dem/io/progress_columns.hpp"

#include "dem/io/checkpoint.hpp"
#include "dem/io/option_values.hpp"
#include "dem/io/option_readers.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace dem::io {

PetscErrorCode read_engine_options(MPI_Comm comm, RunOptions& o, OptionTable& table) {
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
  PetscCall(enum_option(in, {"-domain_partition", "", "block partitioner: `metis` (METIS graph partition of the block grid; block weights "
                             "from the measured cost of its bodies, contacts and bonds, the ballast-sleeper bonds balanced apart where "
                             "that costs the total little; repartitions when unbalanced) or `grid` (fixed px×py×pz split by block "
                             "coordinates; never repartitioned)", ""}, {"metis", "grid"}, o.domain.method));
  PetscCall(int_list_option(in, {"-domain_grid", "ranks", "ranks per axis px,py,pz for `-domain_partition grid`",
                                 "each ≥ 1; px·py·pz = number of ranks *(partition, with `grid` on > 1 rank)*"}, o.domain.grid));
  PetscCall(real_option(in, {"-domain_max_imbalance", "", "repartition when max/mean rank weight exceeds this (METIS, > 1 rank); checked once "
                             "at set-up after the first neighbour build of a fresh run, then every `-domain_check_every` rebuilds, "
                             "and right after the glue bonds the bed at min(this, 1.02) (then also when the ballast–sleeper bonds sit on few ranks)", "≥ 1"},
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

  PetscOptionsBegin(comm, nullptr, "Time integration", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(real_option(in, {"-time_dt", "s", "time step; 0 = automatic: `-time_safety` × the f = 1 estimate, re-estimated at every neighbour "
                             "rebuild and used from the next step", "≥ 0; a fixed dt above the f = 1 estimate at start-up (or of the bonded "
                             "bed) is refused unless `-time_force_dt` *(setup)*"}, o.time.dt));
  PetscCall(real_option(in, {"-time_safety", "", "safety factor f of the automatic step", "(0, 1]"}, o.time.safety));
  PetscCall(bool_option(in, {"-time_force_dt", "", "accept a `-time_dt` above the f = 1 estimate", ""}, o.time.force_dt));
  PetscCall(bool_option(in, {"-time_sphere_orientation", "", "integrate the orientation of spheres (a stone's always is). No force depends "
                             "on it: it is output only, the `q` of snapshots and checkpoints. false keeps each sphere's orientation as it was "
                             "read, as LAMMPS's and LIGGGHTS's `nve/sphere` do; the trajectory is the same bits either way", ""},
                        o.time.sphere_orientation));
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
  PetscCall(enum_option(in, {"-neighbor_pair_test", "", "how the contact loop tests the listed sphere pairs: `one_pass` (distance and force "
                             "pair by pair), `blocks` (the distances of a block first, then the touching pairs; a pair apart reads no "
                             "history), `auto` (`blocks` when the list's histories exceed 4 MiB on a rank). Speed only; results unchanged", ""},
                        {"auto", "one_pass", "blocks"}, o.neighbor.pair_test));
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
