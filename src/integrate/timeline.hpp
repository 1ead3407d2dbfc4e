#pragma once
// The integer timeline of hierarchical power-of-two time steps. Time bin b has the step
// dt_max / 2^b; the run's time [t_begin, t_end] is an integer number of bin-0 steps and one tick
// is dt_max / 2^max_bins, so every output time (a bin-0 boundary) is a synchronisation point
// where all particles end their steps together.
#include <cmath>
#include <cstdint>

namespace isph::integrate {

struct Timeline {
  double t_begin = 0;
  double dt_max = 0;  // bin-0 step
  int max_bins = 30;
  int64_t ti_end = 0; // tick of t_end

  int64_t ticks_per_bin0() const { return int64_t{1} << max_bins; }
  int64_t step_ticks(int bin) const { return int64_t{1} << (max_bins - bin); }
  double tick() const { return dt_max / static_cast<double>(ticks_per_bin0()); }
  double time_of(int64_t ti) const { return t_begin + static_cast<double>(ti) * tick(); }
  double dt_of(int64_t ticks) const { return static_cast<double>(ticks) * tick(); }

  // Smallest bin whose step is <= dt (dt_max/2^b <= dt); may exceed max_bins (caller checks).
  int bin_for(double dt) const {
    if (!(dt < dt_max)) return 0;
    const double r = std::log2(dt_max / dt);
    int b = static_cast<int>(std::ceil(r - 1e-12));
    return b < 0 ? 0 : b;
  }
  // Makes the bin legal for a step starting at tick ti: the step must start on a multiple of
  // its own length (smaller steps are always possible).
  int aligned_bin(int bin, int64_t ti) const {
    while (bin < max_bins && ti % step_ticks(bin) != 0) ++bin;
    return bin;
  }
};

}  // namespace isph::integrate
