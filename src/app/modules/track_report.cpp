/*
 * The track's series columns.
 */
#include "dem/app/modules/track_report.hpp"

#include "dem/app/simulation.hpp"
#include "dem/app/track.hpp"

namespace dem {

void TrackReport::add_series_groups(std::vector<SeriesGroup>& groups) {
  groups.push_back({track_series_columns(scene_.walls), [this](const EnergyReport&, std::vector<double>& row) -> PetscErrorCode {
                      const Simulation& sim = scene_.engine;
                      append_track_series(scene_.walls, [&](std::size_t k) { return sim.applied_force(k, scene_.time); },
                                          sim.train_cycle(), row);
                      return PETSC_SUCCESS;
                    }});
}

}  // namespace dem
