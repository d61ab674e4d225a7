#include "itasc/runtime/controller.hpp"

#include <cmath>

#include "itasc/error.hpp"
#include "itasc/task/laser_closure.hpp"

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
// A loop closed where the task can start: converged (possibly near a singularity), and for a
// laser with its spot in front of it.
bool closedPhysically(const VirtualKinematicChain& f, LoopStatus s, const Vector6& chif) {
  return (s == LoopStatus::Converged || s == LoopStatus::NearSingular) && (!f.isLaser() || chif[5] > 0);
}

int severity(LoopStatus s) {
  switch (s) {
    case LoopStatus::Converged: return 0;
    case LoopStatus::NearSingular: return 1;
    case LoopStatus::NotConverged: return 2;
    case LoopStatus::NoSolution: return 3;
    case LoopStatus::Singular: return 4;
    case LoopStatus::NonFinite: return 5;
  }
  return 5;
}

// The cycle's worst loop so far, with the feature it belongs to.
void noteWorst(CycleStatus& st, LoopStatus s, int feature) {
  if (severity(s) > severity(st.worst_loop)) {
    st.worst_loop = s;
    st.worst_loop_feature = feature;
  }
}
}  // namespace

Controller::Controller(const Task& task) : task_(task), robot_data_(task_.robot) {
  validateTask(task_);
  const int n = task_.numJoints(), nu = task_.numUncertain(), m = task_.numConstraints();
  for (int f = 0; f < task_.numFeatures(); ++f) loops_.emplace_back(task_, f);
  for (const LoopData& L : loops_) all_closed_form_ = all_closed_form_ && L.closed_form;
  loop_status_.assign(loops_.size(), LoopStatus::Converged);
  chif_unwarmed_.assign(loops_.size(), Vector6::Zero());
  q_remainder_.assign(loops_.size(), Vector6::Zero());
  q_remainder_valid_.assign(loops_.size(), 0);
  mu_valid_.assign(loops_.size(), 0);
  mq_valid_.assign(loops_.size(), 0);
  chiu_ = task_.uncertaintyValues();
  chiu_dot_ = Eigen::VectorXd::Zero(nu);
  chiu_consistent_ = chiu_;
  dchiu_ = Eigen::VectorXd::Zero(nu);
  for (int i = 0; i < nu; ++i) {
    const auto& u = task_.uncertainty[static_cast<std::size_t>(i)];
    if (u.model == UncertaintyModel::Velocity) chiu_dot_[i] = u.velocity;
  }
  q_now_ = task_.q0;
  q_consistent_ = task_.q0;
  dq_.setZero(n);
  dq_last_.setZero(n);
  y_.setZero(m);
  yd_.setZero(m);
  b_.setZero(m);
  A_.setZero(m, n);
  no_z_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task_.measurements.size()));
  no_z_.setConstant(std::numeric_limits<double>::quiet_NaN());

  std::vector<int> priority;
  std::vector<double> weight;
  for (const auto& c : task_.constraints) {
    priority.push_back(c.priority);
    weight.push_back(c.weight);
  }
  Eigen::VectorXd vmax(n);
  for (int i = 0; i < n; ++i) vmax[i] = task_.robot.joints()[static_cast<std::size_t>(i)].limits.velocity;
  solver_ = std::make_unique<VelocitySolver>(priority, weight, task_.joint_weights, vmax, task_.solver);

  est_ = task_.estimatedIndices();
  const int ne = static_cast<int>(est_.size()), nz = static_cast<int>(task_.measurements.size());
  x_vel_ = Eigen::VectorXd::Zero(ne);
  meas_.resize(nz, ne);
  last_reading_ = Eigen::VectorXd::Zero(nz);
  H_plus_ = Eigen::MatrixXd::Zero(nz, ne);
  for (int j = 0; j < nz; ++j) meas_.sigma[j] = task_.measurements[static_cast<std::size_t>(j)].sigma;
  if (ne > 0)
    for (int f = 0; f < task_.numFeatures(); ++f) scratch_.emplace_back(task_, f);
  // A loop closed in closed form needs no warm start, so of M_q and M_u only the rows that the
  // constraints read (A, B: after the update, LoopParts::All) and of M_u those the measurements
  // read (H: before it, LoopParts::UncertaintyOnly, and the Hessians' scratch loops).
  for (int f = 0; f < task_.numFeatures(); ++f) {
    std::uint8_t constrained = 0, measured = 0;
    for (const Constraint& c : task_.constraints)
      if (c.output.kind == Output::Kind::Feature && c.output.feature == f)
        constrained |= static_cast<std::uint8_t>(1u << c.output.coordinate);
    for (const Measurement& m : task_.measurements)
      if (m.feature == f) measured |= static_cast<std::uint8_t>(1u << m.coordinate);
    angles_measured_.push_back((measured & laserAngleCoordinates(task_.features[static_cast<std::size_t>(f)])) != 0);
    for (std::vector<LoopData>* v : {&loops_, &scratch_}) {
      if (v->empty() || !(*v)[static_cast<std::size_t>(f)].closed_form) continue;
      (*v)[static_cast<std::size_t>(f)].m_rows = constrained;
      (*v)[static_cast<std::size_t>(f)].h_rows = measured;
    }
  }
  for (int k = 0; k < ne; ++k) {
    std::vector<char> dep(static_cast<std::size_t>(task_.numFeatures()), 0);
    for (int f = 0; f < task_.numFeatures(); ++f) {
      const auto& fe = task_.features[static_cast<std::size_t>(f)];
      for (int o : {fe.o1, fe.o2}) {
        const PrimitiveChain& c = task_.objects[static_cast<std::size_t>(o)].chain;
        for (int s = 0; s < c.size(); ++s) dep[static_cast<std::size_t>(f)] |= c[s].coordinate == est_[static_cast<std::size_t>(k)];
      }
    }
    depends_.push_back(dep);
  }
  if (ne > 0) {
    Eigen::VectorXd mean(ne), fading(ne), noise(ne);
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(ne, ne);
    for (int k = 0; k < ne; ++k) {
      const auto& u = task_.uncertainty[static_cast<std::size_t>(est_[static_cast<std::size_t>(k)])];
      mean[k] = u.value;
      P(k, k) = u.sigma * u.sigma;
      fading[k] = task_.fadingFactor(u.fading_group);
      noise[k] = u.model == UncertaintyModel::Constant ? 0.0 : u.process_noise;
      x_vel_[k] = chiu_dot_[est_[static_cast<std::size_t>(k)]];
    }
    try {
      estimator_ = std::make_unique<ExtendedKalmanFilter>(mean, P, fading, noise, nz, task_.estimator);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("task '" + task_.name + "': estimator: " + e.what());
    }
    if (task_.estimator.startup_batch > 0) {  // validateTask checked startupBatchProblem
      batch_ = std::make_unique<StartupBatch>(task_, est_, task_.estimator.startup_batch,
                                              task_.estimator.startup_batch_per_cycle, task_.estimator.gate);
      batch_->start(mean, P, chiu_);
    }
  }

  // Initial consistency from the features' initial guesses, with a generous iteration cap
  // (configuration time): the cycle then warm-starts from the previous solution.
  forwardKinematics(task_.robot, task_.q0, robot_data_);
  Task generous = task_;
  generous.consistency.max_iterations = 100;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const LoopStatus s = makeConsistent(generous, f, robot_data_, chiu_, loops_[static_cast<std::size_t>(f)]);
    if (s != LoopStatus::Converged && s != LoopStatus::NearSingular)
      throw ConfigError("feature '" + task_.features[static_cast<std::size_t>(f)].name +
                        "': the position loop does not close at q0 (" + toString(s) +
                        "): check the objects' poses, q0 and the feature's initial values");
    const auto& fe = task_.features[static_cast<std::size_t>(f)];
    if (fe.isLaser() && !(loops_[static_cast<std::size_t>(f)].chif[5] > 0))
      throw ConfigError("feature '" + fe.name + "': at q0 the laser's spot lies behind the laser (z = " +
                        std::to_string(loops_[static_cast<std::size_t>(f)].chif[5]) + " m)");
  }
}

