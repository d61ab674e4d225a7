// One control cycle of examples/fig3_plane_barrel_paper_ekf.yaml: itasc's Controller::step against the
// peer stack (KDL + dynamic-size Eigen SVD + BFL's EKF, bench/peer_stack.hpp), and its parts.
//
// Both stacks run the same task, configured as a plain EKF (second_order off, one iteration,
// no fading: plainEkfTask), on the same inputs: kStates consecutive cycles recorded along a run
// of fig3 (as shipped) from t = 2 s, when the filter is in its linear regime. The cycle
// benchmarks replay them in order (each stack keeps its own warm starts and estimate) and
// restart both stacks from the first recorded state, outside the timing, every kStates cycles.
//
//   Cycle          the whole cycle (q, z) -> qdot, estimate updated
//   Cycle_ukf      itasc's cycle with estimator.type ukf (itasc only)
//   Cycle_particle itasc's cycle with estimator.type particle, 1000 particles (itasc only)
//   Cycle_smoother itasc's cycle with estimator.type smoother, the options of
//                  examples/fig3_plane_barrel_smoother.yaml (window 50 cycles, 2 passes; itasc only)
//   Kinematics     robot FK + Jacobians, loop poses, J_q, J_u, J_vkc and M = J_vkc^-1 [J_q J_u]
//                  per VKC, at fixed (chi_u, chi_f) (itasc: loopPoses + loopJacobians)
//   Solve          qdot from A, b (itasc: VelocitySolver::solve; peer: JacobiSVD pseudoinverse)
//   EstimatorStep  measurement update with both readings from a given prior (each iteration
//                  restores the prior: itasc reset(), which also runs a 5x5 Cholesky; BFL
//                  PostMuSet/PostSigmaSet, from Eigen to BFL's matrices)
//   ControlStep    one Controller::step of examples/laser_tracing_known.yaml (no estimation)
#include "bench_util.hpp"
#include "peer_stack.hpp"

