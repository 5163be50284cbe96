#pragma once
/*
 * The train load of a load case on the walls it drives (spec §7, eqs 54-57): the box test's
 * sleeper, or each sleeper of a track section, which the travelling load reaches (x_k - x_0) / v
 * after the first. The load counts its ramp, hold and cycles from its own time origin (the load
 * case's start, TrainOptions::start), the same for every wall. It comes on top of a wall's own
 * applied load (Wall::applied_force).
 */
#include "dem/io/options.hpp"
#include "dem/physics/train_load.hpp"
#include "dem/physics/wall.hpp"

#include <vector>

namespace dem {

struct TrainLoading {
  phys::TrainLoad load;
  double origin = 0.0;          ///< simulation time of the load's t = 0 [s]
  std::vector<char> loaded;     ///< per wall: the train load acts on it
  std::vector<double> delay;    ///< per wall: when the load reaches it after the first sleeper [s]

  /// Largest delay (a track's last sleeper) [s].
  double delay_max() const;
  /// Wall k's applied force at simulation time t: its own load, and the train's downwards.
  Vec3 applied_force(const std::vector<Wall>& walls, std::size_t k, double t) const {
    Vec3 f = walls[k].applied_force(t);
    if (loaded[k]) f.z() -= load.force(t - origin, delay[k]);
    return f;
  }
};

/// The train loading of the walls `make_walls` built from the same options, at their initial
/// positions: none without -train_enable.
TrainLoading make_train_loading(const io::RunOptions& opt, const std::vector<Wall>& walls);

}  // namespace dem
