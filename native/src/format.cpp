#include "format.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace rik
{
  namespace
  {
    bool special(double x, std::string & out)
    {
      if (std::isnan(x))
        out = "nan";
      else if (std::isinf(x))
        out = x > 0 ? "inf" : "-inf";
      else
        return false;
      return true;
    }
  } // namespace

  std::string py_g(double x, int precision)
  {
    std::string out;
    if (special(x, out))
      return out;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", precision, x);
    return buf;
  }

  std::string py_repr(double x)
  {
    std::string out;
    if (special(x, out))
      return out;
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific);
    const std::string sci(buf, res.ptr);
    // sci is [-]d[.ddd]e(+|-)XX
    const std::size_t e_pos = sci.find('e');
    const bool negative = sci[0] == '-';
    std::string digits;
    for (std::size_t i = negative ? 1 : 0; i < e_pos; ++i)
      if (sci[i] != '.')
        digits += sci[i];
    const int exponent = std::atoi(sci.c_str() + e_pos + 1);
    if (negative)
      out = "-";
    if (exponent < -4 || exponent >= 16)
    {
      out += digits.substr(0, 1);
      if (digits.size() > 1)
        out += "." + digits.substr(1);
      char exp_buf[16];
      std::snprintf(exp_buf, sizeof exp_buf, "e%c%02d", exponent < 0 ? '-' : '+', std::abs(exponent));
      return out + exp_buf;
    }
    if (exponent >= 0)
    {
      const std::size_t whole = static_cast<std::size_t>(exponent) + 1;
      if (digits.size() <= whole)
        return out + digits + std::string(whole - digits.size(), '0') + ".0";
      return out + digits.substr(0, whole) + "." + digits.substr(whole);
    }
    return out + "0." + std::string(static_cast<std::size_t>(-exponent - 1), '0') + digits;
  }

  std::string py_list(const double * values, Index n, int decimals)
  {
    std::string out = "[";
    for (Index i = 0; i < n; ++i)
    {
      double x = values[i];
      if (decimals >= 0 && std::isfinite(x))
      {
        const double f = std::pow(10.0, decimals);
        x = std::nearbyint(x * f) / f;
      }
      if (i > 0)
        out += ", ";
      out += py_repr(x);
    }
    return out + "]";
  }

  std::string py_join(const std::vector<std::string> & parts, const std::string & separator)
  {
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i)
      out += (i ? separator : "") + parts[i];
    return out;
  }
} // namespace rik