void Controller::setChiu(const Eigen::VectorXd& chiu) {
  chiu_ = chiu;
  jacobians_fresh_ = false;  // a jump, not a small change: no linear warm start
}

bool Controller::resetEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (!estimator_) return true;
  estimator_->reset(mean, covariance);
  for (std::size_t k = 0; k < est_.size(); ++k) chiu_[est_[k]] = mean[static_cast<Eigen::Index>(k)];
  Task generous = task_;
  generous.consistency.max_iterations = 100;
  bool closed = true;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    auto& L = loops_[static_cast<std::size_t>(f)];
    L.chif = task_.features[static_cast<std::size_t>(f)].initial;
    const LoopStatus s = makeConsistent(generous, f, robot_data_, chiu_, L);
    closed = closed && closedPhysically(task_.features[static_cast<std::size_t>(f)], s, L.chif);
  }
  q_consistent_ = q_now_;
  chiu_consistent_ = chiu_;
  jacobians_fresh_ = false;
  mq_valid_.assign(loops_.size(), 0);  // M_q, M_u were of other chi_f
  q_remainder_valid_.assign(loops_.size(), 0);
  if (batch_) batch_->start(mean, covariance, chiu_);
  return closed;
}

void Controller::consistency(CycleStatus& st) {
  // Warm start from the velocity loops (eq. 20, 26): chi_f moves by M_q dq + M_u dchi_u for
  // the change of q (the measured, encoder-differenced motion) and of chi_u (the estimator's
  // update, a moving object) since the loops were last closed, so that Gauss-Newton starts
  // within O(|dq|^2 + |dchi_u|^2) of the solution. Only with M_q, M_u from that closure (the
  // loop's last Jacobians did not fail); a warm start after which Gauss-Newton fails is
  // retried from chi_f as it was.
  if (all_closed_form_) {  // every loop in closed form: no warm start to prepare
    for (int f = 0; f < task_.numFeatures(); ++f) {
      const LoopStatus s = makeConsistent(task_, f, robot_data_, chiu_, loops_[static_cast<std::size_t>(f)]);
      loop_status_[static_cast<std::size_t>(f)] = s;
      noteWorst(st, s, f);
    }
    jacobians_fresh_ = false;
    return;
  }
  dq_ = q_now_ - q_consistent_;
  const bool move_q = dq_.cwiseAbs().maxCoeff() > 0;
  bool move_u = false;
  if (jacobians_fresh_ && chiu_.size() > 0) {
    dchiu_ = chiu_ - chiu_consistent_;
    move_u = dchiu_.allFinite() && dchiu_.cwiseAbs().maxCoeff() > 0;
  }
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t k = static_cast<std::size_t>(f);
    LoopData& L = loops_[k];
    chif_unwarmed_[k] = L.chif;
    bool warmed = false;
    // A loop solved in closed form needs no warm start (its branch is chosen near chi_f).
    if (move_q && mq_valid_[k] && !L.closed_form) {
      dchif_q_.noalias() = L.Mq.lazyProduct(dq_);  // coefficient-based: 6 x n
      L.chif += dchif_q_;
      warmed = true;
      // The second-order remainder 1/2 dq^T (d2 chi_f / dq2) dq changes little from one cycle
      // to the next: add the last q-only warm start's correction, scaled by (dq / dq_last)^2
      // along dq_last (only for a similar motion), so Gauss-Newton starts O(|dq|^3) away.
      if (!move_u && q_remainder_valid_[k]) {
        const double d2 = dq_last_.squaredNorm();
        const double a = d2 > 0 ? dq_.dot(dq_last_) / d2 : 0.0;
        if (a > 0.5 && a < 2.0) L.chif += (a * a) * q_remainder_[k];
      }
    }
    if (move_u && mu_valid_[k] && !L.closed_form) {
      dchif_.noalias() = L.Mu.lazyProduct(dchiu_);
      L.chif += dchif_;
      warmed = true;
    }
    LoopStatus s = makeConsistent(task_, f, robot_data_, chiu_, L);
    if (warmed && isFailure(s)) {
      L.chif = chif_unwarmed_[k];
      s = makeConsistent(task_, f, robot_data_, chiu_, L);
    }
    if (move_q && !move_u) {  // the remainder of this q-only warm start, for the next one
      const bool ok = warmed && !isFailure(s);
      if (ok) q_remainder_[k] = L.chif - chif_unwarmed_[k] - dchif_q_;
      q_remainder_valid_[k] = ok;
    }
    loop_status_[k] = s;
    noteWorst(st, s, f);
  }
  if (move_q && !move_u) dq_last_ = dq_;
  q_consistent_ = q_now_;
  chiu_consistent_ = chiu_;
  jacobians_fresh_ = false;
}

