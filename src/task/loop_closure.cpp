#include "itasc/task/loop_closure.hpp"

#include <cmath>
#include <string>

#include "itasc/kinematics/inverse6.hpp"
#include "itasc/task/feature_kind.hpp"
#include "itasc/task/laser_closure.hpp"

namespace itasc {

const char* toString(LoopStatus s) {
  switch (s) {
    case LoopStatus::Converged: return "converged";
    case LoopStatus::NearSingular: return "near_singular";
    case LoopStatus::NotConverged: return "not_converged";
    case LoopStatus::NoSolution: return "no_solution";
    case LoopStatus::Singular: return "singular";
    case LoopStatus::NonFinite: return "non_finite";
  }
  return "?";
}

LoopData::LoopData(const Task& task, int feature)
    : o1(task.objects[static_cast<std::size_t>(task.features[static_cast<std::size_t>(feature)].o1)].chain),
      o2(task.objects[static_cast<std::size_t>(task.features[static_cast<std::size_t>(feature)].o2)].chain),
      vkc(task.features[static_cast<std::size_t>(feature)].chain),
      chif(task.features[static_cast<std::size_t>(feature)].initial),
      Jq(6, task.numJoints()),
      Ju(6, task.numUncertain()),
      Mq(6, task.numJoints()),
      Mu(6, task.numUncertain()),
      angular_block(task.features[static_cast<std::size_t>(feature)].angularBlock()),
      closed_form(task.consistency.closed_form && task.features[static_cast<std::size_t>(feature)].kind->hasClosedForm()) {
  Jq.setZero();
  Ju.setZero();
  Mq.setZero();
  Mu.setZero();
}

namespace {
// o1 and o2 at (q, chi_u): the two ends of the loop.
void objectPoses(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  const ObjectFrame& o1 = task.objects[static_cast<std::size_t>(f.o1)];
  const ObjectFrame& o2 = task.objects[static_cast<std::size_t>(f.o2)];
  d.X_W_O1 = forwardKinematicsIfChanged(o1.chain, chiu.data(), linkPose(robot, o1.link), d.o1);
  d.X_W_O2 = forwardKinematicsIfChanged(o2.chain, chiu.data(), linkPose(robot, o2.link), d.o2);
}
}  // namespace

void loopPoses(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d) {
  objectPoses(task, feature, robot, chiu, d);
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  d.X_W_O2_vkc = forwardKinematics(f.chain, d.chif.data(), d.X_W_O1, d.vkc);
}

namespace {
// Only the VKC side moves while chi_f is iterated: (q, chi_u) and so o1, o2 are fixed.
void vkcPose(const Task& task, int feature, LoopData& d) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  d.X_W_O2_vkc = forwardKinematics(f.chain, d.chif.data(), d.X_W_O1, d.vkc);
}
}  // namespace

void vkcJacobian(const Task& task, int feature, LoopData& d) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  d.J_vkc.setZero();
  addJacobian(f.chain, d.vkc, f.chain.size() - 1, d.X_W_O2_vkc.p, 1.0, d.J_vkc);
}

bool seesFrontFace(const VirtualKinematicChain& f, const Vector6& chif) { return f.kind->seesFrontFace(f, chif); }

namespace {
double residualNorm(const Vector6& e) { return e.cwiseAbs().maxCoeff(); }
}  // namespace

namespace {
// The 1-norm reciprocal condition number 1 / (|J|_1 |J^-1|_1) of J_vkc, exact and cheap for
// 6 x 6, once d.Jinv holds its inverse.
double conditionOfInverse(LoopData& d) {
  const double n1 = d.J_vkc.cwiseAbs().colwise().sum().maxCoeff();
  const double ni = d.Jinv.cwiseAbs().colwise().sum().maxCoeff();
  const double rc = (n1 > 0 && std::isfinite(ni)) ? 1.0 / (n1 * ni) : 0.0;
  d.rcond = std::isfinite(rc) ? rc : 0.0;
  d.jinv_valid = true;
  return d.rcond;
}

// Row i of M = J_vkc^-1 J from row i of J_vkc^-1 (contiguous): fixed-size dots with the columns
// of J. False if a result is not finite.
bool productRows(const Vector6& jinv_row, int i, const Matrix6X& J, Matrix6X& M) {
  bool finite = true;
  for (Eigen::Index j = 0; j < J.cols(); ++j) {
    const double v = jinv_row.dot(J.col(j));
    M(i, j) = v;
    finite = finite && std::isfinite(v);
  }
  return finite;
}

// J^-1 and its reciprocal condition number. By 3 x 3 blocks where the VKC has an angular block
// (its Euler angles), else (or where that block or its Schur complement is ill conditioned) by
// Gauss-Jordan with pivoting.
double invertVkcJacobian(LoopData& d) {
  const bool blocks = d.angular_block[0] >= 0 && invert6ByAngularBlock(d.J_vkc, d.angular_block, d.Jinv);
  if (!blocks && !invert6(d.J_vkc, d.Jinv)) {
    d.rcond = 0.0;
    d.jinv_valid = false;
    return 0.0;
  }
  return conditionOfInverse(d);
}
}  // namespace

