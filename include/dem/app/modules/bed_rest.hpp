#pragma once
/*
 * Module BedRest, -time_stop_at_rest r > 0 (bed preparation, docs/stones.md): every
 * -time_rest_check_every steps the bed's kinetic energy against r x its potential energy; the run
 * ends normally at the first check below it once a check above it has been seen (so a bed that
 * starts at rest is not declared settled before it moved), never while the box shakes; at the end
 * the bed's report (surface, porosity, interior porosity, the sleeper's seat).
 */
#include "dem/app/module.hpp"

namespace dem {

class BedRest final : public Module {
 public:
  explicit BedRest(Scene& scene) : scene_(scene) {}
  /// The rest test, at its cadence (collective).
  PetscErrorCode end_of_step() override;
  bool stop_run() const override { return at_rest_; }
  /// The bed's report on standard output (collective).
  PetscErrorCode after_run() override;

 private:
  Scene& scene_;
  bool armed_ = false, at_rest_ = false;
};

}  // namespace dem
