// -bond_*, -glue_*: the parallel-bond models and the glue layer of the GlueBonds module
// (app/modules/glue_bonds.hpp; docs/bonds.md).
#include "dem/app/module_options.hpp"

namespace dem {

using namespace io;  // the option readers and the option structs

PetscErrorCode read_glue_options(MPI_Comm comm, OptionTable& table, RunOptions& o) {
  PetscFunctionBeginUser;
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
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
