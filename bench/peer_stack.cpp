// The peer stack of peer_stack.hpp: KDL for the kinematics, dynamic-size Eigen SVDs for J_f^-1
// and the pseudoinverse, BFL's ExtendedKalmanFilter for the estimate. Written as a user of these
// libraries would write it: workspaces allocated once, the libraries' own interfaces per cycle.
#include "peer_stack.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "itasc/error.hpp"
#include "itasc/sim/simulator.hpp"

namespace itasc::bench {

using peer::ColumnVector;
using peer::Loop;
using peer::SymmetricMatrix;

PeerStack::PeerStack(const Task& t)
    : task_(t), n_(t.numJoints()), nu_(t.numUncertain()), nz_(static_cast<int>(t.measurements.size())),
      est_(t.estimatedIndices()), robot_(t.robot.chain()), Jtmp_(static_cast<unsigned>(t.numJoints())),
      svdA_(t.numConstraints(), t.numJoints(), Eigen::ComputeThinU | Eigen::ComputeThinV) {
  const int m = task_.numConstraints();
  if (m == 0) throw ConfigError("peer stack: the task has no constraints");
  for (const Constraint& c : task_.constraints)
    if (c.priority != task_.constraints[0].priority) throw ConfigError("peer stack: one priority level only");
  for (const UncertaintyCoordinate& u : task_.uncertainty) {
    if (u.model != UncertaintyModel::Constant) throw ConfigError("peer stack: constant uncertainty coordinates only");
    if (u.estimated && task_.fadingFactor(u.fading_group) != 1.0) throw ConfigError("peer stack: no fading");
  }
  for (const ObjectFrame& o : task_.objects) {
    objects_.push_back(std::make_unique<peer::KdlChain>(o.chain));
    if (o.link >= 0 && std::find(links_.begin(), links_.end(), o.link) == links_.end()) links_.push_back(o.link);
  }
  F_link_.assign(static_cast<std::size_t>(task_.robot.chain().size()) + 1, KDL::Frame::Identity());
  J_link_.assign(F_link_.size(), KDL::Jacobian(static_cast<unsigned>(n_)));
  loops_.reserve(task_.features.size());
  for (const VirtualKinematicChain& f : task_.features) {
    const std::size_t o1 = static_cast<std::size_t>(f.o1), o2 = static_cast<std::size_t>(f.o2);
    loops_.emplace_back(f, task_.objects[o1].link, task_.objects[o2].link, objects_[o1].get(), objects_[o2].get(), n_, nu_);
  }
  A_.setZero(m, n_);
  Ahat_.setZero(m, n_);
  b_.setZero(m);
  bhat_.setZero(m);
  sw_.resize(m);
  for (int i = 0; i < m; ++i) sw_[i] = std::sqrt(task_.constraints[static_cast<std::size_t>(i)].weight);
  inv_sqrt_wq_ = task_.joint_weights.cwiseSqrt().cwiseInverse();
  vmax_.resize(n_);
  for (int i = 0; i < n_; ++i)
    vmax_[i] = task_.robot.joints()[static_cast<std::size_t>(i)].limits.velocity * task_.solver.velocity_limit_factor;
  utb_.setZero(std::min(m, n_));
  x_.setZero(n_);
  dq_.setZero(n_);
  dq_last_.setZero(n_);
  q_prev_ = task_.q0;
  chiu_ = task_.uncertaintyValues();
  chiu_before_ = chiu_;
  dchiu_ = chiu_;

  const int ne = static_cast<int>(est_.size());
  if (ne == 0) return;
  mean_.resize(ne);
  ColumnVector mu(ne);
  SymmetricMatrix P0(ne);
  P0 = 0.0;
  for (int k = 0; k < ne; ++k) {
    const UncertaintyCoordinate& u = task_.uncertainty[static_cast<std::size_t>(est_[static_cast<std::size_t>(k)])];
    mean_[k] = mu(static_cast<unsigned>(k + 1)) = u.value;
    P0(static_cast<unsigned>(k + 1), static_cast<unsigned>(k + 1)) = u.sigma * u.sigma;
  }
  prior_ = std::make_unique<BFL::Gaussian>(mu, P0);
  filter_ = std::make_unique<peer::PeerFilter>(prior_.get());
  std::vector<unsigned int> dims;
  for (int k = 1; k <= nz_; ++k) {
    ColumnVector zero(k);
    zero = 0.0;
    SymmetricMatrix R(k);
    R = 0.0;
    for (int i = 1; i <= k; ++i) R(static_cast<unsigned>(i), static_cast<unsigned>(i)) = 1.0;
    pdfs_.push_back(std::make_unique<peer::ReadingsPdf>(BFL::Gaussian(zero, R), ne));
    models_.push_back(std::make_unique<BFL::AnalyticMeasurementModelGaussianUncertainty>(pdfs_.back().get()));
    zb_.emplace_back(k);
    noise_.emplace_back(R);
    dims.push_back(static_cast<unsigned>(k));
  }
  filter_->AllocateMeasModel(dims);
  filter_->AllocateMeasModelExt(dims);
  zhat_.setZero(nz_);
  zin_.setZero(nz_);
  sigma_.resize(nz_);
  for (int j = 0; j < nz_; ++j) sigma_[j] = task_.measurements[static_cast<std::size_t>(j)].sigma;
  H_.setZero(nz_, ne);
  valid_.setZero(nz_);
  rows_.reserve(static_cast<std::size_t>(nz_));
}

void PeerStack::robotKinematics(const Eigen::VectorXd& q) {
  for (int j = 0; j < n_; ++j) robot_.q(static_cast<unsigned>(j)) = q[j];
  for (int l : links_) {  // segment l + 1 of the KDL chain ends in link l (kdl_bridge: one segment per primitive)
    robot_.fk.JntToCart(robot_.q, F_link_[static_cast<std::size_t>(l) + 1], l + 1);
    robot_.jac.JntToJac(robot_.q, J_link_[static_cast<std::size_t>(l) + 1], l + 1);
  }
}

void PeerStack::poses(Loop& L) {
  L.ch1->set(chiu_.data());
  L.ch2->set(chiu_.data());
  L.vkc->set(L.chif.data());
  L.X_W_O1 = F_link_[static_cast<std::size_t>(L.link1 + 1)] * L.ch1->pose();
  L.X_W_O2 = F_link_[static_cast<std::size_t>(L.link2 + 1)] * L.ch2->pose();
  L.X_W_O2v = L.X_W_O1 * L.vkc->pose();
  // e = [p_robot - p_vkc; rotation vector of R_robot R_vkc^T], in w. Not KDL::diff: its rotation
  // part (Rotation::GetRot) returns 0 below 1e-6 rad and loses precision near 0 (acos), so
  // Gauss-Newton on it stops up to ~1e-6 rad from closure; Eigen's AngleAxis (via a quaternion)
  // is accurate there.
  const KDL::Rotation Re = L.X_W_O2.M * L.X_W_O2v.M.Inverse();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = Re(r, c);
  const Eigen::AngleAxisd aa(R);
  const KDL::Vector dp = L.X_W_O2.p - L.X_W_O2v.p;
  L.e << dp.x(), dp.y(), dp.z(), aa.angle() * aa.axis();
}

void PeerStack::vkcJacobian(Loop& L) {
  L.vkc->worldJacobian(L.X_W_O1.M);  // KDL: about the tip o2, in o1; rotated to w
  L.Jvkc.setZero();
  L.vkc->addTo(L.Jvkc, 1.0);
}

bool PeerStack::consistency(Loop& L) {
  const ConsistencyOptions& opt = task_.consistency;
  const Vector6 start = L.chif;
  poses(L);
  double residual = L.e.cwiseAbs().maxCoeff();
  for (int it = 0; it < opt.max_iterations && residual > opt.tolerance; ++it) {
    vkcJacobian(L);
    L.svd.compute(L.Jvkc);
    if (!wellConditioned(L.svd)) break;
    L.chif += L.svd.solve(L.e);  // Gauss-Newton: J_vkc dchif = e
    poses(L);
    residual = L.e.cwiseAbs().maxCoeff();
  }
  L.ok = std::isfinite(residual) && residual <= opt.no_solution_residual;
  if (!L.ok) {
    L.chif = start;
    poses(L);
  }
  return L.ok;
}

bool PeerStack::jacobians(Loop& L, bool with_q) {
  vkcJacobian(L);
  L.svd.compute(L.Jvkc);
  const KDL::Vector& p = L.X_W_O2v.p;
  if (with_q) L.Jq.setZero();  // J_q = J_L2(p) - J_L1(p)
  for (const auto& [link, sign] : {std::pair{L.link2, 1.0}, std::pair{L.link1, -1.0}}) {
    if (!with_q || link < 0) continue;  // M_q is not wanted, or the link is the base
    const std::size_t i = static_cast<std::size_t>(link) + 1;
    KDL::changeRefPoint(J_link_[i], p - F_link_[i].p, Jtmp_);
    for (int c = 0; c < n_; ++c)
      for (int r = 0; r < 6; ++r) L.Jq(r, c) += sign * Jtmp_(static_cast<unsigned>(r), static_cast<unsigned>(c));
  }
  L.Ju.setZero();  // J_u = J_mount2(p) - J_mount1(p)
  if (L.ch2->joints() > 0) {
    const KDL::Vector d = p - L.X_W_O2.p;
    L.ch2->worldJacobian(F_link_[static_cast<std::size_t>(L.link2 + 1)].M, &d);
    L.ch2->addTo(L.Ju, 1.0);
  }
  if (L.ch1->joints() > 0) {
    const KDL::Vector d = p - L.X_W_O1.p;
    L.ch1->worldJacobian(F_link_[static_cast<std::size_t>(L.link1 + 1)].M, &d);
    L.ch1->addTo(L.Ju, -1.0);
  }
  if (!wellConditioned(L.svd)) return L.ok = false;
  if (with_q) L.Mq = L.svd.solve(L.Jq);  // M = J_vkc^-1 J = -J_f^-1 J
  L.Mu = L.svd.solve(L.Ju);
  return L.ok = L.Mq.allFinite() && L.Mu.allFinite();
}

void PeerStack::update() {
  rows_.clear();
  for (int j = 0; j < nz_; ++j)
    if (valid_[j]) rows_.push_back(j);
  used_ = static_cast<int>(rows_.size());
  if (used_ == 0) return;
  const int ne = static_cast<int>(est_.size());
  const std::size_t d = static_cast<std::size_t>(used_ - 1);
  peer::ReadingsPdf& pdf = *pdfs_[d];
  for (int r = 0; r < used_; ++r) {
    const int j = rows_[static_cast<std::size_t>(r)];
    const unsigned br = static_cast<unsigned>(r + 1);
    pdf.zhat(br) = zhat_[j];
    for (int k = 0; k < ne; ++k) pdf.H(br, static_cast<unsigned>(k + 1)) = H_(j, k);
    noise_[d](br, br) = sigma_[j] * sigma_[j];
    zb_[d](br) = zin_[j];
  }
  for (int k = 0; k < ne; ++k) pdf.x_lin(static_cast<unsigned>(k + 1)) = mean_[k];
  pdf.AdditiveNoiseSigmaSet(noise_[d]);
  filter_->Update(models_[d].get(), zb_[d]);
  const ColumnVector mu = filter_->PostGet()->ExpectedValueGet();
  for (int k = 0; k < ne; ++k) chiu_[est_[static_cast<std::size_t>(k)]] = mean_[k] = mu(static_cast<unsigned>(k + 1));
}

void PeerStack::correct(const Eigen::VectorXd& z) {
  for (int j = 0; j < nz_; ++j) {  // zhat = S chi_f, H = S J_vkc^-1 J_u on the estimated columns
    const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
    const Loop& L = loops_[static_cast<std::size_t>(m.feature)];
    zhat_[j] = L.chif[m.coordinate];
    for (std::size_t k = 0; k < est_.size(); ++k) H_(j, static_cast<Eigen::Index>(k)) = L.Mu(m.coordinate, est_[k]);
    zin_[j] = j < z.size() ? z[j] : std::nan("");
    valid_[j] = std::isfinite(zin_[j]) && zin_[j] >= m.min_range && zin_[j] <= m.max_range && L.ok;
  }
  update();
}

void PeerStack::assemble(double t, const Eigen::VectorXd& q) {
  const int m = task_.numConstraints();
  for (int i = 0; i < m; ++i) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    double yd = 0, yd_dot = 0, y = 0;
    c.trajectory.evaluate(t, yd, yd_dot);
    if (c.output.kind == Output::Kind::Feature) {
      const Loop& L = loops_[static_cast<std::size_t>(c.output.feature)];
      y = L.chif[c.output.coordinate];
      A_.row(i) = L.Mq.row(c.output.coordinate);  // A = -C_f J_f^-1 J_q
    } else {
      y = q[c.output.joint];
      A_.row(i).setZero();
      A_(i, c.output.joint) = 1.0;
    }
    b_[i] = yd_dot + c.gain * (yd - y);
  }
}

