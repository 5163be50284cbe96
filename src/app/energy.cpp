#include "dem/app/energy.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace dem {

EnergyReport make_energy_report(const EnergyAccumulators& acc, const EnergyStored& now, const EnergyStored& base,
                                double work_scale) {
  EnergyReport r;
  r.acc = acc;
  r.stored = now;
  r.baseline = base;
  r.input = acc.body_work + acc.boundary_work;
  r.output = (now.kinetic - base.kinetic) + (now.strain - base.strain) + (now.bond_strain - base.bond_strain) + acc.slip +
             acc.dashpot + acc.local_damping + acc.release + acc.bond_break;
  r.residual = r.input - r.output;
  r.work_scale = work_scale;
  r.relative_residual = std::abs(r.residual) / std::max(work_scale, 1e-300);
  return r;
}

std::array<SeriesColumn, 13> energy_series_columns() {
  return {{{"kinetic", "J"}, {"strain", "J"}, {"bond_strain", "J"}, {"slip", "J"}, {"dashpot", "J"}, {"local_damping", "J"},
           {"release", "J"}, {"bond_break", "J"}, {"body_work", "J"}, {"boundary_work", "J"}, {"residual", "J"},
           {"relative_residual", "1"}, {"work_scale", "J"}}};
}

std::array<double, 13> energy_columns(const EnergyReport& r) {
  return {r.stored.kinetic, r.stored.strain, r.stored.bond_strain, r.acc.slip, r.acc.dashpot, r.acc.local_damping,
          r.acc.release, r.acc.bond_break, r.acc.body_work, r.acc.boundary_work, r.residual, r.relative_residual,
          r.work_scale};
}

int accumulator_index(const std::string& term) {
  static const char* names[EnergyAccumulators::kCount] = {"body_work", "boundary_work", "slip", "dashpot",
                                                          "local_damping", "release", "bond_break"};
  for (int k = 0; k < EnergyAccumulators::kCount; ++k)
    if (term == names[k]) return k;
  return -1;
}

}  // namespace dem
