#pragma once
// The view data of a run, for the browser replay (`itasc view`, viewer/README.md): what the page
// draws that it could not read from log.csv without computing kinematics other than the robot's.
// Logged while the run runs, at the rows of log.csv, at most `rate` rows per simulated second:
//
//  * DIR/view_scene.json, once: the robot (its URDF text, base link, joints, the links of the
//    chain), the objects (parent), the features (kind, o1, o2, radius, measurements, the
//    constraints on their surface coordinates), the uncertainty coordinates (estimated or not).
//  * DIR/view_frames.csv: a header, then one row per kept row of log.csv, with the same t
//    (the same text: a row is found in log.csv by its t). Poses are 12 numbers, R row by row
//    then p (X_A_B: r00 r01 r02 r10 ... r22 px py pz). Columns:
//      t;
//      link_<link>_*   X_W_L of every link of the chain at the true q (the pose check of the
//                      page's robot, which is replayed from log.csv's q);
//      obj_<o>_*       X_W_O at the model's chi_u (the estimate) and the encoder q;
//      true_<o>_*      X_W_O at the true chi_u and q (empty without truth: a real robot);
//      f1_<f>_*, f2_<f>_*  the feature frames of the model's closed loop (submotions I, II);
//      dspot_<f>_x|y|z  laser features: the spot the constraints ask for (y_d of the surface
//                      coordinates) on the true surface (on the estimated one without truth);
//      cov_<o>_<ij>    objects whose chain holds estimated coordinates: the 21 entries
//                      (i <= j, row by row) of the covariance of o's pose, as a twist [v; w]
//                      of o expressed in o about its origin: J P J^T, J = d twist / d chi_u
//                      (estimated coordinates), P the estimator's covariance.
// Files are written as <name>.partial and renamed by finish().

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "itasc/io/row_decimator.hpp"
#include "itasc/sim/simulator.hpp"

namespace itasc {

class ViewLog {
 public:
  /// Writes DIR/view_scene.json.partial and opens DIR/view_frames.csv.partial (DIR exists:
  /// RunLog made it). `urdf_path`: the robot's URDF file (its text goes into the scene).
  /// Throws ConfigError if a file cannot be written.
  ViewLog(const Simulator& sim, const std::string& dir, const std::string& urdf_path, double rate = 60.0);
  /// Call with the rows written to log.csv (RunLog::wroteRow); keeps those of its rate.
  void record(const StepRecord& r);
  /// Moves the files into place.
  void finish();

 private:
  void putPose(const Pose& X);
  void put(double v);
  const Simulator& sim_;
  std::string dir_;
  RowDecimator decimator_;
  std::ofstream out_;
  std::string line_;
  RobotData truth_robot_;
  std::vector<ChainData> chains_, truth_chains_, feature_chains_;
  std::vector<int> lasers_, cov_objects_;
  std::vector<Pose> est_poses_, true_poses_;
  std::vector<int> f1_end_, f2_end_;  // per feature: index of the last segment of f1 / f2 (-1: o1 itself)
  Matrix6X J_;
  Eigen::MatrixXd J_est_, cov_;
};

}  // namespace itasc
