// The train load of spec §7 (eqs 54-57): the check values printed there (1e-6 relative), cycle
// continuity and count, the protocol ramp and hold, and the load on the sleeper wall.
#include <gtest/gtest.h>

#include "dem/app/train_loading.hpp"
#include "dem/physics/train_load.hpp"

#include <cmath>

using dem::phys::TrainLoad;

namespace {
void near_rel(double got, double want, double tol, const char* what) {
  EXPECT_NEAR(got / want, 1.0, tol) << what << ": got " << got << ", want " << want;
}
/// Golden-section search for the maximum of f on [a, b] (unimodal there).
double argmax(const TrainLoad& L, double a, double b) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int k = 0; k < 200; ++k) {
    if (L.cycle_force(c) > L.cycle_force(d)) b = d;
    else a = c;
    c = b - g * (b - a);
    d = a + g * (b - a);
  }
  return 0.5 * (a + b);
}
}  // namespace

TEST(TrainLoad, SpecCheckValues) {
  const TrainLoad L;  // defaults: 17 t axle, 300 km/h, 0.36, 0.78 m^2, 1.8 / 4.3 m, 6.1 m, 4 kN
  const double T = L.period();
  near_rel(T, 6.1 / (300.0 / 3.6), 1e-15, "T");
  near_rel(L.force(0.0), 4471.41, 1e-6, "f(0)");
  near_rel(L.cycle_force(T), 4471.41, 1e-6, "f(T)");
  near_rel(L.force(0.5 * T), 12099.15, 1e-6, "f(T/2)");
  const double t1 = argmax(L, 0.0, 0.5 * T), t2 = argmax(L, 0.5 * T, T);
  EXPECT_NEAR(t1, 0.021610, 1e-6);
  EXPECT_NEAR(t2, 0.051590, 1e-6);
  near_rel(L.cycle_force(t1), 34028.57, 1e-6, "first peak");
  near_rel(L.cycle_force(t2), 34028.57, 1e-6, "second peak");
  // Cycle mean 19 376.4 N (spec §7), by the trapezoidal rule on 1e5 intervals.
  double sum = 0.0;
  const int n = 100000;
  for (int k = 0; k <= n; ++k) sum += (k == 0 || k == n ? 0.5 : 1.0) * L.cycle_force(T * k / n);
  near_rel(sum / n, 19376.4, 3e-6, "cycle mean");
}

TEST(TrainLoad, CyclesJoinAndStopAfterTheirCount) {
  TrainLoad L;
  L.cycles = 3;
  const double T = L.period();
  for (int k = 1; k < 3; ++k) {
    EXPECT_NEAR(L.force(k * T - 1e-9), L.force(k * T + 1e-9), 1e-3) << "cycle " << k << " joins continuously";
    near_rel(L.force(k * T + 0.021610), 34028.57, 1e-6, "peak of a later cycle");
  }
  near_rel(L.force(3 * T + 0.021610), L.force(0.0), 1e-15, "after the last cycle the force stays at f(0)");
  EXPECT_DOUBLE_EQ(L.cycle_of(2.5 * T), 2.0);
}

TEST(TrainLoad, RampAndHoldBeforeTheCycles) {
  TrainLoad L;
  L.ramp = 0.1;
  L.hold = 0.05;
  const double f0 = L.cycle_force(0.0);
  EXPECT_DOUBLE_EQ(L.force(0.0), 0.0);
  near_rel(L.force(0.05), 0.5 * f0, 1e-15, "half way up the ramp");
  near_rel(L.force(0.12), f0, 1e-15, "hold");
  near_rel(L.force(0.15 + 0.021610), 34028.57, 1e-6, "first peak after ramp and hold");
  EXPECT_DOUBLE_EQ(L.cycle_of(0.149), -1.0);
  EXPECT_EQ(L.force(-1e-9), 0.0) << "no load before its time origin";
}

TEST(TrainLoad, ActsDownwardsOnTheSleeperWithItsConstantForce) {
  std::vector<dem::Wall> walls(2);
  walls[1].mass = 46.0;
  walls[1].load_const = dem::Vec3(0, 0, -10.0);
  dem::TrainLoading train;
  train.loaded = {0, 1};
  train.delay = {0.0, 0.0};
  const double T = train.load.period();
  const dem::Vec3 f = train.applied_force(walls, 1, 0.5 * T);
  EXPECT_NEAR(f.z(), -10.0 - 12099.15, 1e-2);
  EXPECT_EQ(f.x(), 0.0);
  EXPECT_EQ(f.y(), 0.0);
  EXPECT_EQ(train.applied_force(walls, 0, 0.5 * T).z(), 0.0) << "a wall the train does not load";
  // A load case that starts at t0 = 1.7 s (from a prepared bed) counts its cycles from there.
  train.origin = 1.7;
  EXPECT_NEAR(train.applied_force(walls, 1, 1.7 + 0.5 * T).z(), -10.0 - 12099.15, 1e-2);
  EXPECT_EQ(train.applied_force(walls, 1, 1.69).z(), -10.0) << "only the constant force before the origin";
}
