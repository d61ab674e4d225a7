#include "itasc/runtime/loop_set.hpp"

#include <string>

#include "itasc/error.hpp"

namespace itasc {

namespace {
constexpr int kInitialIterations = 100;  // a first closure from the features' initial guesses
}

LoopSet::LoopSet(const Task& task, const std::vector<std::uint8_t>& constrained, const std::vector<std::uint8_t>& measured)
    : task_(task) {
  const std::size_t nf = static_cast<std::size_t>(task_.numFeatures());
  for (int f = 0; f < task_.numFeatures(); ++f) {
    loops_.emplace_back(task_, f);
    LoopData& L = loops_.back();
    all_closed_form_ = all_closed_form_ && L.closed_form;
    angles_read_.push_back((measured[static_cast<std::size_t>(f)] &
                            closedFormAngleCoordinates(task_.features[static_cast<std::size_t>(f)])) != 0);
    if (L.closed_form) {  // no warm start: only the rows that are read
      L.m_rows = constrained[static_cast<std::size_t>(f)];
      L.h_rows = measured[static_cast<std::size_t>(f)];
    }
  }
  status_.assign(nf, LoopStatus::Converged);
  chif_unwarmed_.assign(nf, Vector6::Zero());
  q_remainder_.assign(nf, Vector6::Zero());
  q_remainder_valid_.assign(nf, 0);
  mu_valid_.assign(nf, 0);
  mq_valid_.assign(nf, 0);
  chiu_consistent_ = task_.uncertaintyValues();
  dchiu_ = Eigen::VectorXd::Zero(task_.numUncertain());
  q_consistent_ = task_.q0;
  dq_.setZero(task_.numJoints());
  dq_last_.setZero(task_.numJoints());
}

void LoopSet::closeInitial(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu) {
  for (int f = 0; f < task_.numFeatures(); ++f) {
    LoopData& L = loops_[static_cast<std::size_t>(f)];
    const VirtualKinematicChain& fe = task_.features[static_cast<std::size_t>(f)];
    const LoopStatus s = makeConsistent(task_, f, robot, chiu, L, kInitialIterations);
    if (s != LoopStatus::Converged && s != LoopStatus::NearSingular)
      throw ConfigError("feature '" + fe.name + "': the position loop does not close at q0 (" + toString(s) +
                        "): check the objects' poses, q0 and the feature's initial values");
    if (const std::string problem = physicalProblem(fe, L.chif); !problem.empty())
      throw ConfigError("feature '" + fe.name + "': at q0 " + problem);
  }
  q_consistent_ = q;
}

bool LoopSet::closeFromInitialGuesses(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu) {
  std::vector<Vector6> initial;
  for (const VirtualKinematicChain& fe : task_.features) initial.push_back(fe.initial);
  return closeFrom(initial, robot, q, chiu);
}

bool LoopSet::closeFrom(const std::vector<Vector6>& chif, const RobotData& robot, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& chiu) {
  bool closed = true;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    LoopData& L = loops_[static_cast<std::size_t>(f)];
    const VirtualKinematicChain& fe = task_.features[static_cast<std::size_t>(f)];
    L.chif = chif[static_cast<std::size_t>(f)];
    const LoopStatus s = makeConsistent(task_, f, robot, chiu, L, kInitialIterations);
    closed = closed && closedPhysically(fe, s, L.chif);
  }
  q_consistent_ = q;
  chiu_consistent_ = chiu;
  uncertainty_fresh_ = false;
  mq_valid_.assign(loops_.size(), 0);  // M_q, M_u were of other chi_f
  q_remainder_valid_.assign(loops_.size(), 0);
  return closed;
}

void LoopSet::deferUnreadAngles(bool defer) {
  for (std::size_t k = 0; k < loops_.size(); ++k) loops_[k].closed_form_angles = !defer || angles_read_[k];
}

void LoopSet::closeOne(std::size_t k, const RobotData& robot, const Eigen::VectorXd& chiu, bool move_q, bool move_u,
                       CycleStatus& st) {
  const int f = static_cast<int>(k);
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
  LoopStatus s = makeConsistent(task_, f, robot, chiu, L);
  if (warmed && isFailure(s)) {
    L.chif = chif_unwarmed_[k];
    s = makeConsistent(task_, f, robot, chiu, L);
  }
  if (move_q && !move_u) {  // the remainder of this q-only warm start, for the next one
    const bool ok = warmed && !isFailure(s);
    if (ok) q_remainder_[k] = L.chif - chif_unwarmed_[k] - dchif_q_;
    q_remainder_valid_[k] = ok;
  }
  status_[k] = s;
  st.noteLoop(s, f);
}

void LoopSet::consistency(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu,
                          CycleStatus& st) {
  if (all_closed_form_) {  // every loop in closed form: no warm start to prepare
    for (int f = 0; f < task_.numFeatures(); ++f) {
      const LoopStatus s = makeConsistent(task_, f, robot, chiu, loops_[static_cast<std::size_t>(f)]);
      status_[static_cast<std::size_t>(f)] = s;
      st.noteLoop(s, f);
    }
    uncertainty_fresh_ = false;
    return;
  }
  dq_ = q - q_consistent_;
  const bool move_q = dq_.cwiseAbs().maxCoeff() > 0;
  bool move_u = false;
  if (uncertainty_fresh_ && chiu.size() > 0) {
    dchiu_ = chiu - chiu_consistent_;
    move_u = dchiu_.allFinite() && dchiu_.cwiseAbs().maxCoeff() > 0;
  }
  for (std::size_t k = 0; k < loops_.size(); ++k) closeOne(k, robot, chiu, move_q, move_u, st);
  if (move_q && !move_u) dq_last_ = dq_;
  q_consistent_ = q;
  chiu_consistent_ = chiu;
  uncertainty_fresh_ = false;
}

void LoopSet::jacobians(const RobotData& robot, CycleStatus& st, LoopParts parts) {
  st.behind_sensor = false;
  uncertainty_fresh_ = true;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t k = static_cast<std::size_t>(f);
    const LoopStatus s = loopJacobians(task_, f, robot, loops_[k], parts);
    mu_valid_[k] = !isFailure(s);  // M_u updated and finite
    if (parts == LoopParts::All) mq_valid_[k] = !isFailure(s);
    st.noteLoop(s, f);
    if (spotBehindSensor(task_.features[k], loops_[k].chif)) st.behind_sensor = true;
  }
}

}  // namespace itasc