bool PeerStack::solve(const Eigen::MatrixXd& Am, const Eigen::VectorXd& bm, Eigen::VectorXd& qdot) {
  // Weighted: A^ = W_y^1/2 A W_q^-1/2, x = W_q^1/2 qdot; x = sum_i v_i s_i / (s_i^2 + lambda^2) u_i^T b^,
  // lambda^2 = max_damping^2 (1 - (sigma_min / threshold)^2) below the threshold, else 0.
  Ahat_ = sw_.asDiagonal() * Am * inv_sqrt_wq_.asDiagonal();
  bhat_ = sw_.cwiseProduct(bm);
  svdA_.compute(Ahat_);
  const auto& s = svdA_.singularValues();
  const double eps = task_.solver.damping_threshold, smin = s[s.size() - 1];
  double lambda2 = 0.0;
  if (smin < eps) lambda2 = task_.solver.max_damping * task_.solver.max_damping * (1.0 - (smin / eps) * (smin / eps));
  utb_ = svdA_.matrixU().transpose() * bhat_;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    utb_[i] = s[i] > task_.solver.rank_tolerance ? utb_[i] * s[i] / (s[i] * s[i] + lambda2) : 0.0;
  x_ = svdA_.matrixV() * utb_;
  qdot = inv_sqrt_wq_.cwiseProduct(x_);
  double scale = 1.0;
  for (int i = 0; i < qdot.size(); ++i)
    if (std::abs(qdot[i]) > vmax_[i]) scale = std::min(scale, vmax_[i] / std::abs(qdot[i]));
  qdot *= scale;
  if (qdot.allFinite()) return true;
  qdot.setZero();
  return false;
}

