// -train_*: the train load of the LoadCase module (app/modules/load_case.hpp; spec eqs 54-57).
#include "dem/app/module_options.hpp"

namespace dem {

using namespace io;  // the option readers and the option structs

PetscErrorCode read_train_options(MPI_Comm comm, OptionTable& table, TrainOptions& train) {
  PetscFunctionBeginUser;
  auto& tr = train.load;
  PetscOptionsBegin(comm, nullptr, "Train load on the sleeper", nullptr);
  const Reader in{PetscOptionsObject, comm, table};
  PetscCall(bool_option(in, {"-train_load", "", "apply the train load to the sleeper (or to every track sleeper, delayed by x_k / v)",
                             "needs the sleeper (`-sleeper_enable`) or a track, with dynamic sleepers (`-sleeper_mass` or `-track_sleeper_mass` > 0)"}, train.enable));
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
                             "checkpoint's time (a case that starts from a prepared bed)", ""}, train.start));
  PetscCall(bool_option(in, {"-train_reset", "", "when the cycles start (after ramp and hold, after the bonding of `-bond_create cycles`): "
                             "restart the energy budget from the state then, empty the sleeper-face bins and take the sleeper's height as "
                             "the settlement reference (series column `settlement`). Done once per case (a restart of the case does not "
                             "repeat it). false: the budget runs on from the case's start (the settlement reference is still taken)", ""},
                        train.reset));
  PetscCall(bool_option(in, {"-train_stop_at_end", "", "end the run normally (final series row, snapshot, checkpoint) at the first step after "
                             "the last cycle, so a load case needs no step count (`-time_steps` stays an upper bound)",
                             "needs `-train_load` and `-train_cycles` > 0"}, train.stop_at_end));
  PetscOptionsEnd();
  DEM_CHECK_COLLECTIVE(tr.speed > 0 && tr.length > 0 && tr.width > 0, comm,
                       "Options -train_speed %g, -train_length %g, -train_width %g must be > 0", tr.speed, tr.length, tr.width);
  DEM_CHECK_COLLECTIVE(tr.axle_load >= 0 && tr.f_const >= 0 && tr.amplitude >= 0, comm,
                       "Options -train_axle_load %g, -train_fconst %g, -train_amplitude %g must be >= 0", tr.axle_load,
                       tr.f_const, tr.amplitude);
  DEM_CHECK_COLLECTIVE(tr.cycles >= 0 && tr.ramp >= 0 && tr.hold >= 0, comm,
                       "Options -train_cycles %lld, -train_ramp %g, -train_hold %g must be >= 0", tr.cycles, tr.ramp, tr.hold);
  DEM_CHECK_COLLECTIVE(!train.stop_at_end || (train.enable && tr.cycles > 0), comm,
                       "Option -train_stop_at_end needs -train_load and -train_cycles > 0 (got %lld cycles)", tr.cycles);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
