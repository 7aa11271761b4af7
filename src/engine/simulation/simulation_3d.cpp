#include "engine/simulation/simulation_impl.h"

namespace ks {
template struct Model<3>;
template class Simulation<3>;
}  // namespace ks
