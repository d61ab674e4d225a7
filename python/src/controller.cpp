// itasc.Controller, itasc.CycleStatus, itasc.Estimate.

#include <chrono>
#include <cmath>
#include <cstring>

#include "common.hpp"
#include "itasc/runtime/controller.hpp"
#include "status.hpp"

namespace itasc::python {

// The one place a CycleStatus becomes Python: a dict of its fields (extend it with the struct).
py::dict statusDict(const CycleStatus& s, const Task& task, const std::vector<int>& estimated) {
  py::dict solver;
  solver["status"] = toString(s.solver.status);
  solver["damped"] = s.solver.damped;
  solver["level_not_achieved"] = s.solver.level_not_achieved;
  solver["scaled"] = s.solver.scaled;
  solver["scale"] = s.solver.scale;
  solver["scaled_level"] = s.solver.scaled_level;
  solver["saturated"] = s.solver.saturated;
  solver["clipped"] = s.solver.clipped;
  solver["sigma_min"] = s.solver.sigma_min;
  solver["sigma_min_bounded"] = s.solver.sigma_min_bounded;
  solver["worst_level"] = s.solver.worst_level;

  py::dict est;
  est["used"] = s.estimator.used;
  est["skipped"] = s.estimator.skipped;
  est["gated"] = s.estimator.gated;
  est["update_rejected"] = s.estimator.update_rejected;
  est["loop_failed"] = s.estimator.loop_failed;
  est["startup_batch"] = s.estimator.startup_batch;
  est["lockout_recoveries"] = s.estimator.lockout_recoveries;
  est["spread_reductions"] = s.estimator.spread_reductions;
  est["sigma_points_failed"] = s.estimator.sigma_points_failed;
  py::list unobservable;
  for (std::size_t k = 0; k < estimated.size() && k < 64; ++k)
    if (s.estimator.unobservable & (std::uint64_t{1} << k))
      unobservable.append(task.uncertainty[static_cast<std::size_t>(estimated[k])].name);
  est["unobservable"] = unobservable;
  est["nis"] = s.estimator.nis;

  py::dict d;
  d["health"] = toString(s.health);
  d["health_code"] = static_cast<int>(s.health);
  d["solver"] = solver;
  d["worst_loop"] = toString(s.worst_loop);
  d["worst_loop_feature"] = s.worst_loop_feature >= 0 && s.worst_loop_feature < task.numFeatures()
                                ? py::object(py::str(task.features[static_cast<std::size_t>(s.worst_loop_feature)].name))
                                : py::object(py::none());
  d["invalid_input"] = s.invalid_input;
  d["behind_sensor"] = s.behind_sensor;
  d["watchdog"] = s.watchdog;
  d["joint_limited"] = s.joint_limited;
  d["bad_references"] = s.bad_references;
  d["estimator"] = est;
  return d;
}

py::object PyStatus::dict() const {
  if (!cache) cache = statusDict(status, *task, *estimated);
  return cache;
}

namespace {

const char* kStatusDoc =
    "What one control cycle reported (C++ itasc::CycleStatus). Read its fields as attributes or keys: health "
    "('ok', 'degraded', 'failed'), health_code (0, 1, 2), solver (dict: status, damped, scaled, scale, saturated, "
    "clipped, sigma_min, ...), worst_loop, worst_loop_feature (a feature name or None), invalid_input, "
    "behind_sensor, watchdog, joint_limited, bad_references (constraints whose trajectory callback gave no "
    "reference), estimator (dict: used, skipped, gated, update_rejected, unobservable "
    "(names), nis, ...). as_dict() gives them all. The fields are built from a copy on first access.";

// Estimate: copies of the estimator's state when it was read.
struct PyEstimate {
  py::list names;
  py::array_t<double> mean, covariance;
};

PyEstimate estimateOf(const Controller& c) {
  PyEstimate e;
  for (int i : c.estimatedIndices()) e.names.append(c.task().uncertainty[static_cast<std::size_t>(i)].name);
  if (const Estimator* est = c.estimator()) {
    e.mean = toArray(est->mean());
    e.covariance = toMatrix(est->covariance());
  } else {
    e.mean = toArray(Eigen::VectorXd(0));
    e.covariance = toMatrix(Eigen::MatrixXd(0, 0));
  }
  return e;
}

class PyController {
 public:
  explicit PyController(const PyTask& t)
      : task_(t),
        estimated_(std::make_shared<const std::vector<int>>(t.file->task.estimatedIndices())),
        ctl_(withTaskPath(*t.file, [&] { return std::make_unique<Controller>(t.task()); })),
        q_(ctl_->task().numJoints()),
        z_(static_cast<Eigen::Index>(ctl_->task().measurements.size())),
        qdot_(Eigen::VectorXd::Zero(ctl_->task().numJoints())) {}

