#pragma once
/*
 * Local (Cundall) damping, -time_local_damping alpha > 0 (spec §1; bed preparation only):
 * F_ld = -alpha |F| sign(v) per component, the same for torque, and its energy term.
 */
#include "dem/app/module.hpp"

namespace dem {

class LocalDamping final : public Module {
 public:
  LocalDamping(Scene& scene, double alpha) : scene_(scene), alpha_(alpha) {}
  /// The first half of the step's damping work: the last damping force over this drift.
  void after_drift(const DriftContext& c) override;
  /// The damping force from the body's total force; its second half work (the rotation's at once).
  void add_body_forces(ForceContext& c) override;

 private:
  Scene& scene_;
  double alpha_;
};

}  // namespace dem
