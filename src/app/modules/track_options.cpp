// -track_*: a track section of N sleepers on a bed with shoulders and slopes (app/track.hpp),
// checked against the box, the sleeper and the train load read before it.
#include "dem/app/module_options.hpp"

namespace dem {

using namespace io;  // the option readers and the option structs

PetscErrorCode read_track_options(MPI_Comm comm, OptionTable& table, RunOptions& o) {
  PetscFunctionBeginUser;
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
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
