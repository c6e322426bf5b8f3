// Python arguments read the way the whole package reads them: the one family of converters.
//
// nanobind's own casters fail with a TypeError that lists signatures, and take True for 1.0,
// "1" for an array of numbers and a 1-element list for a float. The project wants a clear
// InvalidInputError naming the argument, raised before anything changes. So a binding takes an
// `arg::Real`, `arg::Int`... (which keep the Python object as given; their stubs say float,
// int...) and converts it in its body with `arg::real(x, "dt")`, ... (C++ InvalidInput on a
// refused value). The same converters are bound as smoothstack._core.as_real, ... for the Python
// side (smoothstack._convert), so Python and the bindings refuse the same values.
//
// What is accepted:
// * a real: int, float, or a numpy integer/floating scalar (or a 0-d array of one); never bool,
//   str, bytes, complex, None or a sequence;
// * an integer: as a real, and integral (3.0 is 3); within 64 bits;
// * a flag: True/False or a numpy bool;
// * a name: a non-empty str;
// * an array: anything numpy reads as an array of an integer or floating dtype (no strings,
//   bools, objects or complex), returned as a C-contiguous float64 numpy array.
// Finiteness and ranges are the core's business (C++ users get the same checks), except where a
// converter says so.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <type_traits>

#include "smoothstack/errors.hpp"

namespace nb = nanobind;

namespace arg {

// A Python object as given; the tag says what the binding reads it as (and its stub type).
template <class Tag>
struct Object {
  nb::handle h;
};
struct RealTag {};
struct OptionalRealTag {};
struct IntTag {};
struct FlagTag {};
struct NameTag {};
struct ArrayTag {};
struct OptionalArrayTag {};
struct TaskTag {};
struct RobotTag {};
struct AnyTag {};
struct MaskTag {};
struct NamesTag {};
struct DynamicsTag {};
struct TargetTag {};
using Real = Object<RealTag>;
using OptionalReal = Object<OptionalRealTag>;  // None or a real
using Int = Object<IntTag>;
using Flag = Object<FlagTag>;
using Name = Object<NameTag>;
using Array = Object<ArrayTag>;
using OptionalArray = Object<OptionalArrayTag>;  // None or an array
using TaskObject = Object<TaskTag>;          // a smoothstack task (see the bindings' taskArgument)
using RobotObject = Object<RobotTag>;        // a smoothstack.Robot
using Any = Object<AnyTag>;                  // any value (what the as_* converters check)
using Mask = Object<MaskTag>;                // a sequence of flags (rows kept)
using Names = Object<NamesTag>;              // a sequence of names
using DynamicsObject = Object<DynamicsTag>;  // a smoothstack.InverseDynamics
using TargetObject = Object<TargetTag>;      // a smoothstack.FrameAccelerationTarget

double real(nb::handle h, const std::string& what);
std::optional<double> optionalReal(nb::handle h, const std::string& what);
long long integer(nb::handle h, const std::string& what);
// An integer >= minimum (a size, a level, a count).
long long atLeast(nb::handle h, const std::string& what, long long minimum);
bool flag(nb::handle h, const std::string& what);
std::string name(nb::handle h, const std::string& what);
// A float64 C-contiguous numpy array of ndim dimensions (-1: any); h itself when it is one.
nb::object array(nb::handle h, const std::string& what, int ndim = -1);
Eigen::VectorXd vector(nb::handle h, const std::string& what);
Eigen::MatrixXd matrix(nb::handle h, const std::string& what);
// A sequence (not a str) of flags / of names, each converted as flag() / name() would.
std::vector<bool> mask(nb::handle h, const std::string& what);
std::vector<std::string> names(nb::handle h, const std::string& what);
// A vector of exactly N entries.
template <int N>
Eigen::Matrix<double, N, 1> fixed(nb::handle h, const std::string& what);
// A read-only view of a 1-D float64 array: no copy when given one (the control loop's q).
using VectorArray = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
VectorArray vectorView(nb::handle h, const std::string& what);

inline double real(Real x, const std::string& what) { return real(x.h, what); }
inline std::optional<double> optionalReal(OptionalReal x, const std::string& what) {
  return optionalReal(x.h, what);
}
inline long long integer(Int x, const std::string& what) { return integer(x.h, what); }
inline bool flag(Flag x, const std::string& what) { return flag(x.h, what); }
inline std::string name(Name x, const std::string& what) { return name(x.h, what); }
inline Eigen::VectorXd vector(Array x, const std::string& what) { return vector(x.h, what); }
inline Eigen::MatrixXd matrix(Array x, const std::string& what) { return matrix(x.h, what); }

template <int N>
Eigen::Matrix<double, N, 1> fixed(nb::handle h, const std::string& what) {
  Eigen::VectorXd v = vector(h, what);
  if (v.size() != N) {
    throw smoothstack::InvalidInput(what + " must have " + std::to_string(N) + " entries, got " +
                                    std::to_string(v.size()));
  }
  return v;
}

// A new numpy float64 array (n,) holding x: numpy.empty, then a copy. About 0.3 us against
// 0.8 us for returning an Eigen vector, which nanobind exports through numpy.asarray and the
// buffer protocol (a control loop returns one or two vectors a cycle).
// Returned as it is: nanobind hands back the numpy object an ndarray was made from.
using NewVector = nb::ndarray<nb::numpy, double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
NewVector newVector(const Eigen::Ref<const Eigen::VectorXd>& x);

// The values of a 1-D view (no copy); its size is the core's check.
inline Eigen::Map<const Eigen::VectorXd> map(const VectorArray& a) {
  return {a.data(), static_cast<Eigen::Index>(a.shape(0))};
}

// A bound object held by shared_ptr (a task, a robot, a dynamics), or InvalidInput naming
// what was expected.
template <class T>
std::shared_ptr<T> shared(nb::handle h, const char* expected) {
  std::shared_ptr<T> out;
  if (!nb::try_cast<std::shared_ptr<T>>(h, out, false) || !out) {
    throw smoothstack::InvalidInput(std::string(expected) + ", got " +
                                    nb::type_name(h.type()).c_str());
  }
  return out;
}

// An instance of a bound class T, or InvalidInput naming what was expected.
template <class T>
T& instance(nb::handle h, const char* expected) {
  T* out = nullptr;
  if (!nb::try_cast<T*>(h, out, false) || out == nullptr) {
    throw smoothstack::InvalidInput(std::string(expected) + ", got " +
                                    nb::type_name(h.type()).c_str());
  }
  return *out;
}

// smoothstack._core.as_real, as_integer, as_flag, as_name, as_array (see smoothstack._convert).
void bind(nb::module_& m);
}  // namespace arg

