#pragma once
/*
 * Column names of -output_progress_columns, in table order: the option (io/options.cpp) and the
 * table (app/progress_table.hpp's ProgressColumn) share this one list.
 */
#include <array>

namespace dem::io {

inline constexpr std::array<const char*, 12> kProgressColumnNames = {"step",  "time",       "dt",      "wall",     "rate",     "eta",
                                                                     "cycle", "settlement", "kinetic", "residual", "contacts", "bonds"};

}  // namespace dem::io
