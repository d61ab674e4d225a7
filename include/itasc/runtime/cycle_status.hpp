#pragma once
// What one control cycle reports (Controller::step), filled by its stages.

#include <cstdint>

#include "itasc/estimation/estimator.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "itasc/task/loop_closure.hpp"

namespace itasc {

enum class CycleHealth : std::uint8_t { Ok, Degraded, Failed };
const char* toString(CycleHealth h);

struct CycleStatus {
  CycleHealth health = CycleHealth::Ok;
  SolveReport solver;
  LoopStatus worst_loop = LoopStatus::Converged;
  int worst_loop_feature = -1;        ///< feature index of worst_loop
  bool invalid_input = false;          ///< q not finite or of the wrong size: qdot held at zero
  bool behind_sensor = false;          ///< a feature's model spot lies behind its sensor (spotBehindSensor)
  bool watchdog = false;               ///< a measurement stopped arriving (its on_timeout acts)
  bool held = false;                   ///< the robot holds: a controlled stop (FeatureHealth::hold)
  bool ramping = false;                ///< the command blends after a transition (SafetyFilter::shape)
  int features_lost = 0;               ///< features not served (FeatureHealth)
  bool joint_limited = false;          ///< a joint held at a bound (position braking or velocity limit)
  int bad_references = 0;              ///< constraints whose trajectory callback gave no finite reference
                                       ///< (TrajectoryCallback): each kept its last good target
  EstimatorReport estimator;           ///< meaningful when the task estimates chi_u

  /// Keeps the worse of worst_loop and s (severity: Converged < NearSingular < NotConverged <
  /// NoSolution < Singular < NonFinite), with the feature it belongs to.
  void noteLoop(LoopStatus s, int feature) {
    if (static_cast<int>(s) > static_cast<int>(worst_loop)) {
      worst_loop = s;
      worst_loop_feature = feature;
    }
  }
};

}  // namespace itasc