namespace itasc::bench {
namespace {

constexpr int kStates = 500;

struct Fig3 {
  TaskFile shipped;
  Task plain;
  Task plain_ukf;  // plain with estimator.type ukf
  Task plain_particle;  // plain with estimator.type particle, 1000 particles
  Task plain_smoother;  // plain with the smoother example's estimator (window 50, 2 passes)
  std::vector<CycleState> states;
  std::vector<LinearizedMeasurements> lin;  // itasc's linearisation at each state
  std::vector<Eigen::MatrixXd> A;           // A and b of itasc's cycle at each state
  std::vector<Eigen::VectorXd> b;
  std::vector<Eigen::VectorXd> chiu;        // chi_u with the prior mean, per state
};

const Fig3& fig3() {
  static const Fig3 f = [] {
    Fig3 d;
    d.shipped = loadTaskFile(std::string(ITASC_SOURCE_DIR) + "/examples/fig3_plane_barrel_paper_ekf.yaml");
    d.plain = plainEkfTask(d.shipped.task);
    d.plain_ukf = d.plain;
    d.plain_ukf.estimator.type = EstimatorOptions::Type::Ukf;
    d.plain_particle = d.plain;
    d.plain_particle.estimator.type = EstimatorOptions::Type::Particle;
    d.plain_particle.estimator.particles = 1000;
    d.plain_smoother = d.plain;
    d.plain_smoother.estimator =
        loadTaskFile(std::string(ITASC_SOURCE_DIR) + "/examples/fig3_plane_barrel_smoother.yaml").task.estimator;
    d.states = recordStates(d.shipped, 2.0, kStates, 1);
    auto c = itascControllerAt(d.plain, d.states[0]);
    Eigen::VectorXd qdot(d.plain.numJoints());
    const std::vector<int> est = d.plain.estimatedIndices();
    for (const CycleState& s : d.states) {
      d.lin.push_back(itascLinearization(d.plain, s));
      (void)c->step(s.t, s.q, s.z, qdot);
      d.A.push_back(c->A());
      d.b.push_back(c->b());
      Eigen::VectorXd chiu = d.plain.uncertaintyValues();
      for (std::size_t k = 0; k < est.size(); ++k) chiu[est[k]] = s.mean[static_cast<Eigen::Index>(k)];
      d.chiu.push_back(chiu);
    }
    return d;
  }();
  return f;
}

/// The recorded fig3 cycles stepped through a Controller of `task` (restarted from the first
/// recorded state, outside the timing, after the last one).
void runCycles(benchmark::State& state, const Fig3& f, const Task& task, const char* name) {
  auto c = itascControllerAt(task, f.states[0]);
  Eigen::VectorXd qdot(task.numJoints());
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    if (i == kStates) {
      state.PauseTiming();
      c = itascControllerAt(task, f.states[0]);
      i = 0;
      state.ResumeTiming();
    }
    const CycleState& s = f.states[i++];
    (void)c->step(s.t, s.q, s.z, qdot);
    sum += qdot[0] + c->estimator()->mean()[0];
    benchmark::ClobberMemory();
  }
  sink(name, sum);
}

void BM_itasc_Cycle(benchmark::State& state) {
  const Fig3& f = fig3();
  runCycles(state, f, f.plain, "BM_itasc_Cycle");
}
BENCHMARK(BM_itasc_Cycle);

/// The same cycle with the unscented Kalman filter (estimator.type ukf, default sigma points:
/// 2n = 10 evaluations of the readings through both loops besides the mean's).
void BM_itasc_Cycle_ukf(benchmark::State& state) {
  const Fig3& f = fig3();
  runCycles(state, f, f.plain_ukf, "BM_itasc_Cycle_ukf");
}
BENCHMARK(BM_itasc_Cycle_ukf);

/// The same cycle with the particle filter (estimator.type particle, 1000 particles, one
/// tempering stage: 1000 evaluations of the readings through both loops besides the mean's),
/// its particles drawn from the recorded estimate's mean and covariance at each restart.
void BM_itasc_Cycle_particle(benchmark::State& state) {
  const Fig3& f = fig3();
  runCycles(state, f, f.plain_particle, "BM_itasc_Cycle_particle");
}
BENCHMARK(BM_itasc_Cycle_particle);

/// The same cycle with the sliding-window smoother (estimator.type smoother, the example's
/// window of 50 cycles and 2 Gauss-Newton passes: 2 x 50 slots x 2 loops closed per cycle,
/// plus the fold-in of the oldest slot; the window is full from the 50th recorded cycle on).
void BM_itasc_Cycle_smoother(benchmark::State& state) {
  const Fig3& f = fig3();
  runCycles(state, f, f.plain_smoother, "BM_itasc_Cycle_smoother");
}
BENCHMARK(BM_itasc_Cycle_smoother);

void BM_peer_Cycle(benchmark::State& state) {
  const Fig3& f = fig3();
  PeerStack peer(f.plain);
  peer.reset(f.states[0]);
  Eigen::VectorXd qdot(f.plain.numJoints());
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    if (i == kStates) {
      state.PauseTiming();
      peer.reset(f.states[0]);
      i = 0;
      state.ResumeTiming();
    }
    const CycleState& s = f.states[i++];
    (void)peer.cycle(s.t, s.q, s.z, qdot);
    sum += qdot[0] + peer.mean()[0];
    benchmark::ClobberMemory();
  }
  sink("BM_peer_Cycle", sum);
}
BENCHMARK(BM_peer_Cycle);

/// fig3 as shipped (fading, second-order terms when due, iterated update): no peer does this.
void BM_itasc_CycleAsShipped(benchmark::State& state) {
  const Fig3& f = fig3();
  runCycles(state, f, f.shipped.task, "BM_itasc_CycleAsShipped");
}
BENCHMARK(BM_itasc_CycleAsShipped);

void BM_itasc_Kinematics(benchmark::State& state) {
  const Fig3& f = fig3();
  const Task& task = f.plain;
  RobotData rd(task.robot);
  std::vector<LoopData> loops;
  for (int k = 0; k < task.numFeatures(); ++k) {
    loops.emplace_back(task, k);
    loops.back().chif = f.states[0].chif[static_cast<std::size_t>(k)];
  }
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const CycleState& s = f.states[i++ % kStates];
    forwardKinematics(task.robot, s.q, rd);
    for (int k = 0; k < task.numFeatures(); ++k) {
      LoopData& L = loops[static_cast<std::size_t>(k)];
      loopPoses(task, k, rd, f.chiu[0], L);
      (void)loopJacobians(task, k, rd, L);
    }
    sum += loops[0].Mq(0, 0) + loops[1].Mu(5, 4);
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_Kinematics", sum);
}
BENCHMARK(BM_itasc_Kinematics);