void Controller::jacobians(CycleStatus& st, LoopParts parts) {
  st.laser_behind = false;
  jacobians_fresh_ = true;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const LoopStatus s = loopJacobians(task_, f, robot_data_, loops_[static_cast<std::size_t>(f)], parts);
    mu_valid_[static_cast<std::size_t>(f)] = !isFailure(s);  // M_u updated and finite
    if (parts == LoopParts::All) mq_valid_[static_cast<std::size_t>(f)] = !isFailure(s);
    noteWorst(st, s, f);
    const auto& fe = task_.features[static_cast<std::size_t>(f)];
    if (fe.isLaser() && !(loops_[static_cast<std::size_t>(f)].chif[5] > 0)) st.laser_behind = true;
  }
}

void Controller::linearize(const std::vector<LoopData>& loops, Eigen::VectorXd* zhat, Eigen::MatrixXd& H) const {
  // z = S chi_f (eq. 28); H = S J_vkc^-1 J_u restricted to the estimated columns.
  for (std::size_t j = 0; j < task_.measurements.size(); ++j) {
    const Measurement& m = task_.measurements[j];
    const LoopData& L = loops[static_cast<std::size_t>(m.feature)];
    if (zhat) (*zhat)[static_cast<Eigen::Index>(j)] = L.chif[m.coordinate];
    for (std::size_t k = 0; k < est_.size(); ++k)
      H(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) = L.Mu(m.coordinate, est_[k]);
  }
}

