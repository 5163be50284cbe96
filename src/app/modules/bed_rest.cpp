/*
 * The rest test of bed preparation and the bed's closing report.
 */
#include "dem/app/modules/bed_rest.hpp"

#include "dem/app/simulation.hpp"

#include <cmath>

namespace dem {

PetscErrorCode BedRest::end_of_step() {
  PetscFunctionBeginUser;
  const io::TimeOptions& t = scene_.opt.time;
  if (scene_.step % t.rest_check_every != 0) PetscFunctionReturn(PETSC_SUCCESS);
  BedReport bed;
  PetscCall(scene_.engine.bed_report(bed));
  const bool below = bed.potential > 0.0 && bed.kinetic < t.stop_at_rest * bed.potential && !t.shaking(scene_.time);
  if (!below) armed_ = true;
  else if (armed_) at_rest_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode BedRest::after_run() {
  PetscFunctionBeginUser;
  BedReport bed;
  PetscCall(scene_.engine.bed_report(bed, true));
  PetscCall(PetscPrintf(scene_.comm,
                        "bed %s at step %lld (t = %.6g s): E_kin %.4e J = %.3e of the potential energy %.6g J (-time_stop_at_rest %g); "
                        "surface at z = %.6g m, solid %.6g m^3 in %.6g m^3, porosity %.4f; interior (%.3g m in from walls, floor, surface and sleeper) "
                        "porosity %.4f\n",
                        at_rest_ ? "at rest" : "NOT at rest", scene_.step, scene_.time, bed.kinetic,
                        bed.potential > 0 ? bed.kinetic / bed.potential : 0.0, bed.potential, scene_.opt.time.stop_at_rest, bed.surface,
                        bed.solid_volume, bed.bulk_volume, bed.porosity, bed.window_inset, bed.window_porosity));
  if (!std::isnan(bed.sleeper_bottom))
    PetscCall(PetscPrintf(scene_.comm, "sleeper bottom at z = %.6g m: %.6g m of ballast below it\n", bed.sleeper_bottom,
                          bed.sleeper_bottom - scene_.opt.box.lo.z()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
