// The stack's enums as written in logs, files and Python (e.g. "swap_started"). Switches
// without a default, so that -Wswitch names a value added to an enum and not here.
#include <string>

#include "smoothstack/errors.hpp"
#include "smoothstack/stack.hpp"

namespace smoothstack {

Mode modeFromString(const std::string& name) {
  if (name == "smooth") return Mode::Smooth;
  if (name == "classic") return Mode::Classic;
  throw InvalidInput("unknown mode '" + name + "' (expected smooth or classic)");
}

Strategy strategyFromString(const std::string& name) {
  if (name == "sequential") return Strategy::Sequential;
  if (name == "direct") return Strategy::Direct;
  throw InvalidInput("unknown strategy '" + name + "' (expected sequential or direct)");
}

Method methodFromString(const std::string& name) {
  if (name == "blend") return Method::Blend;
  if (name == "activation") return Method::Activation;
  throw InvalidInput("unknown method '" + name + "' (expected blend or activation)");
}

const char* toString(Mode m) noexcept {
  switch (m) {
    case Mode::Smooth:
      return "smooth";
    case Mode::Classic:
      return "classic";
  }
  return "?";
}

const char* toString(Strategy s) noexcept {
  switch (s) {
    case Strategy::Sequential:
      return "sequential";
    case Strategy::Direct:
      return "direct";
  }
  return "?";
}

const char* toString(Method m) noexcept {
  switch (m) {
    case Method::Blend:
      return "blend";
    case Method::Activation:
      return "activation";
  }
  return "?";
}

const char* toString(EntryState s) noexcept {
  switch (s) {
    case EntryState::Active:
      return "active";
    case EntryState::Activating:
      return "activating";
    case EntryState::Deactivating:
      return "deactivating";
    case EntryState::Swapping:
      return "swapping";
    case EntryState::Direct:
      return "direct";
  }
  return "?";
}

const char* toString(TransitionKind k) noexcept {
  switch (k) {
    case TransitionKind::Activation:
      return "activation";
    case TransitionKind::Deactivation:
      return "deactivation";
    case TransitionKind::Swap:
      return "swap";
    case TransitionKind::Direct:
      return "direct";
  }
  return "?";
}

const char* toString(Operation op) noexcept {
  switch (op) {
    case Operation::Push:
      return "push";
    case Operation::Insert:
      return "insert";
    case Operation::Remove:
      return "remove";
    case Operation::Swap:
      return "swap";
    case Operation::Move:
      return "move";
    case Operation::Clear:
      return "clear";
    case Operation::Replace:
      return "replace";
  }
  return "?";
}

const char* toString(EventKind k) noexcept {
  switch (k) {
    case EventKind::Requested:
      return "requested";
    case EventKind::ActivationStarted:
      return "activation_started";
    case EventKind::ActivationFinished:
      return "activation_finished";
    case EventKind::DeactivationStarted:
      return "deactivation_started";
    case EventKind::DeactivationFinished:
      return "deactivation_finished";
    case EventKind::SwapStarted:
      return "swap_started";
    case EventKind::SwapFinished:
      return "swap_finished";
    case EventKind::SwapSkipped:
      return "swap_skipped";
    case EventKind::DirectStarted:
      return "direct_started";
    case EventKind::DirectFinished:
      return "direct_finished";
    case EventKind::Cancelled:
      return "cancelled";
    case EventKind::Reversed:
      return "reversed";
    case EventKind::Dropped:
      return "dropped";
  }
  return "?";
}

}  // namespace smoothstack