void Controller::hessians() {
  // d2 z_j / dx_k dx_l by forward differences of H along each estimated coordinate, each
  // through the loops (consistency and Jacobians at the perturbed chi_u), on scratch loops.
  const Eigen::Index n = static_cast<Eigen::Index>(est_.size());
  const double h = 1e-6;
  for (Eigen::Index k = 0; k < n; ++k) {
    const int u = est_[static_cast<std::size_t>(k)];
    const double saved = chiu_[u];
    chiu_[u] = saved + h;
    for (int f = 0; f < task_.numFeatures(); ++f) {
      LoopData& S = scratch_[static_cast<std::size_t>(f)];
      const LoopData& L = loops_[static_cast<std::size_t>(f)];
      if (!depends_[static_cast<std::size_t>(k)][static_cast<std::size_t>(f)]) {  // H of this loop does not move
        S.Mu = L.Mu;
        continue;
      }
      S.chif = L.chif;
      S.Jinv = L.Jinv;
      S.jinv_valid = L.jinv_valid;
      (void)makeConsistent(task_, f, robot_data_, chiu_, S);
      (void)loopJacobians(task_, f, robot_data_, S, LoopParts::UncertaintyOnly);
    }
    chiu_[u] = saved;
    linearize(scratch_, nullptr, H_plus_);
    for (Eigen::Index j = 0; j < meas_.H.rows(); ++j)
      meas_.hessian.block(j * n, k, n, 1) = (H_plus_.row(j) - meas_.H.row(j)).transpose() / h;
  }
  for (Eigen::Index j = 0; j < meas_.H.rows(); ++j) {  // symmetrise each Hessian
    auto Hj = meas_.hessian.block(j * n, 0, n, n);
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = a + 1; b < n; ++b) Hj(a, b) = Hj(b, a) = 0.5 * (Hj(a, b) + Hj(b, a));
  }
}

