// The Python module itasc._core (imported by the package itasc, python/itasc/__init__.py):
// conversions, errors, tasks and robots. Controller: controller.cpp; Simulator, batch:
// simulator.cpp.

#include <cmath>
#include <cstdint>
#include <cstring>

#include "common.hpp"
#include "itasc/kinematics/robot.hpp"
#include "itasc/kinematics/urdf_loader.hpp"

namespace itasc::python {

namespace {
std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}
}  // namespace

void readVector(py::handle obj, const char* what, const char* per, Eigen::VectorXd& out) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    a = py::module_::import("numpy").attr("asarray")(obj);
  }
  const py::dtype dt = a.dtype();
  const bool is_double = dt.kind() == 'f' && dt.itemsize() == 8 && dt.attr("isnative").cast<bool>();  // not '>f8'
  if (!is_double) {
    const py::module_ np = py::module_::import("numpy");
    if (!np.attr("can_cast")(dt, np.attr("float64"), "safe").cast<bool>())
      throw py::type_error(std::string(what) + ": dtype " + py::str(static_cast<py::handle>(dt)).cast<std::string>() +
                           " cannot be cast safely to float64");
  }
  const Eigen::Index n = out.size();
  if (a.ndim() != 1)
    throw py::value_error(std::string(what) + ": expected a 1-D array of " + std::to_string(n) + " values (one per " + per +
                          "), got an array of shape " + shapeText(a));
  if (a.shape(0) != n)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(n) + " values (one per " + per + "), got " +
                          std::to_string(a.shape(0)));
  if (!is_double) a = py::array_t<double, py::array::forcecast>::ensure(a);
  const char* p = static_cast<const char*>(a.data());
  const py::ssize_t stride = a.strides(0);
  for (Eigen::Index i = 0; i < n; ++i) std::memcpy(&out[i], p + i * stride, sizeof(double));
}

Eigen::Map<const Eigen::VectorXd> viewVector(py::handle obj, const char* what, const char* per, Eigen::VectorXd& buffer,
                                             py::object& keep) {
  const Eigen::Index n = buffer.size();
  if (py::isinstance<py::array>(obj)) {
    const py::array a = py::reinterpret_borrow<py::array>(obj);
    const py::dtype dt = a.dtype();
    if (dt.kind() == 'f' && dt.itemsize() == 8 && a.ndim() == 1 && a.shape(0) == n &&
        (n <= 1 || a.strides(0) == static_cast<py::ssize_t>(sizeof(double))) &&
        (reinterpret_cast<std::uintptr_t>(a.data()) % alignof(double)) == 0 && dt.attr("isnative").cast<bool>()) {
      keep = a;
      return Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(a.data()), n);
    }
  }
  readVector(obj, what, per, buffer);  // its checks and messages, and a copy
  return Eigen::Map<const Eigen::VectorXd>(buffer.data(), n);
}

void requireFinite(const Eigen::Ref<const Eigen::VectorXd>& v, const char* what) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw py::value_error(std::string(what) + "[" + std::to_string(i) + "] is not finite (" + std::to_string(v[i]) + ")");
}

py::array_t<double> toArray(const Eigen::Ref<const Eigen::VectorXd>& v) {
  py::array_t<double> a(v.size());
  if (v.size() > 0) std::memcpy(a.mutable_data(), v.data(), static_cast<std::size_t>(v.size()) * sizeof(double));
  return a;
}

py::array_t<double> toMatrix(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  auto w = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) w(i, j) = m(i, j);
  return a;
}

// --- tasks -----------------------------------------------------------------------------------

namespace {
py::list names(const auto& items) {
  py::list l;
  for (const auto& x : items) l.append(x.name);
  return l;
}
}  // namespace

