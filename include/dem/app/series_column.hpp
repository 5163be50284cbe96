#pragma once
#include <string>

namespace dem {

/// One series column: its name (series.csv's header, series.h5's dataset) and its units (series.h5's
/// `units` attribute, UDUNITS spelling as io/hdf5_util.hpp).
struct SeriesColumn {
  std::string name, units;
};

}  // namespace dem
