// -contact_*: the linear spring-dashpot-Coulomb law of the pair and wall contacts
// (app/modules/pair_contacts.hpp, wall_contacts.hpp; docs/options.md, "Linear contact law").
#include "dem/app/module_options.hpp"

namespace dem {

using namespace io;  // the option readers and the option structs

PetscErrorCode read_contact_options(MPI_Comm comm, OptionTable& table, phys::ContactLaw& c, double& pebbles_per_stone_contact) {
  PetscFunctionBeginUser;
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
  PetscCall(real_option(in, {"-contact_pebbles_per_stone_contact", "", "stones: the mean number M of pebble contacts that make one contact "
                             "of two stones (or of a stone and a wall). k_n and k_s are divided by M, so that a stone contact is as stiff "
                             "as `-contact_kn` says whatever the stones' resolution. M is a bed's touching pebble contacts per touching "
                             "stone pair at rest, which postproc/resolution_series.py measures (1.11-1.13 at 5-40 pebbles on the quarter "
                             "box and 1.13 on the full box, docs/accuracy-vs-speed.md). 1: k_n and k_s per pebble contact, the paper's "
                             "reading", "≥ 1; 1 in a sphere scene *(setup)*"}, pebbles_per_stone_contact));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(pebbles_per_stone_contact >= 1.0, comm, "Option -contact_pebbles_per_stone_contact must be >= 1, got %g",
                       pebbles_per_stone_contact);
  // The division is the whole option: every contact, bond dashpot and time-step estimate then sees
  // the per-pebble stiffness (the same bits as giving -contact_kn / M and -contact_ks / M).
  if (pebbles_per_stone_contact != 1.0) {
    c.kn /= pebbles_per_stone_contact;
    c.ks /= pebbles_per_stone_contact;
  }
  DEM_CHECK_COLLECTIVE(c.kn > 0, comm, "Option -contact_kn must be > 0, got %g", c.kn);
  DEM_CHECK_COLLECTIVE(c.ks > 0, comm, "Option -contact_ks must be > 0, got %g", c.ks);
  DEM_CHECK_COLLECTIVE(c.friction >= 0, comm, "Option -contact_friction must be >= 0, got %g", c.friction);
  DEM_CHECK_COLLECTIVE(c.beta_n >= 0 && c.beta_n <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_normal) must be in [0, 1], got %g", c.beta_n);
  DEM_CHECK_COLLECTIVE(c.beta_s >= 0 && c.beta_s <= 1, comm, "Damping ratio (-contact_damping_ratio / -contact_damping_shear) must be in [0, 1], got %g", c.beta_s);
  DEM_CHECK_COLLECTIVE(c.gamma_n >= 0 && c.gamma_s >= 0, comm, "Options -contact_gamma_n %g / -contact_gamma_s %g must be >= 0", c.gamma_n, c.gamma_s);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
