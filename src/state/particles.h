#pragma once
// Particles as a structure of arrays. Optional arrays are allocated only when the scene needs them
// (ARCHITECTURE.md, "Model only what the scene needs"): the affine matrix for APIC, the velocity
// gradient for viscosity, the deformation gradient when the scheme tracks F rather than J.
// The observed arrays are computed only for probes (stepper/stage_observer.h): they never feed back into
// the motion, so they are not part of the state hash.
#include <cstdint>
#include <tuple>
#include <vector>

#include "core/gather.h"
#include "core/types.h"

namespace ks {

template <int Dim>
struct Particles {
  std::vector<Vec<Dim>> position;                       // m
  std::vector<Vec<Dim>> velocity;                       // m/s
  std::vector<double> mass;                             // kg per unit thickness in 2D
  std::vector<double> reference_volume;                 // V0, m^2 in 2D
  std::vector<double> J;                                // det F = V / V0
  std::vector<Mat<Dim>> affine;                         // APIC C_p = B_p D_p^-1, 1/s
  std::vector<Mat<Dim>> velocity_gradient;              // grad v of the last update, 1/s
  std::vector<Mat<Dim>> deformation_gradient;           // F
  std::vector<std::uint32_t> id;                        // stable through re-sorting
  std::vector<Mat<Dim>> observed_deformation_gradient;  // F <- (I + dt L) F, when the scheme tracks J
  std::vector<Mat<Dim>> observed_velocity_gradient;     // L, when the scheme does not keep it

  std::size_t size() const { return position.size(); }

  // Reorders every allocated array so that new[k] = old[order[k]].
  void permute(const std::vector<std::uint32_t>& order) {
    permute_array(position, order);
    permute_array(velocity, order);
    permute_array(mass, order);
    permute_array(reference_volume, order);
    permute_array(J, order);
    permute_array(affine, order);
    permute_array(velocity_gradient, order);
    permute_array(deformation_gradient, order);
    permute_array(id, order);
    permute_array(observed_deformation_gradient, order);
    permute_array(observed_velocity_gradient, order);
  }

  // Calls f(name, data, bytes) for every allocated state array, in a fixed order (state hash, checkpoints).
  template <class F>
  void for_each_array(F&& f) const {
    visit_array(f, "position", position);
    visit_array(f, "velocity", velocity);
    visit_array(f, "mass", mass);
    visit_array(f, "reference_volume", reference_volume);
    visit_array(f, "J", J);
    visit_array(f, "affine", affine);
    visit_array(f, "velocity_gradient", velocity_gradient);
    visit_array(f, "deformation_gradient", deformation_gradient);
    visit_array(f, "id", id);
  }
  // The same for the observed arrays (checkpoints keep them; the state hash does not).
  template <class F>
  void for_each_observed_array(F&& f) const {
    visit_array(f, "observed_deformation_gradient", observed_deformation_gradient);
    visit_array(f, "observed_velocity_gradient", observed_velocity_gradient);
  }

 private:
  template <class T>
  void permute_array(std::vector<T>& array, const std::vector<std::uint32_t>& order) {
    gather(array, order, std::get<std::vector<T>>(scratch_));
  }
  std::tuple<std::vector<Vec<Dim>>, std::vector<double>, std::vector<Mat<Dim>>, std::vector<std::uint32_t>>
      scratch_;

  template <class F, class T>
  static void visit_array(F& f, const char* name, const std::vector<T>& array) {
    if (!array.empty()) f(name, static_cast<const void*>(array.data()), array.size() * sizeof(T));
  }
};

}  // namespace ks