void Controller::correct(const Eigen::VectorXd& z, CycleStatus& st) {
  const int nz = static_cast<int>(task_.measurements.size());
  linearize(loops_, &meas_.zhat, meas_.H);
  for (int j = 0; j < nz; ++j) {
    const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
    const double zj = j < z.size() ? z[j] : std::numeric_limits<double>::quiet_NaN();
    meas_.z[j] = zj;
    // A reading is used only if its loop closed in front of the laser in the model.
    meas_.valid[j] = std::isfinite(zj) && zj >= m.min_range && zj <= m.max_range &&
                     !isFailure(loop_status_[static_cast<std::size_t>(m.feature)]);
    if (meas_.valid[j]) last_reading_[j] = t_now_;
  }
  using SO = EstimatorOptions::SecondOrder;
  const SO mode = task_.estimator.second_order;
  const bool due = mode == SO::On ||
                   (mode == SO::Auto && (estimator_->secondOrderRatio() > task_.estimator.second_order_threshold ||
                                         cycles_since_hessian_ >= task_.estimator.second_order_recheck));
  meas_.has_hessian = due && meas_.valid.any();
  if (meas_.has_hessian) {
    hessians();
    cycles_since_hessian_ = 0;
  } else {
    ++cycles_since_hessian_;
  }
  meas_.relinearized = false;
  st.estimator = estimator_->correct(meas_);
  for (std::size_t k = 0; k < est_.size(); ++k) chiu_[est_[k]] = estimator_->mean()[static_cast<Eigen::Index>(k)];
  // Iterated update while the measurement model is markedly non-linear over the uncertainty:
  // re-linearise through the loops at the new estimate and redo the update from the prior.
  if (!meas_.has_hessian || estimator_->secondOrderRatio() <= task_.estimator.second_order_threshold) return;
  for (int it = 1; it < task_.estimator.iterations && st.estimator.used > 0; ++it) {
    meas_.x_lin = estimator_->mean();
    consistency(st);
    jacobians(st, LoopParts::UncertaintyOnly);
    if (isFailure(st.worst_loop)) break;
    linearize(loops_, &meas_.zhat, meas_.H);
    hessians();
    meas_.relinearized = true;
    st.estimator = estimator_->correct(meas_);
    for (std::size_t k = 0; k < est_.size(); ++k) chiu_[est_[k]] = estimator_->mean()[static_cast<Eigen::Index>(k)];
    if ((estimator_->mean() - meas_.x_lin).cwiseAbs().maxCoeff() < 1e-10) break;
  }
}

