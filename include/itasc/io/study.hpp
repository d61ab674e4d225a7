#pragma once
// itasc study: estimator configurations against prior scales (and, optionally, random
// geometries), paired by seed. Each cell (configuration x prior scale) is one runBatch over the
// same seeds S .. S+N-1: run i draws its noise and its initial estimate from seed S + i whatever
// the estimator, so the comparison is paired, and a study can be split by seed ranges like a
// batch (docs/estimation.md, "The study").
//
// Geometry (--geometry random): run i also draws the world from its own stream of seed S + i,
// once for every cell: the plane's normal uniformly over the cap of 10 deg about the world's z,
// the barrel's radius uniform in [0.15, 0.35] m, and its axis at the file's position moved by
// the change of radius along x (its front face stays where it was) and by U(-0.1, 0.1) m in x
// and y. A draw is kept when the task with that geometry known (nothing estimated) is served:
// every loop closes at q0 and the known-geometry run never holds nor drops a feature for more
// than 1% of its cycles; otherwise it is drawn again and counted.

#include <cstdint>
#include <string>
#include <vector>

#include "itasc/io/batch.hpp"
#include "itasc/io/task_file.hpp"

namespace itasc {

struct StudyOptions {
  std::vector<std::string> estimators;  ///< configurations: "ekf", "ukf", "particle+ekf", ...
  std::vector<double> prior_scales;     ///< each positive and finite
  int runs = 1;
  std::uint64_t seed = 1;
  int jobs = 0;                 ///< 0: all cores
  bool random_geometry = false;
  double duration = 0;          ///< s; 0: the task file's simulation.duration
};

/// One drawn world (radians and metres) and how many draws were rejected before it.
struct GeometryDraw {
  double tilt = 0, azimuth = 0;  ///< the plane's normal: angle from the world's z, its direction
  double alpha = 0, beta = 0;    ///< the same as the plane's Rx(alpha) Ry(beta)
  double radius = 0, xu = 0, yu = 0;
  int redraws = 0;
};

/// Draw `attempt` of run seed `seed` (a stream independent of the noise and the initial
/// estimate), about the file's barrel (file_radius, file_xu, file_yu). Deterministic.
GeometryDraw drawGeometry(std::uint64_t seed, int attempt, double file_radius, double file_xu, double file_yu);

/// Sets the drawn geometry as the truth and the nominal value of alpha_a, beta_a, xu_b, yu_b and
/// the radius of the laser_on_cylinder feature. Throws ConfigError naming what the task lacks.
void applyGeometry(Task& task, const GeometryDraw& g);

/// Draws the geometry of run seed `seed`, redrawing until the known-geometry task is served
/// (header comment); throws ConfigError after 100 rejected draws.
GeometryDraw drawServedGeometry(const TaskFile& tf, std::uint64_t seed);

struct StudyCell {
  std::string estimator;
  double prior_scale = 1;
  BatchResult result;
};

struct StudyResult {
  std::vector<StudyCell> cells;           ///< estimator-major, then prior scale
  std::vector<GeometryDraw> geometries;   ///< per run (random geometry only)
  long geometry_redraws = 0;
  double geometry_redraw_rate = 0;        ///< redraws / (redraws + runs)
  std::string json, csv;                  ///< study.json, study.csv
};

/// Throws ConfigError naming the option (--estimators, --prior-scale, --runs, --duration) for an
/// empty list, an empty, unknown or repeated configuration, a non-positive scale, and checks that
/// every configuration loads and builds on the task. Nothing runs before this passes.
std::vector<TaskFile> loadStudyTasks(const std::string& task_path, const StudyOptions& o);

/// Runs every cell (runBatch with the configuration's task and scale, the same seeds) and
/// returns the table. `progress` (may be empty) gets one line per finished cell.
StudyResult runStudy(const std::string& task_path, const StudyOptions& o,
                     const std::function<void(const std::string&)>& progress = {});

}  // namespace itasc