void bindTask(py::module_& m) {
  py::class_<PyTask>(m, "Task",
                     "A loaded task file: the task (robot, geometry, features, constraints, measurements, estimator) and "
                     "its simulation section. Immutable; shared by the Controllers and Simulators built from it.")
      .def_property_readonly("path", [](const PyTask& t) { return t.file->path; }, "The task file (or the source name).")
      .def_property_readonly("name", [](const PyTask& t) { return t.file->task.name; })
      .def_property_readonly("joint_names", [](const PyTask& t) {
        py::list l;
        for (const auto& j : t.file->task.robot.joints()) l.append(j.name);
        return l;
      }, "Joint coordinates q, base to tip (rad for revolute, m for prismatic joints).")
      .def_property_readonly("constraint_names", [](const PyTask& t) { return names(t.file->task.constraints); })
      .def_property_readonly("measurement_names", [](const PyTask& t) { return names(t.file->task.measurements); },
                             "Scalar readings z, in the order Controller.step expects them (laser distances, m).")
      .def_property_readonly("uncertainty_names", [](const PyTask& t) { return names(t.file->task.uncertainty); },
                             "Uncertainty coordinates chi_u (m or rad), estimated and known.")
      .def_property_readonly("estimated_names", [](const PyTask& t) {
        py::list l;
        for (int i : t.file->task.estimatedIndices()) l.append(t.file->task.uncertainty[static_cast<std::size_t>(i)].name);
        return l;
      }, "The estimated uncertainty coordinates: the estimator's states, in order.")
      .def_property_readonly("q0", [](const PyTask& t) { return toArray(t.file->task.q0); },
                             "Initial joint positions (rad or m), a copy.")
      .def_property_readonly("dt", [](const PyTask& t) { return t.file->simulation.dt; }, "Control period (s).")
      .def_property_readonly("duration", [](const PyTask& t) { return t.file->simulation.duration; }, "Simulated time (s).")
      .def_property_readonly("seed", [](const PyTask& t) { return t.file->simulation.seed; }, "simulation.seed.")
      .def("__repr__", [](const PyTask& t) { return "<itasc.Task '" + t.file->task.name + "' from " + t.file->path + ">"; });

  m.def(
      "load_task",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return PyTask{std::make_shared<const TaskFile>(loadTaskFile(path))};
      },
      py::arg("path"),
      "Loads and validates a task file (YAML, docs/task-file.md). Paths in it are relative to the file.\n"
      "Raises ConfigError (a ValueError) with the command line's message, '<file>:<line>: <key>: <what>'.");
  m.def(
      "task_from_yaml",
      [](const std::string& text, const std::string& base_dir, const std::string& source) {
        py::gil_scoped_release release;
        return PyTask{std::make_shared<const TaskFile>(parseTaskFile(text, source, base_dir))};
      },
      py::arg("text"), py::arg("base_dir") = ".", py::arg("source") = "<string>",
      "A task from YAML text (generated studies): relative paths (robot.urdf) resolve against base_dir, and "
      "`source` names the text in messages. Raises ConfigError.");
}

// --- robots ----------------------------------------------------------------------------------

namespace {
struct PyRobot {
  Robot robot;
  RobotData data;
  Eigen::VectorXd q;
  Matrix6X J;
  explicit PyRobot(Robot r) : robot(std::move(r)), data(robot), q(robot.numJoints()), J(6, robot.numJoints()) {}
  int link(const py::object& name) const { return name.is_none() ? robot.tipIndex() : robot.linkIndex(name.cast<std::string>()); }
  void fk(const py::handle& qin) {
    readVector(qin, "q", "joint", q);
    requireFinite(q, "q");
    forwardKinematics(robot, q, data);
  }
};
}  // namespace

