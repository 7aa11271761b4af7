#pragma once
// `kickscope stages`: the stage list a scene's solver gives, and how the executor runs it when the run's
// probes watch it (which stages share a parallel region, where observers look), as text for a person.
#include <string>

#include "engine/scene/scene.h"

namespace ks {

std::string describe_stages(const Scene& scene);

}  // namespace ks
