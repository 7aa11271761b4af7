#pragma once
// Particles as a structure of arrays. Optional arrays are allocated only when the scene needs them
// (docs/architecture.md, "Model only what the scene needs"): the affine matrix for APIC, the velocity
// gradient for viscosity, the deformation gradient when the scheme tracks F rather than J, the pressure
// for the implicit integrator.
// The observed arrays are computed only for probes (engine/simulation/stage_observer.h): they never feed back
// into the motion, so they are not part of the state hash.
#include <algorithm>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <vector>

#include "engine/core/types.h"
#include "engine/executor/gather.h"
#include "engine/executor/parallel_region.h"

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
  std::vector<double> pressure;                         // the implicit integrator's solved pressure, Pa
  std::vector<std::uint32_t> id;                        // stable through re-sorting
  std::vector<Mat<Dim>> observed_deformation_gradient;  // F <- (I + dt L) F, when the scheme tracks J
  std::vector<Mat<Dim>> observed_velocity_gradient;     // L, when the scheme does not keep it

  std::size_t size() const { return position.size(); }

  // Reorders every allocated array so that new[k] = old[order[k]], and with them the caller's per-particle
  // arrays `along`. One parallel region for all of them (a region costs as much as gathering a small
  // array): in each round, one array of every element type is gathered into that type's scratch, then
  // swapped with it.
  template <class... Along>
  void permute(const std::vector<std::uint32_t>& order, std::vector<Along>&... along) {
    ArraysByType arrays;
    const auto add = [&](auto& array) {
      if (!array.empty())
        std::get<std::vector<std::remove_reference_t<decltype(array)>*>>(arrays).push_back(&array);
    };
    visit_typed(*this, [&](const char*, auto& array, bool) { add(array); });
    (add(along), ...);
    std::size_t rounds = 0;
    for_each_type(arrays, [&](const auto& list) {
      rounds = std::max(rounds, list.size());
      if (!list.empty()) scratch_for(list).resize(order.size());
    });
    parallel_region([&] {
      for (std::size_t round = 0; round < rounds; ++round) {
        for_each_type(arrays, [&](const auto& list) {
          if (round < list.size()) gather_share(*list[round], order, scratch_for(list));
        });
#pragma omp barrier
#pragma omp single
        for_each_type(arrays, [&](const auto& list) {
          if (round < list.size()) list[round]->swap(scratch_for(list));
        });
      }
    });
  }

  // Calls f(name, data, bytes) for every allocated state array, in a fixed order (state hash, checkpoints).
  template <class F>
  void for_each_array(F&& f) const {
    visit_typed(*this, [&](const char* name, const auto& array, bool observed) {
      if (!observed) visit_array(f, name, array);
    });
  }
  // The same for the observed arrays (checkpoints keep them; the state hash does not).
  template <class F>
  void for_each_observed_array(F&& f) const {
    visit_typed(*this, [&](const char* name, const auto& array, bool observed) {
      if (observed) visit_array(f, name, array);
    });
  }

  // Calls f(name, array) for every array, allocated or not, state then observed (a checkpoint writes them
  // from the const particles and fills them back).
  template <class F>
  void for_each_typed_array(F&& f) {
    visit_typed(*this, [&](const char* name, auto& array, bool) { f(name, array); });
  }
  template <class F>
  void for_each_typed_array(F&& f) const {
    visit_typed(*this, [&](const char* name, const auto& array, bool) { f(name, array); });
  }

 private:
  // Every array with its name, in the one fixed order; `observed` marks the arrays outside the state.
  template <class Self, class F>
  static void visit_typed(Self& self, F&& f) {
    f("position", self.position, false);
    f("velocity", self.velocity, false);
    f("mass", self.mass, false);
    f("reference_volume", self.reference_volume, false);
    f("J", self.J, false);
    f("affine", self.affine, false);
    f("velocity_gradient", self.velocity_gradient, false);
    f("deformation_gradient", self.deformation_gradient, false);
    f("pressure", self.pressure, false);
    f("id", self.id, false);
    f("observed_deformation_gradient", self.observed_deformation_gradient, true);
    f("observed_velocity_gradient", self.observed_velocity_gradient, true);
  }

  using Scratch = std::tuple<std::vector<Vec<Dim>>, std::vector<double>, std::vector<Mat<Dim>>,
                             std::vector<std::uint32_t>>;
  using ArraysByType =
      std::tuple<std::vector<std::vector<Vec<Dim>>*>, std::vector<std::vector<double>*>,
                 std::vector<std::vector<Mat<Dim>>*>, std::vector<std::vector<std::uint32_t>*>>;
  template <class F>
  static void for_each_type(ArraysByType& arrays, F&& f) {
    std::apply([&](auto&... lists) { (f(lists), ...); }, arrays);
  }
  template <class T>
  std::vector<T>& scratch_for(const std::vector<std::vector<T>*>&) {
    return std::get<std::vector<T>>(scratch_);
  }
  Scratch scratch_;

  template <class F, class T>
  static void visit_array(F& f, const char* name, const std::vector<T>& array) {
    if (!array.empty()) f(name, static_cast<const void*>(array.data()), array.size() * sizeof(T));
  }
};

}  // namespace ks
