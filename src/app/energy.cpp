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

bool EnergyBudget::skip(const std::string& term) {
  const int k = accumulator_index(term);
  if (k < 0) return false;
  mask_[k] = 0.0;
  return true;
}

void EnergyBudget::book_force_increments(const double inc[4]) {
  acc_.slip += mask_[2] * inc[0];
  acc_.dashpot += mask_[3] * inc[1];
  acc_.release += mask_[5] * inc[2];
  acc_.bond_break += mask_[6] * inc[3];
}

void EnergyBudget::book_work(double body, double boundary) {
  acc_.body_work += mask_[0] * body;
  acc_.boundary_work += mask_[1] * boundary;
}

void EnergyBudget::restart(const EnergyStored& now) {
  acc_ = EnergyAccumulators{};
  baseline_ = now;
  work_scale_ = now.kinetic + now.strain + now.bond_strain;
}

int EnergyBudget::global_tallies(MPI_Comm comm, EnergyAccumulators& out) const {
  return MPI_Allreduce(acc_.data(), out.data(), EnergyAccumulators::kCount, MPI_DOUBLE, MPI_SUM, comm);
}

int EnergyBudget::report(MPI_Comm comm, const EnergyStored& now, EnergyReport& r) const {
  EnergyAccumulators glob;
  const int err = global_tallies(comm, glob);
  if (err != MPI_SUCCESS) return err;
  r = make_energy_report(glob, now, baseline_, std::max(work_scale_, std::abs(glob.body_work + glob.boundary_work)));
  return MPI_SUCCESS;
}

void EnergyBudget::note_series_row(const EnergyReport& r) { work_scale_ = std::max(work_scale_, std::abs(r.input)); }

void EnergyBudget::load(const double* tallies, bool keep_tallies, const double* baseline, double work_scale) {
  acc_ = EnergyAccumulators{};
  if (keep_tallies) std::copy(tallies, tallies + EnergyAccumulators::kCount, acc_.data());
  std::copy(baseline, baseline + EnergyStored::kCount, baseline_.data());
  work_scale_ = work_scale;
}

}  // namespace dem
