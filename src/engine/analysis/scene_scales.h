#pragma once
// Scales of a scene that make probe values and run metrics comparable across cases.
#include <algorithm>
#include <cmath>

#include "engine/scene/scene.h"

namespace ks {

struct SceneScales {
  double g = 9.81;           // |gravity|, m/s^2 (standard gravity when the scene has none)
  double height = 0.0;       // H: the top of the highest body above the floor, m
  double free_fall_speed;    // sqrt(2 g H), m/s: no particle can fall faster
  double hydrostatic_scale;  // rho0 g H, Pa
};

inline SceneScales scene_scales(const Scene& scene) {
  SceneScales s;
  double g2 = 0.0;
  for (double component : scene.gravity) g2 += component * component;
  if (g2 > 0.0) s.g = std::sqrt(g2);
  for (const BodySpec& body : scene.bodies) s.height = std::max(s.height, body.max.back());
  s.free_fall_speed = std::sqrt(2.0 * s.g * s.height);
  s.hydrostatic_scale = scene.materials.at(scene.bodies.front().material_index).density * s.g * s.height;
  return s;
}

}  // namespace ks
