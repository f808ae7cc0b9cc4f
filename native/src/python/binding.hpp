// What every binding source shares: nanobind, the input array types and their views.
//
// Inputs come in as C-contiguous float64 numpy arrays (nanobind converts others); outputs are
// the core's own structs, bound field by field, their Eigen members crossing as numpy arrays
// through nanobind's Eigen casters. Bad input throws std::invalid_argument, which module.cpp
// maps to rik_pin.errors.NativeInputError, like the core's own checks.
#pragma once

#include "arm.hpp"
#include "common.hpp"

#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace rik::python
{
  namespace nb = nanobind;

  using In1 = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
  using In2 = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
  using InAny = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

  /// A read-only (n,) view of contiguous doubles, kept alive by the Python object `owner`.
  using View1 = Eigen::Map<const Vector>;

  inline void require(bool condition, const std::string & message)
  {
    if (!condition)
      throw std::invalid_argument(message);
  }

  inline void check_configurations(const Arm & arm, const In2 & Q, const char * name)
  {
    require(
      static_cast<int>(Q.shape(1)) == arm.nq, std::string(name) + " must have shape (N, nq) with nq = "
                                                + std::to_string(arm.nq) + ", got (N, " + std::to_string(Q.shape(1))
                                                + ")");
  }

  inline Eigen::Map<const Vector> row(const In2 & A, std::size_t i)
  {
    return Eigen::Map<const Vector>(A.data() + i * A.shape(1), static_cast<Index>(A.shape(1)));
  }

  inline Eigen::Map<const RowMatrix> matrix(const In2 & A)
  {
    return Eigen::Map<const RowMatrix>(A.data(), static_cast<Index>(A.shape(0)), static_cast<Index>(A.shape(1)));
  }

  inline Eigen::Map<const Vector> vector(const In1 & a)
  {
    return Eigen::Map<const Vector>(a.data(), static_cast<Index>(a.shape(0)));
  }

  /// A new numpy array of `shape` holding a copy of `data` (the array owns its memory).
  inline nb::ndarray<nb::numpy, double> owned(const double * data, std::initializer_list<std::size_t> shape)
  {
    std::size_t size = 1;
    for (std::size_t n : shape)
      size *= n;
    double * copy = new double[size];
    std::copy(data, data + size, copy);
    nb::capsule owner(copy, [](void * p) noexcept { delete[] static_cast<double *>(p); });
    return nb::ndarray<nb::numpy, double>(copy, shape, owner);
  }

  void bind_arm(nb::module_ & m);
  void bind_band(nb::module_ & m);
  void bind_scores(nb::module_ & m);
  void bind_spline(nb::module_ & m);
  void bind_topp(nb::module_ & m);
} // namespace rik::python
