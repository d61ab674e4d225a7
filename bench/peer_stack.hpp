#pragma once
// A peer stack from Debian packages doing the work of one itasc cycle (Controller::step) of a
// laser-tracing task with estimation, e.g. examples/fig3_plane_barrel_paper_ekf.yaml:
//
//   KDL (orocos-kdl)   robot FK and Jacobians (ChainFkSolverPos_recursive, ChainJntToJacSolver);
//                      each VKC (6 virtual joints) and each object-frame chain as a KDL chain
//                      (FK + Jacobian), built from itasc's parse by tests/unit/kdl_bridge.hpp;
//   Eigen (dynamic)    J_vkc inverted (J_f^-1 = -J_vkc^-1) and the weighted damped pseudoinverse,
//                      both with Eigen::JacobiSVD<Eigen::MatrixXd>;
//   BFL (orocos-bfl)   the measurement update with BFL::ExtendedKalmanFilter, the readings' model
//                      an AnalyticConditionalGaussianAdditiveNoise returning zhat and H of the
//                      current linearisation; both readings in one batch update.
//
// The cycle, as in src/runtime/controller.cpp: robot FK; warm start chi_f += M_q dq; consistency
// (Gauss-Newton with the SVD of J_vkc); Jacobians and M_q = J_vkc^-1 J_q, M_u = J_vkc^-1 J_u;
// EKF update (zhat = chi_f z, H = rows of M_u at z, estimated columns); consistency and
// Jacobians again; A = rows of M_q, b = ydot_d + K_p (y_d - y) + B chiudot; qdot = A_W^# b with
// damping phasing in below the task's threshold; velocity-limit scaling.
//
// Scope (checked at construction, ConfigError otherwise): one priority level; no fading and
// no process noise (a plain EKF: there is no time update to do); readings are not gated; a
// failed loop fails the whole cycle (no update, qdot zero), without itasc's finer statuses.
// This is the configuration itasc runs with in the equivalence test (plainEkfTask below).

#include <memory>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>
#include <filter/extendedkalmanfilter.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <model/analyticmeasurementmodel_gaussianuncertainty.h>
#include <pdf/analyticconditionalgaussian_additivenoise.h>
#include <pdf/gaussian.h>

#include "itasc/io/task_file.hpp"
#include "itasc/runtime/controller.hpp"
#include "kdl_bridge.hpp"

namespace itasc::bench {

/// The inputs of one cycle and the state before it: what a controller saw at time t.
struct CycleState {
  double t = 0.0;
  Eigen::VectorXd q, z;        ///< joint positions and readings of the cycle
  Eigen::VectorXd mean;        ///< prior mean of the estimated chi_u
  Eigen::MatrixXd P;           ///< prior covariance
  std::vector<Vector6> chif;   ///< chi_f per feature after the previous cycle (warm start)
};

/// The task with a plain EKF: second_order Off, one iteration, no fading groups.
Task plainEkfTask(Task task);

/// Runs the simulation of `tf` (its own configuration) and records `count` states, one every
/// `stride` cycles from time `t_start` on.
std::vector<CycleState> recordStates(const TaskFile& tf, double t_start, int count, int stride);

/// An itasc controller whose next step() starts from state `s`: q0 = s.q, chi_f initial = s.chif,
/// the estimated chi_u values = s.mean, estimator reset to (s.mean, s.P); the next step is a
/// first step (no predict, dt = 0).
std::unique_ptr<Controller> itascControllerAt(const Task& task, const CycleState& s);

/// The linearised readings itasc hands its filter at state s (zhat, H, sigma, valid),
/// from itasc's loop closure at (s.q, s.mean).
LinearizedMeasurements itascLinearization(const Task& task, const CycleState& s);

namespace peer {

using MatrixWrapper::ColumnVector;
using MatrixWrapper::Matrix;
using MatrixWrapper::SymmetricMatrix;

// A primitive chain as a KDL chain with its solvers; KDL joint j is driven by coordinate
// coord[j] (a joint, chi_u or chi_f index). Not movable: the solvers refer to `chain`.
struct KdlChain {
  KDL::Chain chain;
  std::vector<int> coord;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::JntArray q;
  KDL::Jacobian J, tmp, world;

