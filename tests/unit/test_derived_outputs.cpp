// Derived outputs (FeatureKind::derivedOutputs; docs/task-file.md "Outputs"): the lasers'
// incidence against the angle computed from the poses alone (the beam of o2 against the
// surface normal at the ray-cast spot, without the VKC's Euler angles), its assembled row
// A = (dh/dchi_f)^T M_q against central differences of that geometric angle through the
// robot's kinematics, and its B term against central differences in chi_u.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "itasc/io/task_file.hpp"
#include "itasc/runtime/task_rows.hpp"
#include "itasc/task/feature_kind.hpp"
#include "itasc/task/loop_closure.hpp"
#include "itasc/task/ray_cast.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The paper's known-geometry task with an incidence constraint on each laser (gain 0, a
// constant target: b_i is then the B term alone).
TaskFile incidenceTask() {
  std::string text = readFile(sourceDir() + "/examples/laser_tracing_known.yaml");
  const std::string extra =
      "  - {name: inc_a, output: a.incidence, gain: 0, trajectory: 0.1}\n"
      "  - {name: inc_b, output: b.incidence, gain: 0, trajectory: 0.1}\n";
  const auto at = text.find("\nsimulation:");
  text.insert(at + 1, extra);
  return parseTaskFile(text, "incidence.yaml", sourceDir() + "/examples");
}

// The incidence from the poses: the beam u (z of o2) from its origin p meets the true surface
// at s; the angle of -u from the outward normal there. NaN where the beam misses.
double geometricIncidence(const Task& task, int f, const LoopData& d) {
  const VirtualKinematicChain& fe = task.features[static_cast<std::size_t>(f)];
  const Eigen::Vector3d p = d.X_W_O2.p, u = d.X_W_O2.R.col(2);
  Eigen::Vector3d n;
  if (std::string(fe.kind->name()) == "laser_on_plane") {
    if (!rayPlane(p, u, d.X_W_O1.p, d.X_W_O1.R.col(2))) return NAN;
    n = d.X_W_O1.R.col(2);
  } else {
    const Eigen::Vector3d axis = d.X_W_O1.R.col(0);
    const auto t = rayCylinder(p, u, d.X_W_O1.p, axis, fe.radius);
    if (!t) return NAN;
    const Eigen::Vector3d r = p + *t * u - d.X_W_O1.p;
    n = (r - r.dot(axis) * axis).normalized();
  }
  return std::acos(std::clamp(-n.dot(u), -1.0, 1.0));
}

// The loops of both features closed at (q, chi_u), with M_q and M_u; false if one does not
// close physically.
bool closeAll(const Task& task, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu, RobotData& rd,
              std::vector<LoopData>& loops) {
  forwardKinematics(task.robot, q, rd);
  for (int f = 0; f < task.numFeatures(); ++f) {
    LoopData& d = loops[static_cast<std::size_t>(f)];
    const LoopStatus s = makeConsistent(task, f, rd, chiu, d, 200);
    if (!closedPhysically(task.features[static_cast<std::size_t>(f)], s, d.chif)) return false;
    if (loopJacobians(task, f, rd, d) != LoopStatus::Converged) return false;
  }
  return true;
}

TEST(DerivedOutputs, TheLasersDeclareIncidence) {
  for (const char* kind : {"laser_on_plane", "laser_on_cylinder"}) {
    const auto names = findFeatureKind(kind)->derivedOutputs();
    ASSERT_EQ(names.size(), 1u) << kind;
    EXPECT_STREQ(names[0], "incidence");
  }
  EXPECT_TRUE(findFeatureKind("point_to_point")->derivedOutputs().empty());
}