  py::tuple step(double t, const py::handle& q_obj, const py::handle& z_obj) {
    if (!std::isfinite(t)) throw py::value_error("t: expected a finite time in s, got " + std::to_string(t));
    py::object keep_q, keep_z;  // contiguous float64 arrays are read in place (viewVector)
    const Eigen::Map<const Eigen::VectorXd> q = viewVector(q_obj, "q", "joint", q_, keep_q);
    requireFinite(q, "q");
    PyStatus s;
    if (z_obj.is_none()) {
      z_.setConstant(std::numeric_limits<double>::quiet_NaN());
      s.status = ctl_->step(t, q, z_, qdot_);
    } else {
      s.status = ctl_->step(t, q, viewVector(z_obj, "z", "measurement", z_, keep_z), qdot_);
    }
    raisePendingCallbackError();
    s.task = task_.task();
    s.estimated = estimated_;
    return py::make_tuple(toArray(qdot_), py::cast(std::move(s)));
  }

  /// Controller::setTrajectory with a Python callable f(t) -> (yd, yd_dot), or None to go back
  /// to the task file's trajectory.
  void setTrajectory(const std::string& name, const py::object& f) {
    const int i = ctl_->constraintIndex(name);
    call(i >= 0, "set_trajectory", name, 0.0, "");
    if (!f.is_none() && !PyCallable_Check(f.ptr()))
      throw py::type_error("set_trajectory('" + name + "', f): f must be callable as f(t) -> (yd, yd_dot), or None");
    if (ctl_->task().constraints[static_cast<std::size_t>(i)].inequality)
      throw py::value_error("set_trajectory('" + name + "', f): refused: '" + name +
                            "' is an inequality (bounds), it has no trajectory");
    auto& slot = trajectories_[static_cast<std::size_t>(i)];
    if (f.is_none()) {
      ctl_->setTrajectory(i, TrajectoryCallback{});
      slot.reset();
      return;
    }
    auto cb = std::make_unique<PyTrajectory>(PyTrajectory{f, name, this});
    ctl_->setTrajectory(i, TrajectoryCallback(&PyTrajectory::call, cb.get()));
    slot = std::move(cb);
  }

  void call(bool ok, const char* what, const std::string& name, double value, const char* rule) {
    if (ctl_->constraintIndex(name) < 0) {
      std::string known;
      for (const auto& c : ctl_->task().constraints) known += (known.empty() ? "" : ", ") + c.name;
      throw py::value_error(std::string(what) + ": no constraint '" + name + "' (the task's constraints: " + known + ")");
    }
    if (!ok)
      throw py::value_error(std::string(what) + "('" + name + "', " + std::to_string(value) + "): refused: " + rule);
  }

  Controller& c() { return *ctl_; }
  const PyTask& task() const { return task_; }

  py::tuple linearization() const {
    const Task& t = ctl_->task();
    const Eigen::Index F = t.numFeatures(), n = t.numJoints(), nu = t.numUncertain();
    Eigen::MatrixXd Jq(6 * F, n), Jf = Eigen::MatrixXd::Zero(6 * F, 6 * F), Ju(6 * F, nu);
    for (int f = 0; f < F; ++f) {
      const LoopData& d = ctl_->loop(f);
      Jq.middleRows(6 * f, 6) = d.Jq;
      Jf.block(6 * f, 6 * f, 6, 6) = -d.J_vkc;
      Ju.middleRows(6 * f, 6) = d.Ju;
    }
    return py::make_tuple(toMatrix(ctl_->A()), toArray(ctl_->b()), toMatrix(Jq), toMatrix(Jf), toMatrix(Ju));
  }

