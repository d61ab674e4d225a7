#include "itasc/task/measurement_model.hpp"

namespace itasc {

std::vector<std::uint8_t> measuredCoordinates(const Task& task) {
  std::vector<std::uint8_t> read(static_cast<std::size_t>(task.numFeatures()), 0);
  for (const Measurement& m : task.measurements)
    read[static_cast<std::size_t>(m.feature)] |= static_cast<std::uint8_t>(1u << m.coordinate);
  return read;
}

MeasurementModel::MeasurementModel(const Task& task, std::vector<int> estimated)
    : task_(task), est_(std::move(estimated)), read_(measuredCoordinates(task)) {
  const int nf = task_.numFeatures(), ne = stateSize();
  for (int k = 0; k < ne; ++k) {
    std::vector<char> dep(static_cast<std::size_t>(nf), 0);
    for (int f = 0; f < nf; ++f) {
      const VirtualKinematicChain& fe = task_.features[static_cast<std::size_t>(f)];
      for (int o : {fe.o1, fe.o2}) {
        const PrimitiveChain& c = task_.objects[static_cast<std::size_t>(o)].chain;
        for (int s = 0; s < c.size(); ++s) dep[static_cast<std::size_t>(f)] |= c[s].coordinate == est_[static_cast<std::size_t>(k)];
      }
    }
    depends_.push_back(std::move(dep));
  }
  if (ne > 0)
    for (int f = 0; f < nf; ++f) {
      scratch_.emplace_back(task_, f);
      // A loop closed in closed form needs of M_u only the rows the readings read.
      if (scratch_.back().closed_form) scratch_.back().h_rows = read_[static_cast<std::size_t>(f)];
    }
  H_plus_ = Eigen::MatrixXd::Zero(size(), ne);
}

void MeasurementModel::gradient(int j, const std::vector<LoopData>& loops, Eigen::VectorXd& h) const {
  const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
  const LoopData& L = loops[static_cast<std::size_t>(m.feature)];
  for (std::size_t k = 0; k < est_.size(); ++k) h[static_cast<Eigen::Index>(k)] = L.Mu(m.coordinate, est_[k]);
}

void MeasurementModel::linearize(const std::vector<LoopData>& loops, Eigen::VectorXd* zhat, Eigen::MatrixXd& H) const {
  // z = S chi_f (eq. 28); H = S J_vkc^-1 J_u restricted to the estimated columns.
  for (std::size_t j = 0; j < task_.measurements.size(); ++j) {
    const Measurement& m = task_.measurements[j];
    const LoopData& L = loops[static_cast<std::size_t>(m.feature)];
    if (zhat) (*zhat)[static_cast<Eigen::Index>(j)] = L.chif[m.coordinate];
    for (std::size_t k = 0; k < est_.size(); ++k)
      H(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) = L.Mu(m.coordinate, est_[k]);
  }
}

LoopStatus MeasurementModel::close(int f, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d) const {
  const LoopStatus s = makeConsistent(task_, f, robot, chiu, d);
  if (isFailure(s)) return s;
  const LoopStatus j = loopJacobians(task_, f, robot, d, LoopParts::UncertaintyOnly);
  return isFailure(j) || j > s ? j : s;
}

void MeasurementModel::hessians(const RobotData& robot, Eigen::VectorXd& chiu, const std::vector<LoopData>& loops,
                                const Eigen::MatrixXd& H, Eigen::MatrixXd& hessian) {
  const Eigen::Index n = stateSize();
  const double h = 1e-6;
  for (Eigen::Index k = 0; k < n; ++k) {
    const int u = est_[static_cast<std::size_t>(k)];
    const double saved = chiu[u];
    chiu[u] = saved + h;
    for (int f = 0; f < task_.numFeatures(); ++f) {
      LoopData& S = scratch_[static_cast<std::size_t>(f)];
      const LoopData& L = loops[static_cast<std::size_t>(f)];
      if (!dependsOn(static_cast<int>(k), f)) {  // H of this loop does not move
        S.Mu = L.Mu;
        continue;
      }
      S.chif = L.chif;
      S.Jinv = L.Jinv;
      S.jinv_valid = L.jinv_valid;
      (void)makeConsistent(task_, f, robot, chiu, S);
      (void)loopJacobians(task_, f, robot, S, LoopParts::UncertaintyOnly);
    }
    chiu[u] = saved;
    linearize(scratch_, nullptr, H_plus_);
    for (Eigen::Index j = 0; j < H.rows(); ++j)
      hessian.block(j * n, k, n, 1) = (H_plus_.row(j) - H.row(j)).transpose() / h;
  }
  for (Eigen::Index j = 0; j < H.rows(); ++j) {  // symmetrise each Hessian
    auto Hj = hessian.block(j * n, 0, n, n);
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = a + 1; b < n; ++b) Hj(a, b) = Hj(b, a) = 0.5 * (Hj(a, b) + Hj(b, a));
  }
}

}  // namespace itasc
