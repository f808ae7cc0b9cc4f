// Python's number formatting, so that native messages read exactly like the reference's.
#pragma once

#include "common.hpp"

#include <string>
#include <vector>

namespace rik
{
  /// format(x, f".{precision}g") (C's %g, with Python's 'inf' / 'nan').
  std::string py_g(double x, int precision = 6);
  /// repr(x) of a Python float: shortest round-trip digits, '1e-05', '1.0', '-0.0'.
  std::string py_repr(double x);
  /// str(list_of_floats) of values rounded as np.round(x, decimals) (no rounding if < 0).
  std::string py_list(const double * values, Index n, int decimals = -1);
  std::string py_join(const std::vector<std::string> & parts, const std::string & separator);
} // namespace rik
