#pragma once
// The surge front of a dam break against Martin & Moyce (1952), column width a and height 2a against
// the back wall x = 0 (cases/martin_moyce.json; the scene's "reference" checks the geometry): their
// front Z = x / a measured from the back wall, against T = t sqrt(2 g / a) (docs/physics.md, "Validation
// data"). The run's front is the leading particle's x plus half a particle spacing (the particle's extent, so
// that Z = 1 at the start), read at each of their times by linear interpolation between steps.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include "engine/simulation/simulation.h"

namespace ks {

struct SurgeFrontPoint {
  double T, Z;  // t sqrt(2 g / a), x / a
};

// Martin & Moyce (1952), the 2a-high column (docs/physics.md, "Validation data").
inline constexpr std::array<SurgeFrontPoint, 15> kMartinMoyceFront{{{0.41, 1.11},
                                                                    {0.84, 1.22},
                                                                    {1.19, 1.44},
                                                                    {1.43, 1.67},
                                                                    {1.63, 1.89},
                                                                    {1.83, 2.11},
                                                                    {1.98, 2.33},
                                                                    {2.20, 2.56},
                                                                    {2.32, 2.78},
                                                                    {2.51, 3.00},
                                                                    {2.65, 3.22},
                                                                    {2.83, 3.44},
                                                                    {2.98, 3.67},
                                                                    {3.11, 3.89},
                                                                    {3.33, 4.11}}};

template <int Dim>
class SurgeFront {
 public:
  SurgeFront(const Simulation<Dim>& sim, double gravity)
      : width_(sim.scene().bodies.front().max[0] - sim.scene().bodies.front().min[0]),
        half_spacing_(0.5 * sim.scene().cell_size / sim.scene().bodies.front().particles_per_cell),
        time_scale_(std::sqrt(2.0 * gravity / width_)),
        previous_{sim.clock().time * time_scale_, front(sim)} {}

  // Called after every step: reads off the data points whose T this step passed.
  void sample(const Simulation<Dim>& sim) {
    const SurgeFrontPoint now{sim.clock().time * time_scale_, front(sim)};
    while (next_ < kMartinMoyceFront.size() && kMartinMoyceFront[next_].T <= now.T) {
      const double fraction = (kMartinMoyceFront[next_].T - previous_.T) / (now.T - previous_.T);
      const double Z = previous_.Z + fraction * (now.Z - previous_.Z);
      squared_error_ += (Z - kMartinMoyceFront[next_].Z) * (Z - kMartinMoyceFront[next_].Z);
      ++next_;
    }
    previous_ = now;
  }
  // The data points the run reached, and the RMS of Z_run - Z_data over them (in column widths a).
  std::size_t points_compared() const { return next_; }
  std::optional<double> rms_error() const {
    if (next_ == 0) return std::nullopt;
    return std::sqrt(squared_error_ / static_cast<double>(next_));
  }

 private:
  double front(const Simulation<Dim>& sim) const {
    double x = 0.0;
    for (const Vec<Dim>& position : sim.particles().position) x = std::max(x, position[0]);
    return (x + half_spacing_) / width_;
  }

  double width_, half_spacing_, time_scale_;  // a (m), m, sqrt(2 g / a) (1/s)
  SurgeFrontPoint previous_;
  std::size_t next_ = 0;  // the first data point not yet passed
  double squared_error_ = 0.0;
};

}  // namespace ks
