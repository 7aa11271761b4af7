#include "engine/simulation/simulation_impl.h"

namespace ks {
template class Simulation<3>;
}  // namespace ks
