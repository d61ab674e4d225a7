#pragma once
// Shared by the binding's translation units: the task handle, array conversion at the boundary,
// and error wrapping. Conventions (README "Use from Python"):
//  * inputs are 1-D array-likes of float64, or of a dtype NumPy casts to float64 safely (bool,
//    integers, float16/32); another dtype is a TypeError, a wrong size or shape a ValueError that
//    names what was expected and what came;
//  * outputs are new NumPy arrays (copies): nothing returned aliases the library's memory.

#include <memory>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>

#include "itasc/error.hpp"
#include "itasc/io/task_file.hpp"

namespace itasc::python {

namespace py = pybind11;

/// itasc.Task: a loaded task file (the task and its simulation section), shared, never changed.
struct PyTask {
  std::shared_ptr<const TaskFile> file;
  /// The task, sharing ownership with the file.
  std::shared_ptr<const Task> task() const { return {file, &file->task}; }
};

/// Copies the 1-D array-like `obj` of `expected` numbers into `out` (already of that size; no
/// allocation for a float64 array). Throws py::type_error for a dtype NumPy cannot cast safely
/// to float64, py::value_error for another shape or size ("q: expected 6 values (one per
/// joint), got 7"). `per` says what one value is ("joint", "measurement").
void readVector(py::handle obj, const char* what, const char* per, Eigen::VectorXd& out);
/// The same checks, without a copy where the array allows it: a view of the array's own memory
/// when it is a contiguous float64 NumPy array (`keep` then holds it for as long as the view is
/// used), else readVector's copy into `buffer` and a view of that.
Eigen::Map<const Eigen::VectorXd> viewVector(py::handle obj, const char* what, const char* per, Eigen::VectorXd& buffer,
                                             py::object& keep);
/// Throws py::value_error naming the first non-finite entry of v.
void requireFinite(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what);

/// New NumPy arrays holding copies.
py::array_t<double> toArray(const Eigen::Ref<const Eigen::VectorXd>& v);
py::array_t<double> toMatrix(const Eigen::Ref<const Eigen::MatrixXd>& m);

/// Runs f(); a ConfigError gets the task file's path in front, as the command line's
/// "itasc check/run" report errors found while the controller and simulator are built.
template <class F>
auto withTaskPath(const TaskFile& tf, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const ConfigError& e) {
    throw ConfigError(tf.path + ": " + e.what());
  }
}

void bindTask(py::module_& m);
void bindRobot(py::module_& m);
void bindController(py::module_& m);
void bindSimulator(py::module_& m);

}  // namespace itasc::python
