// Exceptions thrown by smoothstack. Every error is thrown before any state changes.
#pragma once

#include <stdexcept>
#include <string>

namespace smoothstack {

/// Base class of every smoothstack error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Wrong shape, type or value (NaN, Inf, negative duration or damping...).
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// A task name that is not in the (requested) stack.
class UnknownTask : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

/// A task name that is already in the (requested) stack.
class DuplicateTask : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

/// A robot, joint or frame name (or id) that does not exist.
class UnknownName : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

/// A kinematic query on a robot before its first update(q).
class NotUpdated : public Error {
 public:
  using Error::Error;
};

/// A computation produced a non-finite value.
class NumericalError : public Error {
 public:
  using Error::Error;
};

}  // namespace smoothstack