PeerStack::~PeerStack() = default;

bool PeerStack::wellConditioned(const Eigen::JacobiSVD<Eigen::MatrixXd>& s) const {
  const auto& sv = s.singularValues();
  return sv.allFinite() && sv[sv.size() - 1] > task_.consistency.singular_rcond * sv[0];
}

void PeerStack::reset(const CycleState& s) {
  for (std::size_t f = 0; f < loops_.size(); ++f) {
    loops_[f].chif = s.chif[f];
    loops_[f].remainder_valid = false;
  }
  if (filter_) setEstimate(s.mean, s.P);
  first_ = true;
}

void PeerStack::setEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  const int ne = static_cast<int>(mean.size());
  ColumnVector mu(ne);
  SymmetricMatrix P(ne);
  for (int r = 0; r < ne; ++r) {
    mu(static_cast<unsigned>(r + 1)) = mean[r];
    for (int c = 0; c <= r; ++c) P(static_cast<unsigned>(r + 1), static_cast<unsigned>(c + 1)) = covariance(r, c);
  }
  filter_->setPosterior(mu, P);
  mean_ = mean;
  for (int k = 0; k < ne; ++k) chiu_[est_[static_cast<std::size_t>(k)]] = mean[k];
}

bool PeerStack::kinematics(const Eigen::VectorXd& q) {
  robotKinematics(q);
  bool ok = true;
  for (Loop& L : loops_) {
    poses(L);
    ok = jacobians(L) && ok;
  }
  return ok;
}

