#include "dem/io/options.hpp"

#include "dem/util/error.hpp"

#include <cmath>
#include <cstring>
#include <vector>

namespace dem::io {

namespace {

PetscErrorCode vec3_option(PetscOptionItems* PetscOptionsObject, const char* name, const char* help, Vec3& v) {
  PetscFunctionBeginUser;
  PetscReal a[3] = {v.x(), v.y(), v.z()};
  PetscInt n = 3;
  PetscBool set = PETSC_FALSE;
  PetscCall(PetscOptionsRealArray(name, help, nullptr, a, &n, &set));
  if (set) {
    PetscCheck(n == 3, PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT, "Option %s needs 3 comma-separated values, got %d", name, (int)n);
    v = Vec3(a[0], a[1], a[2]);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode string_option(PetscOptionItems* PetscOptionsObject, const char* name, const char* help, std::string& s) {
  PetscFunctionBeginUser;
  char buf[PETSC_MAX_PATH_LEN];
  PetscBool set = PETSC_FALSE;
  PetscCall(PetscOptionsString(name, help, nullptr, s.c_str(), buf, sizeof buf, &set));
  if (set) s = buf;
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class E>
PetscErrorCode enum_option(PetscOptionItems* PetscOptionsObject, const char* name, const char* help, const std::vector<const char*>& names, E& value) {
  PetscFunctionBeginUser;
  PetscInt idx = (PetscInt)value;
  PetscBool set = PETSC_FALSE;
  PetscCall(PetscOptionsEList(name, help, nullptr, names.data(), (PetscInt)names.size(), names[(int)value], &idx, &set));
  if (set) value = (E)idx;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode real_option(PetscOptionItems* PetscOptionsObject, const char* name, const char* help, double& v) {
  PetscFunctionBeginUser;
  PetscCall(PetscOptionsReal(name, help, nullptr, v, &v, nullptr));
  PetscCheck(std::isfinite(v), PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT, "Option %s must be a finite number, got %g", name, v);
  PetscFunctionReturn(PETSC_SUCCESS);
}

/// A comma-separated list of names, each one bit of `names`; "all" sets every bit. Errors name the
/// option, the word and the known names.
PetscErrorCode bits_option(PetscOptionItems* PetscOptionsObject, const char* name, const char* help,
                           const std::vector<const char*>& names, unsigned& bits) {
  PetscFunctionBeginUser;
  std::string list;
  PetscCall(string_option(PetscOptionsObject, name, help, list));
  if (list.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  std::string known;
  for (const char* n : names) known += std::string(known.empty() ? "" : ", ") + n;
  unsigned out = 0;
  std::size_t at = 0;
  while (at <= list.size()) {
    const std::size_t comma = std::min(list.find(',', at), list.size());
    const std::string word = list.substr(at, comma - at);
    bool found = word == "all";
    if (found) out = (1u << names.size()) - 1u;
    for (std::size_t k = 0; k < names.size() && !found; ++k)
      if (word == names[k]) { out |= 1u << k; found = true; }
    PetscCheck(found, PETSC_COMM_WORLD, PETSC_ERR_USER_INPUT, "Option %s %s: unknown entry '%s' (known: %s, all)", name, list.c_str(),
               word.c_str(), known.c_str());
    at = comma + 1;
  }
  bits = out;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace

PetscErrorCode read_options(MPI_Comm comm, RunOptions& o) {
  PetscFunctionBeginUser;

  PetscOptionsBegin(comm, nullptr, "Bodies: file or generated lattice", nullptr);
  PetscCall(string_option(PetscOptionsObject, "-input_file", "Text file, one sphere a line: x y z r, id x y z r, x y z r vx vy vz or id x y z r vx vy vz; # comments", o.input.file));
  PetscCall(string_option(PetscOptionsObject, "-input_generate", "Generate bodies instead of reading a file: lattice", o.input.generate));
  {
    PetscInt n = 3;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsIntArray("-input_lattice", "Lattice sites nx,ny,nz", nullptr, o.input.gen_n.data(), &n, &set));
    PetscCheck(!set || n == 3, comm, PETSC_ERR_USER_INPUT, "Option -input_lattice needs 3 values, got %d", (int)n);
  }
  PetscCall(real_option(PetscOptionsObject, "-input_spacing", "Lattice spacing [m]", o.input.gen_spacing));
  PetscCall(vec3_option(PetscOptionsObject, "-input_origin", "First lattice site [m]", o.input.gen_origin));
  PetscCall(real_option(PetscOptionsObject, "-input_radius_min", "Smallest generated radius [m]", o.input.gen_rmin));
  PetscCall(real_option(PetscOptionsObject, "-input_radius_max", "Largest generated radius [m]", o.input.gen_rmax));
  PetscCall(real_option(PetscOptionsObject, "-input_jitter", "Random site displacement per axis, +- [m]", o.input.gen_jitter));
  PetscCall(PetscOptionsInt("-input_seed", "Seed of the generator", nullptr, o.input.gen_seed, &o.input.gen_seed, nullptr));
  PetscCall(vec3_option(PetscOptionsObject, "-input_velocity", "Initial velocity of every body [m/s]", o.input.gen_velocity));
  PetscCall(real_option(PetscOptionsObject, "-input_velocity_noise", "Random initial velocity, +- per axis [m/s]", o.input.gen_velocity_noise));
  PetscCall(real_option(PetscOptionsObject, "-input_density", "Solid density [kg/m^3]", o.input.density));
  PetscCall(string_option(PetscOptionsObject, "-input_stones", "Stone file (ballast_bed): clump templates and one stone a line, id template sieve_size x y z qw qx qy qz", o.input.stones));
  PetscCall(PetscOptionsBool("-input_lock_rotation", "Lock the rotation of every body", nullptr, o.input.lock_rotation, &o.input.lock_rotation, nullptr));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.input.density > 0, comm, "Option -input_density must be > 0, got %g", o.input.density);
  DEM_CHECK_COLLECTIVE(o.input.generate.empty() || (o.input.gen_rmin > 0 && o.input.gen_rmax >= o.input.gen_rmin), comm,
                       "Options -input_radius_min %g / -input_radius_max %g: need 0 < min <= max", o.input.gen_rmin, o.input.gen_rmax);
  DEM_CHECK_COLLECTIVE(o.input.generate.empty() || o.input.generate == "lattice", comm,
                       "Option -input_generate: unknown generator '%s' (known: lattice)", o.input.generate.c_str());
  DEM_CHECK_COLLECTIVE((int)!o.input.file.empty() + (int)!o.input.stones.empty() + (int)!o.input.generate.empty() <= 1, comm,
                       "Options -input_file '%s', -input_stones '%s', -input_generate '%s': give only one source of bodies",
                       o.input.file.c_str(), o.input.stones.c_str(), o.input.generate.c_str());

  PetscOptionsBegin(comm, nullptr, "Box walls", nullptr);
  PetscCall(PetscOptionsBool("-box_walls", "Six planar walls on the box faces", nullptr, o.box.walls, &o.box.walls, nullptr));
  PetscCall(vec3_option(PetscOptionsObject, "-box_lo", "Lower box corner [m]", o.box.lo));
  PetscCall(vec3_option(PetscOptionsObject, "-box_hi", "Upper box corner [m]", o.box.hi));
  PetscOptionsEnd();
  for (int d = 0; d < 3; ++d)
    DEM_CHECK_COLLECTIVE(o.box.hi[d] > o.box.lo[d], comm, "Options -box_lo/-box_hi: hi must exceed lo on every axis (axis %d: %g <= %g)", d,
                         o.box.hi[d], o.box.lo[d]);

  PetscOptionsBegin(comm, nullptr, "Decomposition", nullptr);
  PetscCall(enum_option(PetscOptionsObject, "-domain_partition", "Block partitioner", {"metis", "grid"}, o.domain.method));
  {
    PetscInt g[3] = {o.domain.grid[0], o.domain.grid[1], o.domain.grid[2]}, n = 3;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsIntArray("-domain_grid", "Ranks per axis for -domain_partition grid", nullptr, g, &n, &set));
    PetscCheck(!set || n == 3, comm, PETSC_ERR_USER_INPUT, "Option -domain_grid needs 3 values, got %d", (int)n);
    for (int d = 0; d < 3; ++d) o.domain.grid[d] = (int)g[d];
  }
  PetscCall(real_option(PetscOptionsObject, "-domain_max_imbalance", "Repartition when max/mean rank weight exceeds this", o.domain.max_imbalance));
  PetscCall(PetscOptionsInt("-domain_check_every", "Neighbour rebuilds between imbalance checks", nullptr, o.domain.check_every, &o.domain.check_every, nullptr));
  PetscCall(PetscOptionsInt("-domain_max_blocks", "Upper bound on the number of blocks", nullptr, o.domain.max_blocks, &o.domain.max_blocks, nullptr));
  PetscCall(real_option(PetscOptionsObject, "-domain_margin", "Extra space around the box [m]", o.domain.margin));
  {
    std::string axes;
    PetscCall(string_option(PetscOptionsObject, "-domain_periodic", "Periodic axes (any of x, y, z): the box is the period there", axes));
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
  PetscCall(real_option(PetscOptionsObject, "-contact_kn", "Normal stiffness [N/m]", c.kn));
  PetscCall(real_option(PetscOptionsObject, "-contact_ks", "Shear stiffness [N/m]", c.ks));
  PetscCall(real_option(PetscOptionsObject, "-contact_friction", "Coulomb friction coefficient", c.friction));
  {
    PetscBool set = PETSC_FALSE;
    double beta = c.beta_n;
    PetscCall(PetscOptionsReal("-contact_damping_ratio", "Damping ratio of both dashpots", nullptr, beta, &beta, &set));
    if (set) c.beta_n = c.beta_s = beta;
  }
  PetscCall(real_option(PetscOptionsObject, "-contact_damping_normal", "Normal damping ratio", c.beta_n));
  PetscCall(real_option(PetscOptionsObject, "-contact_damping_shear", "Shear damping ratio", c.beta_s));
  PetscCall(enum_option(PetscOptionsObject, "-contact_dashpot", "Dashpot form", {"ratio", "mass_proportional"}, c.dashpot));
  PetscCall(real_option(PetscOptionsObject, "-contact_gamma_n", "Normal dashpot rate, mass_proportional [1/s]", c.gamma_n));
  PetscCall(real_option(PetscOptionsObject, "-contact_gamma_s", "Shear dashpot rate, mass_proportional [1/s]", c.gamma_s));
  PetscCall(enum_option(PetscOptionsObject, "-contact_coulomb", "Normal force of the Coulomb limit", {"spring", "total"}, c.coulomb));
  PetscCall(enum_option(PetscOptionsObject, "-contact_torque_arm", "Lever arm", {"contact_point", "radius"}, c.arm));
  PetscCall(enum_option(PetscOptionsObject, "-contact_shear_rotation", "Shear force frame update", {"rotate", "project"}, c.rotation));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(c.kn > 0, comm, "Option -contact_kn must be > 0, got %g", c.kn);
  DEM_CHECK_COLLECTIVE(c.ks > 0, comm, "Option -contact_ks must be > 0, got %g", c.ks);
  DEM_CHECK_COLLECTIVE(c.friction >= 0, comm, "Option -contact_friction must be >= 0, got %g", c.friction);
  DEM_CHECK_COLLECTIVE(c.beta_n >= 0 && c.beta_n <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_normal) must be in [0, 1], got %g", c.beta_n);
  DEM_CHECK_COLLECTIVE(c.beta_s >= 0 && c.beta_s <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_shear) must be in [0, 1], got %g", c.beta_s);
  DEM_CHECK_COLLECTIVE(c.gamma_n >= 0 && c.gamma_s >= 0, comm, "Options -contact_gamma_n %g / -contact_gamma_s %g must be >= 0", c.gamma_n, c.gamma_s);

  PetscOptionsBegin(comm, nullptr, "Time integration", nullptr);
  PetscCall(real_option(PetscOptionsObject, "-time_dt", "Time step [s], 0 = automatic", o.time.dt));
  PetscCall(real_option(PetscOptionsObject, "-time_safety", "Safety factor f of the automatic time step", o.time.safety));
  PetscCall(PetscOptionsBool("-time_force_dt", "Accept a time step above the f = 1 estimate", nullptr, o.time.force_dt, &o.time.force_dt, nullptr));
  PetscCall(PetscOptionsInt("-time_steps", "Number of steps", nullptr, o.time.steps, &o.time.steps, nullptr));
  PetscCall(real_option(PetscOptionsObject, "-time_local_damping", "Local (Cundall) damping coefficient", o.time.local_damping));
  PetscCall(real_option(PetscOptionsObject, "-time_stop_at_rest",
                        "End the run when the kinetic energy falls below this fraction of the bed's potential energy (0 = off)",
                        o.time.stop_at_rest));
  PetscCall(PetscOptionsInt("-time_rest_check_every", "Steps between the checks of -time_stop_at_rest", nullptr, o.time.rest_check_every,
                            &o.time.rest_check_every, nullptr));
  PetscCall(vec3_option(PetscOptionsObject, "-time_gravity", "Gravity [m/s^2]", o.time.gravity));
  PetscCall(vec3_option(PetscOptionsObject, "-time_shake_acceleration", "Amplitude of the box's shaking acceleration [m/s^2]",
                        o.time.shake_acceleration));
  PetscCall(real_option(PetscOptionsObject, "-time_shake_frequency", "Frequency of the shaking [Hz]", o.time.shake_frequency));
  PetscCall(real_option(PetscOptionsObject, "-time_shake_from", "Shake from this time [s]", o.time.shake_from));
  PetscCall(real_option(PetscOptionsObject, "-time_shake_until", "Shake while t < this [s]; 0 = no shaking", o.time.shake_until));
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
  PetscCall(real_option(PetscOptionsObject, "-neighbor_skin", "Verlet skin [m]", o.neighbor.skin));
  PetscCall(PetscOptionsBool("-neighbor_sort", "Re-sort bodies spatially at rebuilds", nullptr, o.neighbor.sort, &o.neighbor.sort, nullptr));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.neighbor.skin > 0, comm, "Option -neighbor_skin must be > 0, got %g", o.neighbor.skin);

  PetscOptionsBegin(comm, nullptr, "Energy budget", nullptr);
  PetscCall(PetscOptionsBool("-energy_track", "Accumulate the energy budget", nullptr, o.energy.track, &o.energy.track, nullptr));
  PetscCall(string_option(PetscOptionsObject, "-energy_debug_skip", "Drop one term from the accumulation (tests)", o.energy.debug_skip));
  PetscOptionsEnd();

  PetscOptionsBegin(comm, nullptr, "Output", nullptr);
  PetscCall(string_option(PetscOptionsObject, "-output_dir", "Output folder", o.output.dir));
  PetscCall(PetscOptionsInt("-output_series_every", "Steps between time-series rows", nullptr, o.output.series_every, &o.output.series_every, nullptr));
  PetscCall(PetscOptionsInt("-output_snapshot_every", "Steps between snapshots (0 = final only)", nullptr, o.output.snapshot_every, &o.output.snapshot_every, nullptr));
  PetscCall(PetscOptionsBool("-output_snapshots", "Write HDF5 snapshots", nullptr, o.output.snapshots, &o.output.snapshots, nullptr));
  PetscCall(PetscOptionsBool("-output_contacts", "Per-contact fields in snapshots", nullptr, o.output.contacts, &o.output.contacts, nullptr));
  PetscCall(string_option(PetscOptionsObject, "-output_final_dump", "Final-state text dump", o.output.final_dump));
  PetscCall(PetscOptionsInt("-output_progress_every", "Steps between progress lines (0 = off)", nullptr, o.output.progress_every, &o.output.progress_every, nullptr));
  PetscCall(PetscOptionsInt("-output_contacts_every", "Per-contact fields only in snapshots at multiples of this step (0 = every snapshot)",
                            nullptr, o.output.contacts_every, &o.output.contacts_every, nullptr));
  {
    PetscReal r[6] = {0, 0, 0, 0, 0, 0};
    PetscInt n = 6;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsRealArray("-output_contacts_region", "Only contacts and bonds whose point lies in xlo,ylo,zlo,xhi,yhi,zhi [m]", nullptr,
                                    r, &n, &set));
    PetscCheck(!set || n == 6, comm, PETSC_ERR_USER_INPUT, "Option -output_contacts_region needs 6 values xlo,ylo,zlo,xhi,yhi,zhi, got %d", (int)n);
    if (set) {
      o.output.contacts_region_set = true;
      o.output.contacts_region_lo = Vec3(r[0], r[1], r[2]);
      o.output.contacts_region_hi = Vec3(r[3], r[4], r[5]);
      for (int d = 0; d < 3; ++d)
        PetscCheck(r[d] < r[d + 3], comm, PETSC_ERR_USER_INPUT, "Option -output_contacts_region: hi must exceed lo on every axis (axis %d: %g >= %g)", d,
                   r[d], r[d + 3]);
    }
  }
  PetscCall(bits_option(PetscOptionsObject, "-output_contact_fields", "Per-contact field groups: geometry,force,energy | all",
                        {"geometry", "force", "energy"}, o.output.contact_fields));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(o.output.series_every >= 1, comm, "Option -output_series_every must be >= 1, got %d", (int)o.output.series_every);
  DEM_CHECK_COLLECTIVE(o.output.contacts_every >= 0, comm, "Option -output_contacts_every must be >= 0, got %d", (int)o.output.contacts_every);

  PetscOptionsBegin(comm, nullptr, "Checkpoint and restart", nullptr);
  PetscCall(PetscOptionsInt("-checkpoint_every", "Steps between checkpoints (0 = off)", nullptr, o.checkpoint.every, &o.checkpoint.every, nullptr));
  PetscCall(string_option(PetscOptionsObject, "-checkpoint_file", "Checkpoint file", o.checkpoint.file));
  PetscCall(string_option(PetscOptionsObject, "-checkpoint_restart", "Restart from this checkpoint", o.checkpoint.restart));
  PetscCall(real_option(PetscOptionsObject, "-checkpoint_walltime", "Checkpoint and stop after this many seconds (0 = off)", o.checkpoint.walltime));
  PetscCall(real_option(PetscOptionsObject, "-checkpoint_debug_stall", "Seconds to sleep before the rename (tests)", o.checkpoint.debug_stall));
  PetscCall(PetscOptionsBool("-checkpoint_at_end", "Write a checkpoint at the end", nullptr, o.checkpoint.at_end, &o.checkpoint.at_end, nullptr));
  PetscOptionsEnd();
  if (o.checkpoint.file.empty()) o.checkpoint.file = o.output.dir + "/checkpoint.h5";

  auto& s = o.sleeper;
  PetscInt nbins = 2;
  PetscBool bins_set = PETSC_FALSE;
  PetscOptionsBegin(comm, nullptr, "Sleeper (finite box wall)", nullptr);
  PetscCall(PetscOptionsBool("-sleeper_enable", "Add the sleeper", nullptr, s.enable, &s.enable, nullptr));
  PetscCall(vec3_option(PetscOptionsObject, "-sleeper_center", "Centre [m]", s.center));
  PetscCall(vec3_option(PetscOptionsObject, "-sleeper_size", "Full extents [m]", s.size));
  PetscCall(real_option(PetscOptionsObject, "-sleeper_mass", "Mass [kg], 0 = infinite", s.mass));
  PetscCall(string_option(PetscOptionsObject, "-sleeper_free", "Free directions (xyz translations, XYZ rotations)", s.free));
  PetscCall(vec3_option(PetscOptionsObject, "-sleeper_force", "Constant applied force [N]", s.force));
  PetscCall(vec3_option(PetscOptionsObject, "-sleeper_force_amplitude", "Amplitude of a sinusoidal applied force [N]", s.force_amplitude));
  PetscCall(real_option(PetscOptionsObject, "-sleeper_force_frequency", "Frequency of the sinusoidal force [Hz]", s.force_frequency));
  PetscCall(vec3_option(PetscOptionsObject, "-sleeper_velocity", "Prescribed velocity when kinematic [m/s]", s.velocity));
  PetscCall(PetscOptionsBool("-sleeper_bondable", "Faces accept glue bonds", nullptr, s.bondable, &s.bondable, nullptr));
  PetscCall(PetscOptionsIntArray("-sleeper_bins", "Energy bins per face: nu (along the sleeper, y), nv (across: x on the bottom, z on the sides)",
                                 nullptr, s.bins.data(), &nbins, &bins_set));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(!bins_set || nbins == 2, comm, "Option -sleeper_bins needs 2 comma-separated integers nu,nv, got %d values", (int)nbins);
  DEM_CHECK_COLLECTIVE(s.bins[0] > 0 && s.bins[1] > 0 && s.bins[0] <= 10000 && s.bins[1] <= 10000, comm,
                       "Option -sleeper_bins %d,%d: both counts must be in [1, 10000]", (int)s.bins[0], (int)s.bins[1]);
  DEM_CHECK_COLLECTIVE(s.mass >= 0, comm, "Option -sleeper_mass must be >= 0 (0 = infinite), got %g", s.mass);
  DEM_CHECK_COLLECTIVE(s.size.minCoeff() > 0, comm, "Option -sleeper_size must be > 0 on every axis");
  DEM_CHECK_COLLECTIVE(std::strspn(s.free.c_str(), "xyzXYZ") == s.free.size(), comm,
                       "Option -sleeper_free: '%s' has characters other than xyzXYZ", s.free.c_str());

  auto& tr = o.train.load;
  PetscOptionsBegin(comm, nullptr, "Train load on the sleeper", nullptr);
  PetscCall(PetscOptionsBool("-train_load", "Apply the train load to the sleeper", nullptr, o.train.enable, &o.train.enable, nullptr));
  PetscCall(real_option(PetscOptionsObject, "-train_axle_load", "Axle load P0 [N]", tr.axle_load));
  PetscCall(real_option(PetscOptionsObject, "-train_speed", "Train speed v [m/s]", tr.speed));
  PetscCall(real_option(PetscOptionsObject, "-train_amplitude", "Gaussian amplitude factor A", tr.amplitude));
  PetscCall(real_option(PetscOptionsObject, "-train_width", "Gaussian width W = 2 w^2 [m^2]", tr.width));
  {
    PetscReal centres[2] = {tr.centre1, tr.centre2};
    PetscInt n = 2;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsRealArray("-train_centres", "Axle positions c1,c2 [m]", nullptr, centres, &n, &set));
    PetscCheck(!set || n == 2, comm, PETSC_ERR_USER_INPUT, "Option -train_centres needs 2 values, got %d", (int)n);
    tr.centre1 = centres[0];
    tr.centre2 = centres[1];
  }
  PetscCall(real_option(PetscOptionsObject, "-train_length", "Loaded length: one cycle lasts length / speed [m]", tr.length));
  PetscCall(real_option(PetscOptionsObject, "-train_fconst", "Constant part f_const [N]", tr.f_const));
  {
    PetscInt n = (PetscInt)tr.cycles;
    PetscCall(PetscOptionsInt("-train_cycles", "Number of cycles (0: no limit)", nullptr, n, &n, nullptr));
    tr.cycles = n;
  }
  PetscCall(real_option(PetscOptionsObject, "-train_ramp", "Ramp from 0 to f(0) [s]", tr.ramp));
  PetscCall(real_option(PetscOptionsObject, "-train_hold", "Hold f(0) before the first cycle [s]", tr.hold));
  PetscCall(real_option(PetscOptionsObject, "-train_start",
                        "Simulation time of the load's t = 0 [s]; < 0: when the load case starts (fresh run: 0; restart: see docs)",
                        o.train.start));
  PetscCall(PetscOptionsBool("-train_reset", "At the start of the cycles: restart the energy budget, the face bins and the settlement reference",
                             nullptr, o.train.reset, &o.train.reset, nullptr));
  PetscCall(PetscOptionsBool("-train_stop_at_end", "End the run after the last cycle (-train_cycles)", nullptr, o.train.stop_at_end,
                             &o.train.stop_at_end, nullptr));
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
  PetscOptionsBegin(comm, nullptr, "Track section (N sleepers on a bed with shoulders and slopes)", nullptr);
  PetscCall(PetscOptionsInt("-track_sleepers", "Number of sleepers (0: no track)", nullptr, t.sleepers, &t.sleepers, nullptr));
  PetscCall(real_option(PetscOptionsObject, "-track_spacing", "Sleeper spacing along x [m]", t.spacing));
  PetscCall(vec3_option(PetscOptionsObject, "-track_sleeper_size", "Sleeper width (x), length (y), height (z) [m]", t.sleeper_size));
  PetscCall(real_option(PetscOptionsObject, "-track_sleeper_bottom", "z of the sleepers' underside [m]", t.sleeper_bottom));
  PetscCall(real_option(PetscOptionsObject, "-track_sleeper_mass", "Mass of each sleeper [kg], 0 = fixed", t.sleeper_mass));
  PetscCall(string_option(PetscOptionsObject, "-track_sleeper_free", "Free directions of each sleeper (xyzXYZ)", t.sleeper_free));
  PetscCall(vec3_option(PetscOptionsObject, "-track_sleeper_force", "Constant force on each sleeper [N]", t.sleeper_force));
  PetscCall(real_option(PetscOptionsObject, "-track_crest_halfwidth", "Half the bed's top width [m]", t.crest_halfwidth));
  PetscCall(real_option(PetscOptionsObject, "-track_crest_height", "z of the bed's crest [m]", t.crest_height));
  PetscCall(real_option(PetscOptionsObject, "-track_slope", "Side slopes: horizontal run per unit rise", t.slope));
  PetscCall(PetscOptionsBool("-track_end_walls", "Planar walls at the track's ends (box_lo.x, box_hi.x)", nullptr, t.end_walls, &t.end_walls, nullptr));
  PetscCall(bits_option(PetscOptionsObject, "-track_glue_regions", "Where the glue bonds: crib,shoulder,under_sleeper | all",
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
    DEM_CHECK_COLLECTIVE(t.sleeper_mass >= 0, comm, "Option -track_sleeper_mass must be >= 0 (0 = fixed), got %g", t.sleeper_mass);
    DEM_CHECK_COLLECTIVE(t.sleeper_free.find_first_not_of("xyzXYZ") == std::string::npos, comm,
                         "Option -track_sleeper_free: '%s' has characters other than xyzXYZ", t.sleeper_free.c_str());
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
  PetscCall(enum_option(PetscOptionsObject, "-bond_model", "Bond model", {"none", "revised", "classic"}, b.model));
  PetscCall(enum_option(PetscOptionsObject, "-bond_create", "When bonds form", {"start", "step", "never", "cycles"}, b.create));
  PetscCall(PetscOptionsInt("-bond_create_step", "Step at which bonds form (-bond_create step)", nullptr, b.create_step, &b.create_step, nullptr));
  PetscCall(real_option(PetscOptionsObject, "-bond_modulus", "Bond modulus E* [Pa]", b.modulus));
  PetscCall(real_option(PetscOptionsObject, "-bond_stiffness_ratio", "Normal-to-shear bond stiffness ratio eta", b.stiffness_ratio));
  PetscCall(PetscOptionsBool("-bond_refine_bsn", "Seven sub-bonds for ballast-sleeper noncontact bonds", nullptr, b.refine_bsn, &b.refine_bsn, nullptr));
  PetscCall(enum_option(PetscOptionsObject, "-bond_radius_source", "Radii in the bond geometry", {"particle", "pebble"}, b.radius_source));
  PetscCall(enum_option(PetscOptionsObject, "-bond_section", "Bond cross-section", {"disk", "annulus"}, b.section));
  PetscCall(real_option(PetscOptionsObject, "-bond_classic_radius_factor", "Classic model: radius multiplier lambda_bar", b.classic_radius_factor));
  PetscCall(real_option(PetscOptionsObject, "-bond_classic_modulus", "Classic model: bond modulus Ebar [Pa], 0 = -bond_modulus", b.classic_modulus));
  PetscCall(real_option(PetscOptionsObject, "-bond_classic_stiffness_ratio", "Classic model: kappa_bar, 0 = -bond_stiffness_ratio", b.classic_stiffness_ratio));
  {
    // Strengths default to infinity (unbreakable, spec A19); PETSc reads "inf" as well.
    PetscReal v = b.strength.tensile;
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsReal("-bond_tensile_strength", "Tensile strength [Pa] (default: unbreakable)", nullptr, v, &v, &set));
    if (set) b.strength.tensile = v;
    v = b.strength.cohesion;
    PetscCall(PetscOptionsReal("-bond_cohesion", "Shear strength (cohesion) [Pa] (default: unbreakable)", nullptr, v, &v, &set));
    if (set) b.strength.cohesion = v;
    double deg = b.strength.friction_angle * 180.0 / M_PI;
    PetscCall(real_option(PetscOptionsObject, "-bond_friction_angle", "Friction angle of the bond shear strength [deg]", deg));
    b.strength.friction_angle = deg * M_PI / 180.0;
  }
  PetscCall(real_option(PetscOptionsObject, "-bond_moment_factor", "Moment contribution factor beta_bar", b.strength.moment_factor));
  PetscOptionsEnd();
  if (b.classic_modulus == 0.0) b.classic_modulus = b.modulus;
  if (b.classic_stiffness_ratio == 0.0) b.classic_stiffness_ratio = b.stiffness_ratio;
  DEM_CHECK_COLLECTIVE(b.modulus > 0, comm, "Option -bond_modulus must be > 0, got %g", b.modulus);
  DEM_CHECK_COLLECTIVE(b.stiffness_ratio > 0, comm, "Option -bond_stiffness_ratio must be > 0, got %g", b.stiffness_ratio);
  DEM_CHECK_COLLECTIVE(b.classic_modulus > 0, comm, "Option -bond_classic_modulus must be > 0, got %g", b.classic_modulus);
  DEM_CHECK_COLLECTIVE(b.classic_stiffness_ratio > 0, comm, "Option -bond_classic_stiffness_ratio must be > 0, got %g", b.classic_stiffness_ratio);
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
  PetscCall(real_option(PetscOptionsObject, "-glue_amount", "Glue per m^3 of ballast bed [kg/m^3]", gl.amount));
  PetscCall(real_option(PetscOptionsObject, "-glue_density", "Density of the cured glue [kg/m^3]", gl.density));
  PetscCall(real_option(PetscOptionsObject, "-glue_bed_volume", "Bed volume [m^3], 0 = from the box and the bed top", gl.bed_volume));
  PetscCall(real_option(PetscOptionsObject, "-glue_bed_top", "Height of the bed surface [m], 0 = top of the highest sphere", gl.bed_top));
  PetscCall(real_option(PetscOptionsObject, "-glue_critical_size", "Critical bonding size D [m] (overrides the glue layer)", gl.critical_size));
  PetscCall(real_option(PetscOptionsObject, "-glue_max_relative_size", "Largest accepted D / smallest radius", gl.max_relative_size));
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
