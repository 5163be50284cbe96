#pragma once
/*
 * The high-speed-train load on the sleeper (physics spec §7, seed paper eqs 54-57):
 *   p(x) = A P0 [exp(-(x - c1)^2 / W) + exp(-(x - c2)^2 / W)],   x = v t  [m]
 *   f(t) = p(v t) / 2 + f_const                                   [N]
 * with A = 0.36, W = 2 w^2 = 0.78 m^2, c1 = 1.8 m, c2 = 4.3 m (the two bogies' axles passing), the
 * loaded length 6.1 m so that one cycle lasts T = 6.1 m / v, and f_const = 4 kN standing for the
 * weight of the track (A16: no extra gravity on the sleeper). Cycles follow back to back (f(0) =
 * f(T), so they join continuously).
 * Before the cycles the load-case protocol ramps the force linearly from 0 to f(0) over `ramp`
 * seconds and holds f(0) for `hold` seconds (equilibrate, bond); after `cycles` cycles (0: no
 * limit) the force stays at f(0).
 * On a track the same load travels along the sleepers: sleeper k, a distance x_k behind the first,
 * sees it `delay` = x_k / v later. Ramp and hold are common to all sleepers (the track's weight
 * comes on everywhere at once); the cycles, and the f(0) held until they arrive, are shifted by
 * the delay. Pure: no state, no MPI.
 */
#include <cmath>

namespace dem::phys {

struct TrainLoad {
  double axle_load = 17000.0 * 9.81;  ///< P0 [N] (17 t, A23)
  double speed = 300.0 / 3.6;         ///< v [m/s]
  double amplitude = 0.36;            ///< A [-]
  double width = 0.78;                ///< W = 2 w^2 [m^2]
  double centre1 = 1.8, centre2 = 4.3;  ///< axle positions of the Gaussian [m]
  double length = 6.1;                ///< loaded length [m]: one cycle lasts length / speed
  double f_const = 4000.0;            ///< [N]
  long long cycles = 0;               ///< number of cycles (0: no limit)
  double ramp = 0.0;                  ///< linear ramp from 0 to f(0) [s]
  double hold = 0.0;                  ///< f(0) held after the ramp, before the first cycle [s]

  double period() const { return length / speed; }
  /// Time at which the first cycle starts.
  double cycles_start() const { return ramp + hold; }
  /// f within a cycle, tau in [0, T].
  double cycle_force(double tau) const {
    const double x = speed * tau;
    const double p = amplitude * axle_load *
                     (std::exp(-(x - centre1) * (x - centre1) / width) + std::exp(-(x - centre2) * (x - centre2) / width));
    return 0.5 * p + f_const;
  }
  /// Time at which the last cycle ends (cycles > 0).
  double cycles_end() const { return cycles_start() + (double)cycles * period(); }
  /// Cycle number at time t (0-based; negative before the first cycle).
  double cycle_of(double t, double delay = 0.0) const { return std::floor((t - cycles_start() - delay) / period()); }
  /// The force magnitude at simulation time t [N] on a sleeper `delay` seconds behind the first
  /// (it acts downwards).
  double force(double t, double delay = 0.0) const {
    if (t < 0.0) return 0.0;  // before the load's time origin
    const double f0 = cycle_force(0.0);
    if (t < ramp) return f0 * (t / ramp);
    const double s = t - cycles_start() - delay;
    if (s < 0.0) return f0;
    const double T = period();
    const double k = std::floor(s / T);
    if (cycles > 0 && k >= (double)cycles) return f0;
    return cycle_force(s - k * T);
  }
};

}  // namespace dem::phys
