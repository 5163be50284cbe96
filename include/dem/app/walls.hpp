#pragma once
/// The walls of a run from its options: the six box planes (if enabled) and the sleeper (if
/// enabled), or a track's walls (app/track.hpp) instead of both.
#include "dem/io/options.hpp"
#include "dem/physics/wall.hpp"

#include <vector>

namespace dem {

std::vector<Wall> make_walls(const io::RunOptions& opt);

}  // namespace dem