TEST(DerivedOutputs, IncidenceAndItsRowsAgainstTheGeometryAndFiniteDifferences) {
  const TaskFile tf = incidenceTask();
  const Task& task = tf.task;
  const int n = task.numJoints(), nu = task.numUncertain(), m = task.numConstraints();
  const int ia = m - 2, ib = m - 1;
  ASSERT_EQ(task.outputName(task.constraints[static_cast<std::size_t>(ia)].output), "a.incidence");
  ASSERT_EQ(task.outputName(task.constraints[static_cast<std::size_t>(ib)].output), "b.incidence");
  RobotData rd(task.robot);
  std::vector<LoopData> loops, probe;
  for (int f = 0; f < task.numFeatures(); ++f) {
    loops.emplace_back(task, f);
    probe.emplace_back(task, f);
  }
  TaskRows rows(task);
  const Eigen::VectorXd chiu = task.uncertaintyValues();
  std::mt19937 g(11);
  std::normal_distribution<double> dq(0, 0.15), du(0, 0.05);
  int checked = 0;
  double worst_value = 0, worst_row = 0, worst_b = 0, largest = 0;
  for (int trial = 0; trial < 400 && checked < 100; ++trial) {
    Eigen::VectorXd q = task.q0, chiu_dot(nu);
    for (int i = 0; i < n; ++i) q[i] += dq(g);
    for (int k = 0; k < nu; ++k) chiu_dot[k] = du(g);
    if (!closeAll(task, q, chiu, rd, loops)) continue;
    rows.assemble(0.0, q, loops, chiu_dot);
    bool ok = true;
    for (int f = 0; f < 2; ++f) {
      const double geo = geometricIncidence(task, f, loops[static_cast<std::size_t>(f)]);
      ok = ok && std::isfinite(geo) && geo > 0.02;  // away from the apex at normal incidence
      if (ok) worst_value = std::max(worst_value, std::abs(rows.y()[f == 0 ? ia : ib] - geo));
      largest = std::max(largest, geo);
    }
    if (!ok) continue;
    // Central differences of the geometric incidence along each joint and each chi_u.
    auto incidenceAt = [&](const Eigen::VectorXd& qs, const Eigen::VectorXd& us, int f) {
      forwardKinematics(task.robot, qs, rd);
      LoopData& d = probe[static_cast<std::size_t>(f)];
      loopPoses(task, f, rd, us, d);
      return geometricIncidence(task, f, d);
    };
    for (int f = 0; f < 2; ++f) {
      const int row = f == 0 ? ia : ib;
      const double h = 1e-6;
      double bu = 0;
      for (int i = 0; i < n; ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const double fd = (incidenceAt(qp, chiu, f) - incidenceAt(qm, chiu, f)) / (2 * h);
        worst_row = std::max(worst_row, std::abs(rows.A()(row, i) - fd));
        EXPECT_NEAR(rows.A()(row, i), fd, 1e-6) << "feature " << f << " joint " << i << " trial " << trial;
      }
      for (int k = 0; k < nu; ++k) {
        Eigen::VectorXd up = chiu, um = chiu;
        up[k] += h;
        um[k] -= h;
        bu -= (incidenceAt(q, up, f) - incidenceAt(q, um, f)) / (2 * h) * chiu_dot[k];
      }
      // gain 0, constant target: b = B chiudot = -(dh/dchi_u) chiudot
      worst_b = std::max(worst_b, std::abs(rows.b()[row] - bu));
      EXPECT_NEAR(rows.b()[row], bu, 1e-6) << "feature " << f << " trial " << trial;
    }
    ++checked;
  }
  std::printf("incidence over %d configurations (largest %.1f deg): |y - geometric| <= %.2g rad, "
              "|A - FD| <= %.2g, |b - FD| <= %.2g\n",
              checked, largest * 180 / M_PI, worst_value, worst_row, worst_b);
  EXPECT_GE(checked, 100);
  EXPECT_LT(worst_value, 1e-9);
}

TEST(DerivedOutputs, IncidenceIsZeroAtNormalIncidenceWithAZeroRow) {
  const VirtualKinematicChain f = makeLaserOnPlane("a", 0, 1);
  Vector6 c;
  c << 0.1, 0.2, M_PI, 0.0, 0.3, 0.5;
  double v = 1;
  Vector6 grad;
  f.kind->derivedOutput(f, 0, c, v, grad);
  EXPECT_NEAR(v, 0.0, 1e-7);
  EXPECT_TRUE(grad.isZero());
  // Off the apex the gradient has norm 1 (the angle changes as fast as the beam turns).
  c[2] = M_PI - 0.01;
  c[3] = 0.02;
  f.kind->derivedOutput(f, 0, c, v, grad);
  EXPECT_NEAR(v, std::acos(-std::cos(c[2]) * std::cos(c[3])), 1e-15);
  EXPECT_NEAR(grad.norm(), 1.0, 1e-3);
}

}  // namespace
}  // namespace itasc::test
