#pragma once
// Fixed-size Eigen types for the engine; everything is templated on the spatial dimension.
#include <Eigen/Core>
#include <Eigen/LU>  // determinant of F
#include <cstdint>
#include <type_traits>

namespace ks {

template <int Dim>
using Vec = Eigen::Matrix<double, Dim, 1>;
template <int Dim>
using Mat = Eigen::Matrix<double, Dim, Dim>;
template <int Dim>
using IVec = Eigen::Matrix<int, Dim, 1>;

// Zero of a scalar or of a fixed-size Eigen type (whose default constructor leaves it uninitialised).
template <class T>
T zero_of() {
  if constexpr (std::is_arithmetic_v<T>)
    return T(0);
  else
    return T::Zero();
}

}  // namespace ks