 private:
  // A Python trajectory callback, called by the C++ rows inside step() with the GIL held. An
  // exception in it (or a result that is not two numbers) ends that callback's reference for
  // the cycle (the C++ side keeps the last good target) and is raised when step() returns.
  struct PyTrajectory {
    py::object f;
    std::string name;
    PyController* owner;
    static bool call(void* context, double t, double& yd, double& yd_dot) {
      auto* p = static_cast<PyTrajectory*>(context);
      if (p->owner->pending_ || !p->owner->pending_text_.empty()) return false;  // one error per step
      try {
        const py::object r = p->f(t);
        if (r.is_none()) return false;  // no reference now
        if (!py::isinstance<py::sequence>(r) || py::len(r) != 2) throw py::type_error("");
        const py::sequence seq = py::reinterpret_borrow<py::sequence>(r);
        yd = seq[0].cast<double>();
        yd_dot = seq[1].cast<double>();
        return true;
      } catch (py::error_already_set& e) {
        p->owner->pending_ = std::make_unique<py::error_already_set>(std::move(e));
      } catch (const std::exception&) {
        p->owner->pending_text_ = "trajectory callback of '" + p->name +
                                  "': expected f(t) to return (yd, yd_dot), two numbers, or None for no reference";
      }
      return false;
    }
  };
  void raisePendingCallbackError() {
    if (pending_) {
      const std::unique_ptr<py::error_already_set> e = std::move(pending_);
      throw *e;
    }
    if (!pending_text_.empty()) {
      std::string text;
      text.swap(pending_text_);
      throw py::type_error(text);
    }
  }

  PyTask task_;
  std::shared_ptr<const std::vector<int>> estimated_;
  std::unique_ptr<Controller> ctl_;
  Eigen::VectorXd q_, z_, qdot_;
  std::vector<std::unique_ptr<PyTrajectory>> trajectories_ = std::vector<std::unique_ptr<PyTrajectory>>(
      static_cast<std::size_t>(ctl_->task().numConstraints()));
  std::unique_ptr<py::error_already_set> pending_;
  std::string pending_text_;
};

}  // namespace

void bindEstimate(py::module_& m) {
  py::class_<PyEstimate>(m, "Estimate",
                         "The estimator's state when it was read (copies): names of the estimated uncertainty "
                         "coordinates, mean (m or rad each), covariance (their products).")
      .def_readonly("names", &PyEstimate::names)
      .def_readonly("mean", &PyEstimate::mean)
      .def_readonly("covariance", &PyEstimate::covariance)
      .def_property_readonly("sigma", [](const PyEstimate& e) {
        py::array_t<double> s(static_cast<py::ssize_t>(e.mean.size()));
        auto c = e.covariance.unchecked<2>();
        auto w = s.mutable_unchecked<1>();
        for (py::ssize_t i = 0; i < s.size(); ++i) w(i) = std::sqrt(c(i, i));
        return s;
      }, "Standard deviations, sqrt(diag(covariance)).")
      .def("__repr__", [](const PyEstimate& e) {
        return "<itasc.Estimate " + py::repr(e.names).cast<std::string>() + " = " + py::repr(e.mean).cast<std::string>() + ">";
      });
}

py::object estimateObject(const Controller& c) { return py::cast(estimateOf(c)); }

// For bench/python_bench.py: the C++ reference of Controller.step from Python. A fresh
// controller of the task steps through the inputs (t: cycles, q: cycles x n, z: cycles x m,
// float64, C-contiguous) in C++, each step timed (steady_clock); returns the times in ns.
py::array_t<double> replaySteps(const PyTask& task, py::array_t<double, py::array::c_style> t,
                                py::array_t<double, py::array::c_style> q, py::array_t<double, py::array::c_style> z) {
  Controller c(task.task());
  const Eigen::Index n = c.task().numJoints(), m = static_cast<Eigen::Index>(c.task().measurements.size());
  if (q.ndim() != 2 || z.ndim() != 2 || q.shape(0) != t.size() || z.shape(0) != t.size() || q.shape(1) != n || z.shape(1) != m)
    throw py::value_error("_replay_steps: expected t (cycles), q (cycles x " + std::to_string(n) + "), z (cycles x " +
                          std::to_string(m) + ")");
  Eigen::VectorXd qk(n), zk(m), qdot(n);
  py::array_t<double> out(t.size());
  double* o = out.mutable_data();
  const double* tp = t.data();
  const double* qp = q.data();
  const double* zp = z.data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t k = 0; k < t.size(); ++k) {
      std::memcpy(qk.data(), qp + k * n, static_cast<std::size_t>(n) * sizeof(double));
      std::memcpy(zk.data(), zp + k * m, static_cast<std::size_t>(m) * sizeof(double));
      const auto t0 = std::chrono::steady_clock::now();
      (void)c.step(tp[k], qk, zk, qdot);  // side effects on c: not optimised away
      const auto t1 = std::chrono::steady_clock::now();
      o[k] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
  }
  return out;
}