namespace nanobind::detail {
// The stub names. Every strict argument accepts None at nanobind's dispatch (so that None is
// refused with InvalidInputError, not TypeError), which makes nanobind write "| None" after
// each; bindings/stubs.py takes that back for the "strict." names (see there).
template <class Tag>
constexpr auto argStubName() {
  if constexpr (std::is_same_v<Tag, ::arg::RealTag>) return const_name("strict.float");
  if constexpr (std::is_same_v<Tag, ::arg::OptionalRealTag>) {
    return const_name("strict.float | None");
  }
  if constexpr (std::is_same_v<Tag, ::arg::IntTag>) return const_name("strict.int");
  if constexpr (std::is_same_v<Tag, ::arg::FlagTag>) return const_name("strict.bool");
  if constexpr (std::is_same_v<Tag, ::arg::NameTag>) return const_name("strict.str");
  if constexpr (std::is_same_v<Tag, ::arg::ArrayTag>) return const_name("strict.ArrayLike");
  if constexpr (std::is_same_v<Tag, ::arg::OptionalArrayTag>) {
    return const_name("strict.ArrayLike | None");
  }
  if constexpr (std::is_same_v<Tag, ::arg::TaskTag>) return const_name("strict.Task");
  if constexpr (std::is_same_v<Tag, ::arg::RobotTag>) return const_name("strict.Robot");
  if constexpr (std::is_same_v<Tag, ::arg::AnyTag>) return const_name("strict.object");
  if constexpr (std::is_same_v<Tag, ::arg::MaskTag>) return const_name("strict.Mask");
  if constexpr (std::is_same_v<Tag, ::arg::NamesTag>) return const_name("strict.Names");
  if constexpr (std::is_same_v<Tag, ::arg::DynamicsTag>) {
    return const_name("strict.InverseDynamics");
  }
  if constexpr (std::is_same_v<Tag, ::arg::TargetTag>) {
    return const_name("strict.FrameAccelerationTarget");
  }
}

template <class Tag>
struct has_arg_defaults<::arg::Object<Tag>> : std::true_type {};

// Takes any object: the binding's body converts it, and refuses it with InvalidInputError.
template <class Tag>
struct type_caster<::arg::Object<Tag>> {
  NB_TYPE_CASTER(::arg::Object<Tag>, argStubName<Tag>())
  bool from_python(handle src, uint8_t, cleanup_list*) noexcept {
    value.h = src;
    return true;
  }
  static handle from_cpp(const ::arg::Object<Tag>& v, rv_policy, cleanup_list*) noexcept {
    return v.h.inc_ref();
  }
};
}  // namespace nanobind::detail
