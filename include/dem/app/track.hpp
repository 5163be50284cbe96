#pragma once
/*
 * A track section in the engine (docs/track.md): its profile from the options, and its walls —
 * the floor and the two slope planes (never bondable, like box walls, spec A12), the end planes
 * unless disabled, and N sleepers (finite boxes named sleeper_<k>, bondable faces), each loaded by
 * the one travelling train load with its own delay x_k / v.
 */
#include "dem/app/series_column.hpp"
#include "dem/app/train_loading.hpp"
#include "dem/app/walls.hpp"
#include "dem/io/options.hpp"
#include "dem/shapes/track_profile.hpp"

#include <functional>
#include <string>
#include <vector>

namespace dem {

/// The track's geometry from -track_* and the box (floor at box_lo.z, centre line mid-box in y);
/// with `walls`, each sleeper's underside where its wall is now (sleepers settle with the bed).
shapes::TrackProfile track_profile(const io::RunOptions& opt, const std::vector<Wall>* walls = nullptr);

/// The walls of a track run, in this order: floor, slope at low y, slope at high y, [end at lo.x,
/// end at hi.x], sleeper_0 .. sleeper_{N-1}.
std::vector<Wall> make_track_walls(const io::RunOptions& opt);

/// True if `name` is one of a track's sleepers.
bool is_track_sleeper(const Wall& w);

/// A track's series columns (docs/output.md): train_cycle, track_settlement_mean,
/// track_settlement_max, then per sleeper sleeper_<k>_z, _contact_force_z, _applied_force_z.
std::vector<SeriesColumn> track_series_columns(const std::vector<Wall>& walls);
/// Their values now (settlement = a sleeper's z when the cycles started - its z now; NaN before,
/// and then so are the mean and the largest); `applied_force(k)`: wall k's applied force now.
void append_track_series(const std::vector<Wall>& walls, const std::function<Vec3(std::size_t)>& applied_force,
                         double train_cycle, std::vector<double>& row);

}  // namespace dem