void bindController(py::module_& m) {
  m.def("_replay_steps", &replaySteps, py::arg("task"), py::arg("t"), py::arg("q"), py::arg("z"),
        "Benchmark helper (bench/python_bench.py): per-step times in ns of the C++ Controller::step on the inputs.");
  py::class_<PyStatus>(m, "CycleStatus", kStatusDoc)
      .def("as_dict", [](const PyStatus& s) { return s.dict().attr("copy")(); }, "Every field, as a new dict.")
      .def("__getattr__", [](const PyStatus& s, const std::string& name) -> py::object {
        if (name == "health" && !s.cache) return py::str(toString(s.status.health));  // read every cycle: no dict
        py::dict d = s.dict();
        if (!d.contains(name)) throw py::attribute_error("CycleStatus has no field '" + name + "'");
        return d[py::str(name)];
      })
      .def("__getitem__", [](const PyStatus& s, const std::string& name) -> py::object {
        py::dict d = s.dict();
        if (!d.contains(name)) throw py::key_error(name);
        return d[py::str(name)];
      })
      .def("keys", [](const PyStatus& s) { return s.dict().attr("keys")(); })
      .def("__repr__", [](const PyStatus& s) { return "<itasc.CycleStatus " + py::repr(s.dict()).cast<std::string>() + ">"; });

  bindEstimate(m);

  py::class_<PyController>(
      m, "Controller",
      "The control and estimation cycle of a task (C++ itasc::Controller): configure once, step from your own loop. "
      "Units: time s, joints rad or m, joint velocities rad/s or m/s, readings as the task's measurements (laser "
      "distances, m); frames: the world frame w is the robot's base link. One Controller per thread: its methods "
      "hold the GIL and are not meant to be called from two threads at once.")
      .def(py::init<const PyTask&>(), py::arg("task"),
           "Builds every workspace and the estimator, and closes every loop at the task's q0. Raises ConfigError "
           "('<file>: ...', as `itasc check`).")
      .def("step", &PyController::step, py::arg("t"), py::arg("q"), py::arg("z") = py::none(),
           "One cycle at time t (s) with measured joint positions q (1-D, one value per joint, rad or m, finite) and "
           "readings z (1-D, one per task measurement; NaN or Inf: no reading; None: no readings this cycle). "
           "Returns (qdot, status): the joint velocity command (a new array, rad/s or m/s) and a CycleStatus. "
           "q and z are read in place when they are contiguous float64 NumPy arrays (the C++ step takes "
           "Eigen::Ref), else copied into buffers allocated once; nothing keeps them after the call. A wrong size or "
           "shape raises ValueError naming what was expected and what came, a non-finite q ValueError (the "
           "controller is not stepped: hold the robot), a dtype NumPy cannot cast safely to float64 TypeError.")
      .def_property_readonly("estimate", [](const PyController& c) { return estimateOf(const_cast<PyController&>(c).c()); },
                             "The estimator's state now (an Estimate of copies; empty when nothing is estimated).")
      .def_property_readonly("task", &PyController::task)
      .def_property_readonly("chiu", [](PyController& c) { return toArray(c.c().chiu()); },
                             "The model's chi_u now (estimates for estimated coordinates, values for known ones; m or rad), "
                             "a copy.")
      .def_property_readonly("y", [](PyController& c) { return toArray(c.c().y()); },
                             "Constraint outputs y of the last cycle (each in its unit), a copy.")
      .def_property_readonly("yd", [](PyController& c) { return toArray(c.c().yd()); },
                             "Their references y_d of the last cycle, a copy.")
      .def("chif", [](PyController& c, int feature) {
        if (feature < 0 || feature >= c.c().task().numFeatures())
          throw py::index_error("feature " + std::to_string(feature) + ": the task has " +
                                std::to_string(c.c().task().numFeatures()) + " features");
        return toArray(Eigen::VectorXd(c.c().chif(feature)));
      }, py::arg("feature"), "Feature coordinates chi_f of feature `feature` (index), a copy (6 values, m or rad).")
      .def("linearization", &PyController::linearization,
           "The last cycle's matrices, as copies, for diagnostics: (A, b, Jq, Jf, Ju). A (m x n) and b (m) are the "
           "constraint rows A qdot = b (eq. 21-23, each row in its constraint's unit per s). Jq (6F x n), Jf (6F x 6F, "
           "block diagonal) and Ju (6F x n_u) are the loop closure equations of the F features stacked, "
           "Jq qdot + Jf chifdot + Ju chiudot = 0 (eq. 16; twists [v; w] in w about the origin of o2; Jf = -J_vkc), "
           "as the last cycle's closure left them.")
      .def("set_target",
           [](PyController& c, const std::string& name, double value) {
             c.call(c.c().holdTarget(name, value), "set_target", name, value, "the value must be finite");
           },
           py::arg("constraint"), py::arg("value"),
           "Holds constraint `constraint`'s target at `value` (its unit; ydot_d = 0) until release_target (C++ "
           "Controller::holdTarget). Between cycles. Raises ValueError for an unknown name or a bad value.")
      .def("release_target",
           [](PyController& c, const std::string& name) {
             c.call(c.c().releaseTarget(name), "release_target", name, 0.0, "not held");
           },
           py::arg("constraint"), "The constraint follows its trajectory again.")
      .def("set_trajectory", &PyController::setTrajectory, py::arg("constraint"), py::arg("f"),
           "Constraint `constraint` follows f(t) -> (yd, yd_dot) instead of the task file's trajectory (C++ "
           "Controller::setTrajectory): t in s, yd in the constraint's unit (m or rad), yd_dot in that unit per s. "
           "f is called once per cycle, inside step(), with the GIL held: it runs as Python and is outside the "
           "C++ cycle's no-allocation and real-time guarantees. f returning None, or a non-finite value, means no "
           "reference now: the constraint keeps its last good target (yd_dot = 0) and the status reports "
           "bad_references. An exception in f is raised by step() after the cycle, which used the last good "
           "target; its command is not returned (hold the robot). f = None goes back to the file's trajectory. "
           "A held target (set_target) takes precedence. Raises ValueError for an unknown name or an inequality "
           "constraint, TypeError for an f that is not callable.")
      .def("set_gain",
           [](PyController& c, const std::string& name, double gain) {
             c.call(c.c().setGain(name, gain), "set_gain", name, gain, "the gain K_p must be finite and >= 0 (1/s)");
           },
           py::arg("constraint"), py::arg("gain"), "Sets the constraint's feedback gain K_p (1/s).")
      .def("set_weight",
           [](PyController& c, const std::string& name, double weight) {
             c.call(c.c().setWeight(name, weight), "set_weight", name, weight, "the weight must be finite and > 0");
           },
           py::arg("constraint"), py::arg("weight"), "Sets the constraint's weight W_y within its priority level (> 0).");
}

}  // namespace itasc::python
