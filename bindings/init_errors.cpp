// C++ exceptions -> the Python hierarchy of smoothstack.exceptions (one hierarchy for both).
#include <exception>

#include "bindings.hpp"
#include "smoothstack/errors.hpp"

namespace {
// Leaked on purpose: these classes must outlive the interpreter's module teardown.
PyObject* g_invalid = nullptr;
PyObject* g_unknown = nullptr;
PyObject* g_duplicate = nullptr;
PyObject* g_numerical = nullptr;
PyObject* g_base = nullptr;
PyObject* g_unknown_name = nullptr;
PyObject* g_not_updated = nullptr;
}  // namespace

void init_errors(nb::module_& m) {
  nb::module_ exc = nb::module_::import_("smoothstack.exceptions");
  g_base = nb::object(exc.attr("SmoothstackError")).release().ptr();
  g_invalid = nb::object(exc.attr("InvalidInputError")).release().ptr();
  g_unknown = nb::object(exc.attr("UnknownTaskError")).release().ptr();
  g_duplicate = nb::object(exc.attr("DuplicateTaskError")).release().ptr();
  g_numerical = nb::object(exc.attr("NumericalError")).release().ptr();
  g_unknown_name = nb::object(exc.attr("UnknownNameError")).release().ptr();
  g_not_updated = nb::object(exc.attr("NotUpdatedError")).release().ptr();
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const smoothstack::UnknownTask& e) {
      PyErr_SetString(g_unknown, e.what());
    } catch (const smoothstack::UnknownName& e) {
      PyErr_SetString(g_unknown_name, e.what());
    } catch (const smoothstack::NotUpdated& e) {
      PyErr_SetString(g_not_updated, e.what());
    } catch (const smoothstack::DuplicateTask& e) {
      PyErr_SetString(g_duplicate, e.what());
    } catch (const smoothstack::InvalidInput& e) {
      PyErr_SetString(g_invalid, e.what());
    } catch (const smoothstack::NumericalError& e) {
      PyErr_SetString(g_numerical, e.what());
    } catch (const smoothstack::Error& e) {
      PyErr_SetString(g_base, e.what());
    }
  });
  m.attr("SmoothstackError") = nb::handle(g_base);
}