void PeerStack::estimatorStep(const LinearizedMeasurements& m) {
  zin_ = m.z;
  zhat_ = m.zhat;
  H_ = m.H;
  sigma_ = m.sigma;
  valid_ = m.valid;
  update();
}

bool PeerStack::cycle(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& z, Eigen::VectorXd& qdot) {
  if (q.size() != n_ || qdot.size() != n_ || !q.allFinite()) {
    qdot.setZero();
    return false;
  }
  robotKinematics(q);
  bool warm = false;
  double a = 0.0;  // as itasc: the last remainder, scaled by (dq / dq_last)^2, for a similar motion
  if (!first_) {  // warm start: chi_f += M_q dq (eq. 20)
    dq_ = q - q_prev_;
    const double d2 = dq_last_.squaredNorm();
    a = d2 > 0 ? dq_.dot(dq_last_) / d2 : 0.0;
    for (Loop& L : loops_) {
      L.chif_before = L.chif;
      L.chif += L.Mq * dq_;
      if (L.remainder_valid && a > 0.5 && a < 2.0) L.chif += (a * a) * L.remainder;
    }
    warm = true;
  }
  first_ = false;
  q_prev_ = q;
  bool ok = true;
  for (Loop& L : loops_) {
    const bool closed = consistency(L);
    if (warm) {
      L.remainder_valid = closed;
      if (closed) L.remainder = L.chif - L.chif_before - L.Mq * dq_;
    }
    ok = closed && jacobians(L, !filter_) && ok;  // as itasc: M_q after the update
  }
  if (warm) dq_last_ = dq_;
  if (ok && filter_) {
    chiu_before_ = chiu_;
    correct(z);
    dchiu_ = chiu_ - chiu_before_;
    // Warm start (eq. 20) as itasc's after the update (before it, chi_u of the benchmark's
    // constant coordinates does not move, so itasc's first warm start adds nothing).
    for (Loop& L : loops_) L.chif.noalias() += L.Mu * dchiu_;
    for (Loop& L : loops_) ok = consistency(L) && jacobians(L) && ok;
  }
  if (!ok) {
    qdot.setZero();
    return false;
  }
  assemble(t, q);
  return solve(A_, b_, qdot);
}

