#pragma once
/*
 * Module TrackReport, with a track section (-track_sleepers > 0, docs/track.md): the track's
 * series columns — the train cycle, the sleepers' mean and largest settlement, and per sleeper its
 * height, contact force and applied force (app/track.hpp). Last in the series, after the run's
 * own columns and the other modules'.
 */
#include "dem/app/module.hpp"

namespace dem {

class TrackReport final : public Module {
 public:
  explicit TrackReport(Scene& scene) : scene_(scene) {}
  void add_series_groups(std::vector<SeriesGroup>& groups) override;

 private:
  Scene& scene_;
};

}  // namespace dem
