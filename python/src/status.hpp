#pragma once
// itasc.CycleStatus: a copy of one cycle's C++ CycleStatus, turned into a dict on first access
// (statusDict, the one function to extend when CycleStatus gains fields).

#include <memory>
#include <vector>

#include "common.hpp"
#include "itasc/runtime/controller.hpp"

namespace itasc::python {

py::dict statusDict(const CycleStatus& s, const Task& task, const std::vector<int>& estimated);

struct PyStatus {
  CycleStatus status;
  std::shared_ptr<const Task> task;
  std::shared_ptr<const std::vector<int>> estimated;
  mutable py::object cache;
  py::object dict() const;
};

/// itasc.Estimate of a controller's estimator now (copies).
py::object estimateObject(const Controller& c);

}  // namespace itasc::python