void bindRobot(py::module_& m) {
  py::class_<PyRobot>(m, "Robot",
                      "A serial robot model from URDF: the chain of joints from a base link to a tip link. The world "
                      "frame w is the base link. Joint values in rad (revolute) or m (prismatic).")
      .def_static(
          "from_urdf",
          [](const std::string& path, const std::string& base, const std::string& tip) {
            return PyRobot(loadUrdf(path, base, tip));
          },
          py::arg("path"), py::arg("base") = "", py::arg("tip") = "",
          "Loads the chain from `base` (default: the root link) to `tip` (default: the only leaf link). "
          "Raises ConfigError ('<file>:<line>: <element>: <what>').")
      .def_static(
          "from_urdf_string",
          [](const std::string& xml, const std::string& base, const std::string& tip, const std::string& source) {
            return PyRobot(parseUrdf(xml, source, base, tip));
          },
          py::arg("xml"), py::arg("base") = "", py::arg("tip") = "", py::arg("source") = "<string>",
          "The same from URDF text; `source` names it in messages.")
      .def_property_readonly("name", [](const PyRobot& r) { return r.robot.name(); })
      .def_property_readonly("num_joints", [](const PyRobot& r) { return r.robot.numJoints(); })
      .def_property_readonly("joint_names", [](const PyRobot& r) { return names(r.robot.joints()); })
      .def_property_readonly("base_link", [](const PyRobot& r) { return r.robot.baseLink(); })
      .def_property_readonly("tip_link", [](const PyRobot& r) { return r.robot.tipLink(); })
      .def_property_readonly("link_names", [](const PyRobot& r) { return r.robot.linkNames(); },
                             "Every link on the chain, base first.")
      .def_property_readonly("lower_limits", [](const PyRobot& r) {
        Eigen::VectorXd v(r.robot.numJoints());
        for (int i = 0; i < v.size(); ++i) v[i] = r.robot.joints()[static_cast<std::size_t>(i)].limits.lower;
        return toArray(v);
      }, "Lower position limits (rad or m; -1e300 where none).")
      .def_property_readonly("upper_limits", [](const PyRobot& r) {
        Eigen::VectorXd v(r.robot.numJoints());
        for (int i = 0; i < v.size(); ++i) v[i] = r.robot.joints()[static_cast<std::size_t>(i)].limits.upper;
        return toArray(v);
      }, "Upper position limits (rad or m; 1e300 where none).")
      .def_property_readonly("velocity_limits", [](const PyRobot& r) {
        Eigen::VectorXd v(r.robot.numJoints());
        for (int i = 0; i < v.size(); ++i) v[i] = r.robot.joints()[static_cast<std::size_t>(i)].limits.velocity;
        return toArray(v);
      }, "Velocity limits (rad/s or m/s; 1e300 where none).")
      .def(
          "forward_kinematics",
          [](PyRobot& r, const py::handle& q, const py::object& link) {
            const int l = r.link(link);
            r.fk(q);
            const Pose X = linkPose(r.data, l);
            Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
            T.topLeftCorner<3, 3>() = X.R;
            T.topRightCorner<3, 1>() = X.p;
            return toMatrix(T);
          },
          py::arg("q"), py::arg("link") = py::none(),
          "X_W_L: the 4x4 homogeneous pose of link `link` (default: the tip) in the base frame w at joint positions q "
          "(1-D, num_joints values, rad or m; finite). Translation in m. A new array.")
      .def(
          "jacobian",
          [](PyRobot& r, const py::handle& q, const py::object& link, const py::object& point) {
            const int l = r.link(link);
            r.fk(q);
            Eigen::Vector3d p = linkPose(r.data, l).p;
            if (!point.is_none()) {
              Eigen::VectorXd pv(3);
              readVector(point, "point", "coordinate of p_W", pv);
              requireFinite(pv, "point");
              p = pv;
            }
            frameJacobian(r.robot, r.data, l, p, r.J);
            return toMatrix(r.J);
          },
          py::arg("q"), py::arg("link") = py::none(), py::arg("point") = py::none(),
          "The geometric Jacobian (6 x num_joints) of the frame rigidly attached to link `link` (default: the tip) at "
          "joint positions q: rows [v; w] (linear velocity in m/s first, then angular in rad/s), expressed in the base "
          "frame w, reference point `point` (p_W, m, in w; default: the link's origin). This is KDL's "
          "ChainJntToJacSolver convention for the tip and Pinocchio's LOCAL_WORLD_ALIGNED (include/itasc/kinematics/"
          "robot.hpp, frameJacobian). A new array.")
      .def("__repr__", [](const PyRobot& r) {
        return "<itasc.Robot '" + r.robot.name() + "': " + std::to_string(r.robot.numJoints()) + " joints, " +
               r.robot.baseLink() + " -> " + r.robot.tipLink() + ">";
      });
}

}  // namespace itasc::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  m.doc() = "itasc's C++ library (constraint-based task specification with geometric-uncertainty estimation); "
            "use the package `itasc`, which re-exports these names.";
  // itasc::ConfigError -> itasc.ConfigError, a ValueError, with the C++ message.
  auto& config_error = py::register_exception<itasc::ConfigError>(m, "ConfigError", PyExc_ValueError);
  config_error.attr("__doc__") =
      "A bad task file, URDF or option: the message names the file, the place (line, element, key) and what is "
      "wrong, as the command line prints it.";
  itasc::python::bindTask(m);
  itasc::python::bindRobot(m);
  itasc::python::bindController(m);
  itasc::python::bindSimulator(m);
}