void BM_peer_Kinematics(benchmark::State& state) {
  const Fig3& f = fig3();
  PeerStack peer(f.plain);
  peer.reset(f.states[0]);  // chi_f and chi_u (prior mean) of the first state
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const CycleState& s = f.states[i++ % kStates];
    (void)peer.kinematics(s.q);
    sum += peer.Mq(0)(0, 0) + peer.Mu(1)(5, 4);
    benchmark::ClobberMemory();
  }
  sink("BM_peer_Kinematics", sum);
}
BENCHMARK(BM_peer_Kinematics);

void BM_itasc_Solve(benchmark::State& state) {
  const Fig3& f = fig3();
  const Task& task = f.plain;
  std::vector<int> priority;
  std::vector<double> weight;
  for (const Constraint& c : task.constraints) {
    priority.push_back(c.priority);
    weight.push_back(c.weight);
  }
  Eigen::VectorXd vmax(task.numJoints()), qdot(task.numJoints());
  for (int j = 0; j < task.numJoints(); ++j) vmax[j] = task.robot.joints()[static_cast<std::size_t>(j)].limits.velocity;
  VelocitySolver solver(priority, weight, task.joint_weights, vmax, task.solver);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kStates;
    (void)solver.solve(f.A[k], f.b[k], qdot);
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_Solve", sum);
}
BENCHMARK(BM_itasc_Solve);

void BM_peer_Solve(benchmark::State& state) {
  const Fig3& f = fig3();
  PeerStack peer(f.plain);
  Eigen::VectorXd qdot(f.plain.numJoints());
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kStates;
    (void)peer.solve(f.A[k], f.b[k], qdot);
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  sink("BM_peer_Solve", sum);
}
BENCHMARK(BM_peer_Solve);

void BM_itasc_EstimatorStep(benchmark::State& state) {
  const Fig3& f = fig3();
  const auto n = f.states[0].mean.size();
  ExtendedKalmanFilter ekf(f.states[0].mean, f.states[0].P, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Zero(n),
                           static_cast<int>(f.plain.measurements.size()), f.plain.estimator);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kStates;
    ekf.reset(f.states[k].mean, f.states[k].P);
    (void)ekf.correct(f.lin[k]);
    sum += ekf.mean()[0] + ekf.covariance()(0, 0);
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_EstimatorStep", sum);
}
BENCHMARK(BM_itasc_EstimatorStep);

void BM_peer_EstimatorStep(benchmark::State& state) {
  const Fig3& f = fig3();
  PeerStack peer(f.plain);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kStates;
    peer.setEstimate(f.states[k].mean, f.states[k].P);
    peer.estimatorStep(f.lin[k]);
    sum += peer.mean()[0];
    benchmark::ClobberMemory();
  }
  sink("BM_peer_EstimatorStep", sum + peer.covariance()(0, 0));
}
BENCHMARK(BM_peer_EstimatorStep);

void BM_itasc_ControlStep(benchmark::State& state) {
  static const TaskFile tf = loadTaskFile(std::string(ITASC_SOURCE_DIR) + "/examples/laser_tracing_known.yaml");
  static const std::vector<Eigen::VectorXd> qs = [] {  // a closed-loop run from q0, 1 kHz
    Controller c(tf.task);
    std::vector<Eigen::VectorXd> out;
    Eigen::VectorXd q = tf.task.q0, qdot(tf.task.numJoints());
    for (int k = 0; k < kStates; ++k) {
      out.push_back(q);
      (void)c.step(k * 1e-3, q, qdot);
      q += 1e-3 * qdot;
    }
    return out;
  }();
  Controller c(tf.task);
  Eigen::VectorXd qdot(tf.task.numJoints());
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kStates;
    (void)c.step(static_cast<double>(k) * 1e-3, qs[k], qdot);
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_ControlStep", sum);
}
BENCHMARK(BM_itasc_ControlStep);

}  // namespace
}  // namespace itasc::bench
