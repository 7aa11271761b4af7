#include "engine/simulation/simulation_impl.h"

namespace ks {
template struct Model<2>;
template class Simulation<2>;
}  // namespace ks
