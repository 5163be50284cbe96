// -sleeper_*: the box test's sleeper, a finite box wall (app/walls.cpp), and the bins of the
// SleeperReport module; the sleeper-body options it shares with the track's sleepers (-track_sleeper_*).
#include "dem/app/module_options.hpp"

namespace dem {

using namespace io;  // the option readers and the option structs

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

PetscErrorCode read_sleeper_options(MPI_Comm comm, OptionTable& table, SleeperOptions& s) {
  PetscFunctionBeginUser;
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
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
