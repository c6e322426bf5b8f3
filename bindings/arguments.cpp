// The converters of arguments.hpp, and their Python face (smoothstack._core.as_*).
#include "arguments.hpp"

#include <nanobind/eigen/dense.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace nb::literals;

namespace arg {
namespace {
using smoothstack::InvalidInput;

// numpy's scalar and array types, looked up once (leaked: they outlive the module's teardown).
struct Numpy {
  nb::handle module, generic, ndarray, float64;
  Numpy() {
    nb::module_ np = nb::module_::import_("numpy");
    module = np.release();
    generic = nb::object(nb::borrow(module).attr("generic")).release();
    ndarray = nb::object(nb::borrow(module).attr("ndarray")).release();
    float64 = nb::object(nb::borrow(module).attr("float64")).release();
  }
};
const Numpy& numpy() {
  static const Numpy np;
  return np;
}

std::string shortRepr(nb::handle h) {
  std::string text = nb::repr(h).c_str();
  return text.size() <= 60 ? text : text.substr(0, 57) + "...";
}

// The dtype kind of a numpy scalar or 0-d array ('f', 'i', 'u', 'b', 'c'...), or 0 if h is
// neither.
char numpyScalarKind(nb::handle h) {
  const Numpy& np = numpy();
  const bool scalar = PyObject_IsInstance(h.ptr(), np.generic.ptr()) == 1;
  if (!scalar) {
    if (PyObject_IsInstance(h.ptr(), np.ndarray.ptr()) != 1) return 0;
    if (nb::cast<int>(h.attr("ndim")) != 0) return 0;
  }
  return nb::cast<std::string>(h.attr("dtype").attr("kind"))[0];
}

bool isRealKind(char kind) { return kind == 'f' || kind == 'i' || kind == 'u'; }

// A Python int (not a bool) as a double: too large for a double is refused.
double intAsDouble(nb::handle h, const std::string& what) {
  const double out = PyLong_AsDouble(h.ptr());
  if (out == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw InvalidInput(what + " is too large: " + shortRepr(h));
  }
  return out;
}
}  // namespace

double real(nb::handle h, const std::string& what) {
  if (PyFloat_Check(h.ptr())) return PyFloat_AS_DOUBLE(h.ptr());  // float and numpy.float64
  if (PyLong_Check(h.ptr()) && !PyBool_Check(h.ptr())) return intAsDouble(h, what);
  const char kind = numpyScalarKind(h);
  if (!isRealKind(kind)) {
    throw InvalidInput(what + " must be a real number, got " + shortRepr(h));
  }
  return kind == 'f' ? nb::cast<double>(h.attr("__float__")())
                     : intAsDouble(h.attr("__int__")(), what);
}

std::optional<double> optionalReal(nb::handle h, const std::string& what) {
  if (h.is_none()) return std::nullopt;
  return real(h, what);
}

long long integer(nb::handle h, const std::string& what) {
  nb::object as_int;
  if (PyLong_Check(h.ptr()) && !PyBool_Check(h.ptr())) {
    as_int = nb::borrow(h);
  } else {
    const char kind = PyFloat_Check(h.ptr()) ? 'f' : numpyScalarKind(h);
    if (kind == 'i' || kind == 'u') {
      as_int = h.attr("__int__")();
    } else if (kind == 'f') {
      const double value = PyFloat_Check(h.ptr()) ? PyFloat_AS_DOUBLE(h.ptr())
                                                  : nb::cast<double>(h.attr("__float__")());
      if (!std::isfinite(value) || value != std::floor(value)) {
        throw InvalidInput(what + " must be an integer, got " + shortRepr(h));
      }
      as_int = nb::steal(PyLong_FromDouble(value));
    } else {
      throw InvalidInput(what + " must be an integer, got " + shortRepr(h));
    }
  }
  int overflow = 0;
  const long long out = PyLong_AsLongLongAndOverflow(as_int.ptr(), &overflow);
  if (overflow != 0) {
    throw InvalidInput(what + " = " + shortRepr(as_int) +
                       " is out of the range of a 64-bit integer");
  }
  return out;
}

long long atLeast(nb::handle h, const std::string& what, long long minimum) {
  const long long out = integer(h, what);
  if (out < minimum) {
    throw InvalidInput(what + " must be >= " + std::to_string(minimum) + ", got " +
                       std::to_string(out));
  }
  return out;
}

bool flag(nb::handle h, const std::string& what) {
  if (PyBool_Check(h.ptr())) return h.ptr() == Py_True;
  if (numpyScalarKind(h) == 'b') return nb::cast<bool>(h.attr("__bool__")());
  throw InvalidInput(what + " must be True or False, got " + shortRepr(h));
}

std::string name(nb::handle h, const std::string& what) {
  if (!PyUnicode_Check(h.ptr()) || PyUnicode_GetLength(h.ptr()) == 0) {
    throw InvalidInput(what + " must be a non-empty string, got " + shortRepr(h));
  }
  return nb::cast<std::string>(h);
}

nb::object array(nb::handle h, const std::string& what, int ndim) {
  auto checkDims = [&](nb::handle a) {
    const int got = nb::cast<int>(a.attr("ndim"));
    if (ndim >= 0 && got != ndim) {
      const std::string shape = ndim == 2 ? "(m, n)" : ndim == 1 ? "(m,)" : "";
      throw InvalidInput(what + " must be " + std::to_string(ndim) + "-D " + shape +
                         ", got shape " + nb::repr(a.attr("shape")).c_str());
    }
  };
  // The common case, no copy: a C-contiguous float64 array.
  nb::ndarray<const double, nb::c_contig, nb::device::cpu> exact;
  if (PyObject_IsInstance(h.ptr(), numpy().ndarray.ptr()) == 1 && nb::try_cast(h, exact, false)) {
    checkDims(h);
    return nb::borrow(h);
  }
  if (h.is_none() || PyUnicode_Check(h.ptr()) || PyBytes_Check(h.ptr())) {
    throw InvalidInput(what + " must be a numeric array, got " + shortRepr(h));
  }
  nb::object raw;
  try {
    raw = numpy().module.attr("asarray")(h);
  } catch (const nb::python_error& e) {
    throw InvalidInput(what + " must be a numeric array (" + e.what() + ")");
  }
  const char kind = nb::cast<std::string>(raw.attr("dtype").attr("kind"))[0];
  if (kind == 'c') throw InvalidInput(what + " must be real, got a complex array");
  if (!isRealKind(kind)) {
    throw InvalidInput(what + " must be an array of numbers, got dtype " +
                       nb::cast<std::string>(raw.attr("dtype").attr("name")) + " (" + shortRepr(h) +
                       ")");
  }
  checkDims(raw);
  return numpy().module.attr("ascontiguousarray")(raw, "dtype"_a = numpy().float64);
}

// The items of a sequence that is not a str, bytes or mapping.
std::vector<nb::object> items(nb::handle h, const std::string& what, const char* expected) {
  if (!PySequence_Check(h.ptr()) || PyUnicode_Check(h.ptr()) || PyBytes_Check(h.ptr())) {
    throw InvalidInput(what + " must be " + expected + ", got " + shortRepr(h));
  }
  std::vector<nb::object> out;
  const Py_ssize_t n = PySequence_Size(h.ptr());
  for (Py_ssize_t i = 0; i < n; ++i) out.push_back(nb::steal(PySequence_GetItem(h.ptr(), i)));
  return out;
}

std::vector<bool> mask(nb::handle h, const std::string& what) {
  std::vector<bool> out;
  for (const nb::object& item : items(h, what, "a sequence of True/False")) {
    out.push_back(flag(item, what + " entry"));
  }
  return out;
}

std::vector<std::string> names(nb::handle h, const std::string& what) {
  std::vector<std::string> out;
  for (const nb::object& item : items(h, what, "a sequence of names")) {
    out.push_back(name(item, what + " entry"));
  }
  return out;
}

VectorArray vectorView(nb::handle h, const std::string& what) {
  // The control loop's case first, in one cast: a 1-D C-contiguous float64 numpy array, viewed
  // as it is (no conversion). Anything else takes array()'s checks and conversions.
  VectorArray exact;
  if (nb::try_cast(h, exact, false)) return exact;
  return nb::cast<VectorArray>(array(h, what, 1));
}

Eigen::VectorXd vector(nb::handle h, const std::string& what) { return map(vectorView(h, what)); }

NewVector newVector(const Eigen::Ref<const Eigen::VectorXd>& x) {
  // numpy.empty, looked up once (a reference kept for the life of the process).
  static PyObject* const empty =
      nb::object(nb::module_::import_("numpy").attr("empty")).release().ptr();
  const nb::object n = nb::int_(x.size());
  PyObject* args[] = {n.ptr()};
  nb::object out = nb::steal(PyObject_Vectorcall(empty, args, 1, nullptr));
  if (!out.is_valid()) throw nb::python_error();
  NewVector view;
  if (!nb::try_cast(out, view, false)) throw std::runtime_error("numpy.empty: not a float64 array");
  std::copy(x.data(), x.data() + x.size(), view.data());
  return view;
}

Eigen::MatrixXd matrix(nb::handle h, const std::string& what) {
  return nb::cast<Eigen::MatrixXd>(array(h, what, 2));
}

void bind(nb::module_& m) {
  m.def(
      "as_real", [](Any value, const std::string& what) { return real(value.h, what); }, "value"_a,
      "what"_a,
      "value as a float: an int, a float or a numpy real scalar (bool, str, complex, None "
      "refused); what names it in the error.\n\n"
      "Raises:\n    InvalidInputError: a value of another type, or an int beyond the float "
      "range.");
  m.def(
      "as_integer",
      [](Any value, const std::string& what, OptionalReal minimum, OptionalReal maximum) {
        const long long out = integer(value.h, what);
        const auto lo = optionalReal(minimum, "minimum"), hi = optionalReal(maximum, "maximum");
        if (lo && out < *lo) {
          throw smoothstack::InvalidInput(what + " must be >= " + std::to_string(long(*lo)) +
                                          ", got " + std::to_string(out));
        }
        if (hi && out > *hi) {
          throw smoothstack::InvalidInput(what + " must be <= " + std::to_string(long(*hi)) +
                                          ", got " + std::to_string(out));
        }
        return out;
      },
      "value"_a, "what"_a, "minimum"_a = nb::none(), "maximum"_a = nb::none(),
      "value as an int of 64 bits: an integer, or a finite integral float (3.0), within "
      "[minimum, maximum] when given.\n\n"
      "Raises:\n    InvalidInputError: bool, str, NaN, Inf, a fractional part, |value| >= 2**63, "
      "or out of the range.");
  m.def(
      "as_flag", [](Any value, const std::string& what) { return flag(value.h, what); }, "value"_a,
      "what"_a,
      "value as a bool: True/False or a numpy bool only (1, 'yes'... refused).\n\n"
      "Raises:\n    InvalidInputError: anything else.");
  m.def(
      "as_name", [](Any value, const std::string& what) { return name(value.h, what); }, "value"_a,
      "what"_a,
      "value as a non-empty str (None, numbers and bytes refused, not stringified).\n\n"
      "Raises:\n    InvalidInputError: anything else.");
  m.def(
      "as_array",
      [](Any value, const std::string& what, std::optional<int> ndim) {
        return array(value.h, what, ndim.value_or(-1));
      },
      "value"_a, "what"_a, "ndim"_a = nb::none(),
      "value as a C-contiguous float64 array (value itself when it is one) of an integer or "
      "floating dtype, of ndim dimensions when given.\n\n"
      "Raises:\n    InvalidInputError: str/bytes, arrays of strings, bools, objects or complex "
      "numbers, another number of dimensions.");
}
}  // namespace arg