CycleStatus Controller::step(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& z, Eigen::VectorXd& qdot) {
  CycleStatus st;
  const int n = task_.numJoints();
  if (q.size() != n || qdot.size() != n || !q.allFinite()) {
    if (qdot.size() == n) qdot.setZero();
    st.invalid_input = true;
    st.health = CycleHealth::Failed;
    return st;
  }
  const double dt = first_ ? 0.0 : t - t_prev_;
  t_now_ = t;
  if (first_) last_reading_.setConstant(t);  // the watchdog counts from the first cycle
  forwardKinematics(task_.robot, q, robot_data_);

  // Predictor, part 1 (eq. 26): warm start chi_f from the measured change of q (a finite
  // difference of encoder values) through the velocity loops; the consistency step that
  // follows absorbs any change of chi_u.
  q_now_ = q;  // the consistency step warm-starts chi_f by M_q (q - q at the last closure)
  // Uncertainty model and estimator predict: chi_u moves with its known velocity.
  if (dt > 0) chiu_.noalias() += dt * chiu_dot_;
  if (estimator_ && dt > 0) {
    estimator_->predict(dt, x_vel_);
    for (std::size_t k = 0; k < est_.size(); ++k) chiu_[est_[k]] = estimator_->mean()[static_cast<Eigen::Index>(k)];
  }

  // Predictor, part 2: consistency of chi_f with (q, chi_u). With an estimator, these
  // Jacobians serve its linearisation only (M_u); A comes from those after the update.
  // The angles of the loops closed in closed form wait for the closure after the update,
  // unless a measurement reads one of them.
  for (std::size_t k = 0; k < loops_.size(); ++k) loops_[k].closed_form_angles = !estimator_ || angles_measured_[k];
  consistency(st);
  for (LoopData& L : loops_) L.closed_form_angles = true;
  jacobians(st, estimator_ ? LoopParts::UncertaintyOnly : LoopParts::All);

  // Corrector (section V): update chi_u with the measurements, then consistency again.
  // Readings of a laser whose model loop failed are skipped; the others still update.
  if (estimator_) {
    st.estimator.loop_failed = isFailure(st.worst_loop);
    correct(z, st);
    if (batch_ && batch_->active()) {  // the start-up batch: store this cycle, work on the pass
      batch_->record(q_now_, meas_.z, meas_.valid, loops_);
      if (batch_->work() && estimator_->restart(batch_->mean(), batch_->covariance())) {
        for (std::size_t k = 0; k < est_.size(); ++k) chiu_[est_[k]] = estimator_->mean()[static_cast<Eigen::Index>(k)];
        jacobians_fresh_ = false;  // a jump of chi_u, not the update's small change
        st.estimator.startup_batch = true;
      }
    }
    consistency(st);
    jacobians(st);
  }
  if (isFailure(st.worst_loop)) {
    // Outputs and targets are still reported (chi_f of a failed loop is its last good value).
    for (int i = 0; i < task_.numConstraints(); ++i) {
      const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
      double yd_dot = 0;
      c.trajectory.evaluate(t, yd_[i], yd_dot);
      y_[i] = c.output.kind == Output::Kind::Feature
                  ? loops_[static_cast<std::size_t>(c.output.feature)].chif[c.output.coordinate]
                  : q[c.output.joint];
    }
    qdot.setZero();
    st.health = CycleHealth::Failed;
    first_ = false;
    t_prev_ = t;
    return st;
  }
  for (int i = 0; i < task_.numConstraints(); ++i) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    double yd = 0, yd_dot = 0;
    c.trajectory.evaluate(t, yd, yd_dot);
    double bu = 0;
    if (c.output.kind == Output::Kind::Feature) {
      const LoopData& L = loops_[static_cast<std::size_t>(c.output.feature)];
      y_[i] = L.chif[c.output.coordinate];
      A_.row(i) = L.Mq.row(c.output.coordinate);            // A = -C_f J_f^-1 J_q = C_f J_vkc^-1 J_q
      bu = -L.Mu.row(c.output.coordinate).dot(chiu_dot_);  // B chiudot, B = C_f J_f^-1 J_u
    } else {
      y_[i] = q[c.output.joint];
      A_.row(i).setZero();
      A_(i, c.output.joint) = 1.0;
    }
    yd_[i] = yd;
    b_[i] = yd_dot + c.gain * (yd - y_[i]) + bu;
  }
  st.solver = solver_->solve(A_, b_, qdot);

  // Joint-position limiter: no joint is driven past a limit within the next cycle.
  if (task_.runtime.limit_joint_positions && dt > 0 && st.solver.status != SolverStatus::Failed) {
    for (int i = 0; i < n; ++i) {
      const JointLimits& l = task_.robot.joints()[static_cast<std::size_t>(i)].limits;
      if (!l.bounded) continue;
      const double hi = std::max(0.0, (l.upper - q[i]) / dt), lo = std::min(0.0, (l.lower - q[i]) / dt);
      if (qdot[i] > hi || qdot[i] < lo) {
        qdot[i] = std::clamp(qdot[i], lo, hi);
        st.joint_limited = true;
      }
    }
  }
  // Watchdog: a measurement without a usable reading for too long stops the robot.
  if (estimator_ && task_.runtime.watchdog_timeout > 0)
    for (Eigen::Index j = 0; j < last_reading_.size(); ++j)
      if (t - last_reading_[j] > task_.runtime.watchdog_timeout) st.watchdog = true;

  if (st.watchdog) qdot.setZero();
  if (st.solver.status == SolverStatus::Failed || st.watchdog) st.health = CycleHealth::Failed;
  else if (st.solver.status == SolverStatus::Degraded || st.worst_loop != LoopStatus::Converged || st.laser_behind ||
           st.joint_limited)
    st.health = CycleHealth::Degraded;
  first_ = false;
  t_prev_ = t;
  return st;
}

}  // namespace itasc