  explicit KdlChain(const PrimitiveChain& c)
      : chain(test::toKdlChain(c)), coord(coordinates(c)), fk(chain), jac(chain), q(chain.getNrOfJoints()),
        J(chain.getNrOfJoints()), tmp(chain.getNrOfJoints()), world(chain.getNrOfJoints()) {}
  static std::vector<int> coordinates(const PrimitiveChain& c) {
    std::vector<int> idx;
    for (int k = 0; k < c.size(); ++k)
      if (c[k].type != MotionType::Fixed) idx.push_back(c[k].coordinate);
    return idx;
  }
  int joints() const { return static_cast<int>(coord.size()); }
  void set(const double* c) {
    for (int j = 0; j < joints(); ++j) q(static_cast<unsigned>(j)) = c[coord[static_cast<std::size_t>(j)]];
  }
  KDL::Frame pose() {
    KDL::Frame F;
    fk.JntToCart(q, F);
    return F;
  }
  /// `world` = Jacobian of the tip in w, for a chain based at rotation R_W_B, about the tip
  /// (KDL's reference point) or, with `d`, about the point tip + d.
  void worldJacobian(const KDL::Rotation& R_W_B, const KDL::Vector* d = nullptr) {
    jac.JntToJac(q, J);
    if (!d) {
      KDL::changeBase(J, R_W_B, world);
      return;
    }
    KDL::changeBase(J, R_W_B, tmp);
    KDL::changeRefPoint(tmp, *d, world);
  }
  /// M(:, coord[j]) += sign * world(:, j)
  void addTo(Eigen::MatrixXd& M, double sign) const {
    for (int j = 0; j < joints(); ++j)
      for (int r = 0; r < 6; ++r) M(r, coord[static_cast<std::size_t>(j)]) += sign * world(static_cast<unsigned>(r), static_cast<unsigned>(j));
  }
};

// The readings z = S chi_f(q, chi_u) linearised at x_lin: zhat + H (x - x_lin) + noise.
class ReadingsPdf : public BFL::AnalyticConditionalGaussianAdditiveNoise {
 public:
  ReadingsPdf(const BFL::Gaussian& noise, int n)
      : BFL::AnalyticConditionalGaussianAdditiveNoise(noise, 1), zhat(noise.DimensionGet()),
        H(noise.DimensionGet(), n), x_lin(n) {}
  ColumnVector ExpectedValueGet() const override {
    return zhat + H * (ConditionalArgumentGet(0) - x_lin) + AdditiveNoiseMuGet();
  }
  Matrix dfGet(unsigned int i) const override {
    if (i != 0) throw std::invalid_argument("ReadingsPdf: one conditional argument (the state)");
    return H;
  }
  ColumnVector zhat;
  Matrix H;
  ColumnVector x_lin;
};

// BFL keeps PostMuSet/PostSigmaSet protected; restarting from a given prior needs them.
class PeerFilter : public BFL::ExtendedKalmanFilter {
 public:
  explicit PeerFilter(BFL::Gaussian* prior) : BFL::ExtendedKalmanFilter(prior) {}
  void setPosterior(const ColumnVector& mu, const SymmetricMatrix& P) {
    PostMuSet(mu);
    PostSigmaSet(P);
  }
};

// One VKC's loop: o1 and o2 chains (shared per object), the VKC, poses, Jacobians, SVD of J_vkc.
struct Loop {
  int link1 = -1, link2 = -1;
  KdlChain *ch1 = nullptr, *ch2 = nullptr;
  std::unique_ptr<KdlChain> vkc;
  Vector6 chif = Vector6::Zero(), e = Vector6::Zero();
  Vector6 chif_before = Vector6::Zero(), remainder = Vector6::Zero();  // the q warm start's second-order remainder
  bool remainder_valid = false;
  KDL::Frame X_W_O1, X_W_O2, X_W_O2v;
  Eigen::MatrixXd Jvkc, Jq, Ju, Mq, Mu;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd;
  bool ok = true;

  Loop(const VirtualKinematicChain& f, int l1, int l2, KdlChain* c1, KdlChain* c2, int n, int nu)
      : link1(l1), link2(l2), ch1(c1), ch2(c2), vkc(std::make_unique<KdlChain>(f.chain)), chif(f.initial),
        Jvkc(Eigen::MatrixXd::Zero(6, 6)), Jq(Eigen::MatrixXd::Zero(6, n)), Ju(Eigen::MatrixXd::Zero(6, nu)),
        Mq(Eigen::MatrixXd::Zero(6, n)), Mu(Eigen::MatrixXd::Zero(6, nu)),
        svd(6, 6, Eigen::ComputeFullU | Eigen::ComputeFullV) {}
};

}  // namespace peer

class PeerStack {
 public:
  /// Configuration: KDL chains and solvers, SVD workspaces, the BFL filter and one measurement
  /// model per number of readings. Throws ConfigError outside the scope above.
  explicit PeerStack(const Task& task);
  ~PeerStack();
  PeerStack(const PeerStack&) = delete;
  PeerStack& operator=(const PeerStack&) = delete;