bool spotBehindSensor(const VirtualKinematicChain& f, const Vector6& chif) { return f.kind->spotBehindSensor(f, chif); }

std::string physicalProblem(const VirtualKinematicChain& f, const Vector6& chif) { return f.kind->physicalProblem(f, chif); }

bool closedPhysically(const VirtualKinematicChain& f, LoopStatus s, const Vector6& chif) {
  return (s == LoopStatus::Converged || s == LoopStatus::NearSingular) && !spotBehindSensor(f, chif);
}

std::uint8_t closedFormAngleCoordinates(const VirtualKinematicChain& f) {
  return f.kind->hasClosedForm() ? f.kind->angleCoordinates(f) : 0;
}

double laserDistanceAt(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d) {
  objectPoses(task, feature, robot, chiu, d);
  return laserDistance(task.features[static_cast<std::size_t>(feature)], d);
}

LoopStatus makeConsistent(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu,
                          LoopData& d, int max_iterations) {
  if (d.closed_form) {
    objectPoses(task, feature, robot, chiu, d);
    const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
    if (f.kind->closeLoop(f, task.consistency.tolerance, d)) {
      d.iterations = 0;
      return LoopStatus::Converged;
    }
  }
  return makeConsistentIteratively(task, feature, robot, chiu, d, max_iterations);
}

LoopStatus makeConsistentIteratively(const Task& task, int feature, const RobotData& robot,
                                     const Eigen::VectorXd& chiu, LoopData& d, int max_iterations) {
  const ConsistencyOptions& opt = task.consistency;
  const int cap = max_iterations > 0 ? max_iterations : opt.max_iterations;
  const Vector6 chif_start = d.chif;
  loopPoses(task, feature, robot, chiu, d);
  Vector6 e = poseError(d.X_W_O2_vkc, d.X_W_O2);
  d.residual = residualNorm(e);
  d.iterations = 0;
  if (!std::isfinite(d.residual)) {
    d.chif = chif_start;
    return LoopStatus::NonFinite;
  }
  bool chord = d.jinv_valid;  // try the last inverse first
  while (d.residual > opt.tolerance && d.iterations < cap) {
    if (!chord) {
      vkcJacobian(task, feature, d);
      if (!(invertVkcJacobian(d) > opt.singular_rcond)) {
        d.chif = chif_start;
        d.jinv_valid = false;
        loopPoses(task, feature, robot, chiu, d);
        return LoopStatus::Singular;
      }
    }
    Vector6 step;
    step.noalias() = d.Jinv * e;
    d.chif += step;
    ++d.iterations;
    const double previous = d.residual;
    vkcPose(task, feature, d);
    e = poseError(d.X_W_O2_vkc, d.X_W_O2);
    d.residual = residualNorm(e);
    if (!std::isfinite(d.residual)) {
      d.chif = chif_start;
      d.jinv_valid = false;
      loopPoses(task, feature, robot, chiu, d);
      return LoopStatus::NonFinite;
    }
    // The chord pays while it contracts fast; else take a fresh Newton step next.
    chord = chord && d.residual < 1e-2 * previous;
  }
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  if (d.residual <= opt.no_solution_residual && seesFrontFace(f, d.chif))
    return d.residual <= opt.tolerance ? LoopStatus::Converged : LoopStatus::NotConverged;
  d.chif = chif_start;
  d.jinv_valid = false;
  loopPoses(task, feature, robot, chiu, d);
  d.residual = residualNorm(poseError(d.X_W_O2_vkc, d.X_W_O2));
  return LoopStatus::NoSolution;
}

