#include "dem/physics/timestep.hpp"