  /// Restarts from state s (prior and chi_f warm start); the next cycle is a first cycle.
  void reset(const CycleState& s);

  /// One cycle at time t. Returns false (qdot zero) if a loop failed or the result is not finite.
  bool cycle(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& z, Eigen::VectorXd& qdot);

  // The components of a cycle, for the component benchmarks.
  /// Robot FK and Jacobians, then per loop: poses, J_vkc, J_q, J_u, M_q, M_u at the current
  /// (chi_u, chi_f); no consistency iterations. Returns false if a J_vkc is singular.
  bool kinematics(const Eigen::VectorXd& q);
  /// qdot = A_W^# b by the weighted damped pseudoinverse and velocity-limit scaling (the cycle
  /// first fills A and b from the loops). Returns false (qdot zero) if not finite.
  bool solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& qdot);
  /// BFL measurement update with the rows of m marked valid (zhat, H from m, prior = current).
  void estimatorStep(const LinearizedMeasurements& m);
  /// Sets the filter's posterior (the prior of the next update) and chi_u accordingly.
  void setEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);

  const Eigen::VectorXd& mean() const { return mean_; }
  Eigen::MatrixXd covariance() const;
  const Eigen::VectorXd& chiu() const { return chiu_; }
  const Vector6& chif(int feature) const { return loops_[static_cast<std::size_t>(feature)].chif; }
  const Eigen::MatrixXd& Mq(int feature) const { return loops_[static_cast<std::size_t>(feature)].Mq; }
  const Eigen::MatrixXd& Mu(int feature) const { return loops_[static_cast<std::size_t>(feature)].Mu; }
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }
  int readingsUsed() const { return used_; }  ///< readings used by the last update

 private:
  void robotKinematics(const Eigen::VectorXd& q);
  void poses(peer::Loop& L);
  void vkcJacobian(peer::Loop& L);
  bool consistency(peer::Loop& L);
  bool jacobians(peer::Loop& L, bool with_q = true);
  void assemble(double t, const Eigen::VectorXd& q);  // A, b from the loops (eq. 21-22)
  void correct(const Eigen::VectorXd& z);  // zhat, H from the loops, then update()
  void update();  // BFL update with the rows of (zin_, zhat_, H_, sigma_) marked in valid_
  bool wellConditioned(const Eigen::JacobiSVD<Eigen::MatrixXd>& s) const;

  Task task_;
  int n_ = 0, nu_ = 0, nz_ = 0;
  std::vector<int> est_;
  peer::KdlChain robot_;
  std::vector<std::unique_ptr<peer::KdlChain>> objects_;
  std::vector<peer::Loop> loops_;
  std::vector<KDL::Frame> F_link_;     // [link + 1]: X_W_L (identity for the base)
  std::vector<KDL::Jacobian> J_link_;  // [link + 1]: robot Jacobian of link L about its origin, in w
  std::vector<int> links_;             // the links objects hang on (>= 0)
  KDL::Jacobian Jtmp_;
  // solver
  Eigen::MatrixXd A_, Ahat_;
  Eigen::VectorXd b_, bhat_, sw_, inv_sqrt_wq_, vmax_, utb_, x_, chiu_, q_prev_, dq_, dq_last_, chiu_before_, dchiu_;
  Eigen::JacobiSVD<Eigen::MatrixXd> svdA_;
  // estimator
  std::unique_ptr<BFL::Gaussian> prior_;
  std::unique_ptr<peer::PeerFilter> filter_;
  std::vector<std::unique_ptr<peer::ReadingsPdf>> pdfs_;  // [k - 1]: k readings
  std::vector<std::unique_ptr<BFL::AnalyticMeasurementModelGaussianUncertainty>> models_;
  std::vector<peer::ColumnVector> zb_;
  std::vector<peer::SymmetricMatrix> noise_;
  Eigen::VectorXd mean_, zhat_, sigma_, zin_;
  Eigen::MatrixXd H_;
  Eigen::VectorXi valid_;
  std::vector<int> rows_;
  int used_ = 0;
  bool first_ = true;
};

}  // namespace itasc::bench