LoopStatus loopJacobians(const Task& task, int feature, const RobotData& robot, LoopData& d, LoopParts parts) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  const ObjectFrame& o1 = task.objects[static_cast<std::size_t>(f.o1)];
  const ObjectFrame& o2 = task.objects[static_cast<std::size_t>(f.o2)];
  const Eigen::Vector3d& p = d.X_W_O2_vkc.p;

  const bool with_q = parts == LoopParts::All;
  const std::uint8_t rows = with_q ? d.m_rows : d.h_rows;
  // J_u = J_mount2(p) - J_mount1(p)
  d.Ju.setZero();
  addJacobian(o2.chain, d.o2, o2.chain.size() - 1, p, 1.0, d.Ju);
  addJacobian(o1.chain, d.o1, o1.chain.size() - 1, p, -1.0, d.Ju);

  // The estimator's H of a single read coordinate (a laser's distance): its row of J_vkc^-1 in
  // closed form, alone, where the kind has it.
  if (!with_q && d.closed_form) {
    Vector6 row;
    int index = -1;
    const int r = f.kind->inverseRow(f, d, rows, index, row);
    if (r == 0) return LoopStatus::Singular;
    if (r > 0) return productRows(row, index, d.Ju, d.Mu) ? LoopStatus::Converged : LoopStatus::NonFinite;
  }

  // J_vkc and its inverse in closed form where the kind has them (a laser: laser_closure.hpp),
  // else numerically.
  if (d.closed_form && f.kind->jacobians(f, d)) {
    conditionOfInverse(d);
  } else {
    vkcJacobian(task, feature, d);
    invertVkcJacobian(d);
  }
  // J_q = J_L2(p) - J_L1(p)
  if (with_q) {
    frameJacobian(task.robot, robot, o2.link, p, d.Jq);
    if (o1.link >= 0) addJacobian(task.robot.chain(), robot.links, o1.link, p, -1.0, d.Jq);
  }
  if (!(d.rcond > task.consistency.singular_rcond)) {
    d.jinv_valid = false;
    return LoopStatus::Singular;
  }
  if (rows == 0x3F) {
    if (with_q) d.Mq.noalias() = d.Jinv.lazyProduct(d.Jq);  // 6x6 by 6xn: coefficient-based, no blocking
    d.Mu.noalias() = d.Jinv.lazyProduct(d.Ju);
    if ((with_q && !d.Mq.allFinite()) || !d.Mu.allFinite()) return LoopStatus::NonFinite;
  } else {
    for (int i = 0; i < 6; ++i) {
      if (!(rows >> i & 1)) continue;
      const Vector6 r = d.Jinv.row(i).transpose();
      if ((with_q && !productRows(r, i, d.Jq, d.Mq)) || !productRows(r, i, d.Ju, d.Mu)) return LoopStatus::NonFinite;
    }
  }
  return d.rcond < task.consistency.degraded_rcond ? LoopStatus::NearSingular : LoopStatus::Converged;
}

bool recoveryRows(const Task& task, int feature, const RobotData& robot, const LoopData& d, RecoveryOutput& r, Matrix6X& jq,
                  Matrix6X& ju, Eigen::VectorXd& aq, Eigen::VectorXd& au) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(feature)];
  if (!f.kind->recovery(f, d.X_W_O1, d.X_W_O2, r) || !r.gradient.allFinite() || !std::isfinite(r.value)) return false;
  const ObjectFrame& o1 = task.objects[static_cast<std::size_t>(f.o1)];
  const ObjectFrame& o2 = task.objects[static_cast<std::size_t>(f.o2)];
  const Eigen::Vector3d& p = d.X_W_O2.p;
  frameJacobian(task.robot, robot, o2.link, p, jq);
  if (o1.link >= 0) addJacobian(task.robot.chain(), robot.links, o1.link, p, -1.0, jq);
  ju.setZero();
  addJacobian(o2.chain, d.o2, o2.chain.size() - 1, p, 1.0, ju);
  addJacobian(o1.chain, d.o1, o1.chain.size() - 1, p, -1.0, ju);
  aq.noalias() = jq.transpose() * r.gradient;
  au.noalias() = ju.transpose() * r.gradient;
  return aq.allFinite() && au.allFinite();
}

}  // namespace itasc
