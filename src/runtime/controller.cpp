#include "itasc/runtime/controller.hpp"

#include <limits>

#include "itasc/error.hpp"

namespace itasc {

const char* toString(CycleHealth h) {
  switch (h) {
    case CycleHealth::Ok: return "ok";
    case CycleHealth::Degraded: return "degraded";
    case CycleHealth::Failed: return "failed";
  }
  return "?";
}

namespace {
std::shared_ptr<const Task> validated(std::shared_ptr<const Task> task) {
  if (!task) throw ConfigError("Controller: no task");
  validateTask(*task);
  return task;
}

// The solver's rows in constraint order: priority and weight of each, joint weights, limits.
VelocitySolver makeSolver(const Task& task) {
  std::vector<int> priority;
  std::vector<double> weight;
  std::vector<std::uint8_t> inequality;
  for (const Constraint& c : task.constraints) {
    priority.push_back(c.priority);
    weight.push_back(c.weight);
    inequality.push_back(c.inequality ? 1 : 0);
  }
  Eigen::VectorXd vmax(task.numJoints());
  for (int i = 0; i < task.numJoints(); ++i) vmax[i] = task.robot.joints()[static_cast<std::size_t>(i)].limits.velocity;
  return VelocitySolver(priority, weight, task.joint_weights, vmax, task.solver, inequality);
}
}  // namespace

Controller::Controller(std::shared_ptr<const Task> task)
    : task_(validated(std::move(task))),
      robot_data_(task_->robot),
      rows_(*task_),
      loops_(*task_, rows_.constrainedCoordinates(), measuredCoordinates(*task_)),
      estimation_(*task_, loops_),
      solver_(makeSolver(*task_)),
      safety_(*task_, estimation_.active()),
      health_(*task_) {
  const Task& t = *task_;
  estimation_.setReadable(health_.readable().data());
  chiu_ = t.uncertaintyValues();
  chiu_dot_ = Eigen::VectorXd::Zero(t.numUncertain());
  for (int i = 0; i < t.numUncertain(); ++i) {
    const UncertaintyCoordinate& u = t.uncertainty[static_cast<std::size_t>(i)];
    if (u.model == UncertaintyModel::Velocity) chiu_dot_[i] = u.velocity;
  }
  q_now_ = t.q0;
  qdot_now_ = Eigen::VectorXd::Zero(t.numJoints());
  qdot_lower_.resize(t.numJoints());
  qdot_upper_.resize(t.numJoints());
  no_z_ = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(t.measurements.size()),
                                    std::numeric_limits<double>::quiet_NaN());
  z_now_ = no_z_;
  // Initial consistency from the features' initial guesses (configuration time): the cycle
  // then warm-starts from the previous solution.
  forwardKinematics(t.robot, t.q0, robot_data_);
  loops_.closeInitial(robot_data_, t.q0, chiu_);
}

int Controller::constraintIndex(const std::string& name) const {
  for (int i = 0; i < task_->numConstraints(); ++i)
    if (task_->constraints[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

bool Controller::resetEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (!estimation_.active()) return true;
  // Configuration time: the state as it was, to come back to if the model has no solution.
  const Eigen::VectorXd old_mean = estimation_.estimator()->mean(), old_chiu = chiu_;
  const Eigen::MatrixXd old_covariance = estimation_.estimator()->covariance();
  std::vector<Vector6> old_chif;
  for (const LoopData& L : loops_.loops()) old_chif.push_back(L.chif);
  estimation_.reset(mean, covariance, chiu_);
  if (loops_.closeFromInitialGuesses(robot_data_, q_now_, chiu_)) return true;
  estimation_.reset(old_mean, old_covariance, chiu_);
  chiu_ = old_chiu;
  (void)loops_.closeFrom(old_chif, robot_data_, q_now_, chiu_);
  return false;
}

CycleStatus Controller::step(double t, Eigen::Ref<const Eigen::VectorXd> q_in, Eigen::Ref<const Eigen::VectorXd> z_in,
                             Eigen::Ref<Eigen::VectorXd> qdot_out) {
  CycleStatus st;
  const Task& task = *task_;
  const int n = task.numJoints();
  if (q_in.size() != n || qdot_out.size() != n || !q_in.allFinite()) {
    if (qdot_out.size() == n) qdot_out.setZero();
    safety_.stopped();
    st.invalid_input = true;
    st.health = CycleHealth::Failed;
    return st;
  }
  const double dt = first_ ? 0.0 : t - t_prev_;
  if (first_) safety_.start(t);  // the watchdog counts from the first cycle
  // The stages take VectorXd: step's own copies (sized at construction; a missing reading is
  // NaN, an extra one is ignored).
  q_now_ = q_in;
  const Eigen::Index nz = z_now_.size(), kz = std::min(nz, z_in.size());
  z_now_.head(kz) = z_in.head(kz);
  z_now_.tail(nz - kz).setConstant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::VectorXd& q = q_now_;
  const Eigen::VectorXd& z = z_now_;
  Eigen::VectorXd& qdot = qdot_now_;
  forwardKinematics(task.robot, q, robot_data_);

  // Predictor (eq. 26, 27): chi_u moves with its known velocity; the estimator's time update.
  if (dt > 0) chiu_.noalias() += dt * chiu_dot_;
  estimation_.predict(dt, chiu_);

  // Consistency of chi_f with (q, chi_u), warm started from the measured change of q. With an
  // estimator, these Jacobians serve its linearisation only (M_u); A comes from those after the
  // update, and the closed-form angles that no reading reads wait for the closure after it.
  loops_.deferUnreadAngles(estimation_.active());
  loops_.consistency(robot_data_, q, chiu_, st);
  loops_.deferUnreadAngles(false);
  loops_.jacobians(robot_data_, st, estimation_.active() ? LoopParts::UncertaintyOnly : LoopParts::All);

  // Corrector (section V): update chi_u with the measurements, then consistency again.
  // Readings count only of features served at the last cycle whose loop closed at this one.
  health_.beforeCorrection(loops_);
  if (estimation_.active()) {
    estimation_.correct(robot_data_, q, z, chiu_, st);
    safety_.noteReadings(t, estimation_.linearization().valid);
    loops_.consistency(robot_data_, q, chiu_, st);
    loops_.jacobians(robot_data_, st);
  }

  // Per-feature health (FeatureHealth): a feature whose loop has no physical solution leaves
  // the cycle, rows and readings, and is steered back by its recovery output where its kind has
  // one; the rest is solved at unchanged priorities. The robot holds (a controlled stop) only
  // as the features' policies say.
  health_.update(t, loops_, rows_, safety_.watch(t, st));
  rows_.assemble(t, q, loops_.loops(), chiu_dot_);
  bool transition = health_.applyToRows(robot_data_, loops_, chiu_dot_, rows_);
  st.held = health_.hold();
  st.features_lost = health_.lostCount();
  transition = transition || st.held != held_;
  held_ = st.held;
  safety_.bounds(dt, q, qdot_lower_, qdot_upper_);
  if (st.held) {
    qdot.setZero();
  } else {
    st.solver = solver_.solve(rows_.A(), rows_.b(), rows_.active().data(), qdot_lower_, qdot_upper_, rows_.rowLower(),
                              rows_.rowUpper(), qdot);
  }
  safety_.shape(t, dt, transition, st.held, qdot_lower_, qdot_upper_, rows_.A(), health_.servedRows(), qdot, st);
  st.bad_references = rows_.badReferences();
  safety_.apply(st);
  qdot_out = qdot;
  first_ = false;
  t_prev_ = t;
  return st;
}

}  // namespace itasc