Eigen::MatrixXd PeerStack::covariance() const {
  const SymmetricMatrix P = filter_->PostGet()->CovarianceGet();
  const int ne = static_cast<int>(P.rows());
  Eigen::MatrixXd out(ne, ne);
  for (int r = 0; r < ne; ++r)
    for (int c = 0; c < ne; ++c) out(r, c) = P(static_cast<unsigned>(r + 1), static_cast<unsigned>(c + 1));
  return out;
}

// --- itasc side and recorded states ----------------------------------------------------------

Task plainEkfTask(Task task) {
  task.estimator.second_order = EstimatorOptions::SecondOrder::Off;
  task.estimator.iterations = 1;
  task.fading_groups.clear();
  return task;
}

std::vector<CycleState> recordStates(const TaskFile& tf, double t_start, int count, int stride) {
  SimulationOptions opt = tf.simulation;
  const long k0 = std::max(1L, std::lround(t_start / opt.dt));
  opt.duration = static_cast<double>(k0 + static_cast<long>(count - 1) * stride) * opt.dt;
  Simulator sim(tf.task, opt);
  const Controller& c = sim.controller();
  if (!c.estimator()) throw ConfigError("recordStates: the task estimates nothing");
  CycleState pre;  // the state after the previous cycle
  std::vector<CycleState> out;
  long k = 0;
  sim.run([&](const StepRecord& r) {
    if (k >= k0 && (k - k0) % stride == 0 && static_cast<int>(out.size()) < count) {
      CycleState s = pre;
      s.t = r.t;
      s.q = *r.q_meas;
      s.z = *r.z;
      out.push_back(std::move(s));
    }
    pre.mean = c.estimator()->mean();
    pre.P = c.estimator()->covariance();
    pre.chif.clear();
    for (int f = 0; f < c.task().numFeatures(); ++f) pre.chif.push_back(c.chif(f));
    ++k;
  });
  return out;
}

std::unique_ptr<Controller> itascControllerAt(const Task& task, const CycleState& s) {
  Task t = task;
  t.q0 = s.q;
  for (std::size_t f = 0; f < t.features.size(); ++f) t.features[f].initial = s.chif[f];
  const std::vector<int> est = t.estimatedIndices();  // the model's chi_u at construction: the mean
  for (std::size_t k = 0; k < est.size(); ++k)
    t.uncertainty[static_cast<std::size_t>(est[k])].value = s.mean[static_cast<Eigen::Index>(k)];
  auto c = std::make_unique<Controller>(t);
  c->resetEstimate(s.mean, s.P);
  return c;
}

LinearizedMeasurements itascLinearization(const Task& task, const CycleState& s) {
  RobotData rd(task.robot);
  forwardKinematics(task.robot, s.q, rd);
  const std::vector<int> est = task.estimatedIndices();
  Eigen::VectorXd chiu = task.uncertaintyValues();
  for (std::size_t k = 0; k < est.size(); ++k) chiu[est[k]] = s.mean[static_cast<Eigen::Index>(k)];
  std::vector<LoopData> loops;
  std::vector<bool> ok;
  for (int f = 0; f < task.numFeatures(); ++f) {
    loops.emplace_back(task, f);
    loops.back().chif = s.chif[static_cast<std::size_t>(f)];
    const LoopStatus a = makeConsistent(task, f, rd, chiu, loops.back());
    const LoopStatus b = loopJacobians(task, f, rd, loops.back());
    ok.push_back(!isFailure(a) && !isFailure(b));
  }
  const int nz = static_cast<int>(task.measurements.size());
  LinearizedMeasurements m;
  m.resize(nz, static_cast<int>(est.size()));
  for (int j = 0; j < nz; ++j) {
    const Measurement& me = task.measurements[static_cast<std::size_t>(j)];
    const LoopData& L = loops[static_cast<std::size_t>(me.feature)];
    m.z[j] = s.z[j];
    m.zhat[j] = L.chif[me.coordinate];
    for (std::size_t k = 0; k < est.size(); ++k) m.H(j, static_cast<Eigen::Index>(k)) = L.Mu(me.coordinate, est[k]);
    m.sigma[j] = me.sigma;
    m.valid[j] = std::isfinite(s.z[j]) && s.z[j] >= me.min_range && s.z[j] <= me.max_range &&
                 ok[static_cast<std::size_t>(me.feature)];
  }
  return m;
}

}  // namespace itasc::bench
