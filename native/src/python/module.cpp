// The nanobind module `_native`: the versions it was built with, the one error path, and the
// bindings of each area (arm, band and Newton, scores, spline, TOPP) from their own sources.
//
// Every C++ exception that crosses becomes a rik_pin error: std::invalid_argument (bad input,
// from the binding's checks or the core's validate()) a rik_pin.errors.NativeInputError
// (a ValueError), anything else a rik_pin.errors.NativeError (a RuntimeError).
#include "python/binding.hpp"

#include <pinocchio/config.hpp>

#include <boost/version.hpp>

#include <nanobind/stl/string.h>

#include <exception>
#include <stdexcept>
#include <string>

namespace
{
  namespace nb = nanobind;

  void raise(const char * name, const char * message)
  {
    const nb::object error = nb::module_::import_("rik_pin.errors").attr(name);
    PyErr_SetString(error.ptr(), message);
  }

  void translate(const std::exception_ptr & thrown, void *)
  {
    try
    {
      std::rethrow_exception(thrown);
    }
    catch (const std::invalid_argument & error)
    {
      raise("NativeInputError", error.what());
    }
    catch (const std::bad_alloc &)
    {
      throw; // nanobind's MemoryError
    }
    catch (const std::exception & error)
    {
      raise("NativeError", error.what());
    }
  }
} // namespace

NB_MODULE(_native, m)
{
  m.doc() = "Native core of rik_pin: band solver, Newton, Jacobian scores, spline refinement and TOPP-RA on "
            "Pinocchio's C++ API";

  // Build and run against the same Pinocchio: the model crosses the boundary as its boost
  // archive, and the kinematics must be the library the Python reference calls.
  const std::string built = PINOCCHIO_VERSION;
  const std::string running = nb::cast<std::string>(nb::module_::import_("pinocchio").attr("__version__"));
  if (running != built)
    throw nb::import_error(
      ("rik_pin._native was built against Pinocchio " + built + " but Pinocchio " + running
       + " is installed; rebuild the extension")
        .c_str());
  m.attr("PINOCCHIO_VERSION") = built;
  m.attr("EIGEN_VERSION") = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "."
                            + std::to_string(EIGEN_MINOR_VERSION);
  m.attr("BOOST_VERSION") = BOOST_VERSION;
  nb::register_exception_translator(&translate);

  rik::python::bind_arm(m);
  rik::python::bind_band(m);
  rik::python::bind_scores(m);
  rik::python::bind_spline(m);
  rik::python::bind_topp(m);
}
