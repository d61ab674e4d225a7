// Every bad task-file fixture (tests/data/bad_tasks/*.yaml, one fault each) is rejected with a
// ConfigError "<file>:<line>: <key path>: <what>" that names the file, the line of the fault,
// its key path and the specific complaint; `itasc run` on it exits with 2 and creates nothing.
#include <gtest/gtest.h>

#include "itasc/task/feature_kind.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "itasc/error.hpp"
#include "itasc/io/task_file.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

namespace fs = std::filesystem;

struct BadTask {
  const char* file;               ///< tests/data/bad_tasks/<file>.yaml
  int line;                       ///< 1-based line of the fault in the fixture
  const char* key_path;           ///< nullptr where no key path can exist (YAML syntax error)
  std::vector<std::string> what;  ///< fragments of the complaint, each must appear after the key path
};

void PrintTo(const BadTask& c, std::ostream* os) { *os << c.file << ".yaml"; }

std::string fixturePath(const std::string& file) { return sourceDir() + "/tests/data/bad_tasks/" + file + ".yaml"; }

/// Checks `msg` against "<path>:<line>: <key path>: <what...>" (no key path part if nullptr).
::testing::AssertionResult hasFormat(const std::string& msg, const std::string& path, int line, const char* key_path,
                                     const std::vector<std::string>& what) {
  auto fail = [&](const std::string& why) { return ::testing::AssertionFailure() << why << "\n  message: " << msg; };
  if (msg.rfind(path, 0) != 0) return fail("does not start with the fixture path " + path);
  std::size_t i = path.size();
  if (i >= msg.size() || msg[i] != ':') return fail("no ':' after the path");
  ++i;
  const std::size_t digits = i;
  while (i < msg.size() && std::isdigit(static_cast<unsigned char>(msg[i]))) ++i;
  if (i == digits || i >= msg.size() || msg[i] != ':') return fail("no ':<line>:' after the path");
  const int got_line = std::stoi(msg.substr(digits, i - digits));
  if (got_line != line) return fail("line " + std::to_string(got_line) + ", expected " + std::to_string(line));
  ++i;
  if (msg.compare(i, 1, " ") != 0) return fail("no ' ' after ':<line>:'");
  ++i;
  if (key_path != nullptr) {
    const std::string kp = std::string(key_path) + ": ";
    if (msg.compare(i, kp.size(), kp) != 0) return fail("the key path '" + std::string(key_path) + "' does not follow the line");
    i += kp.size();
  }
  const std::string rest = msg.substr(i);
  for (const auto& w : what)
    if (rest.find(w) == std::string::npos) return fail("the complaint lacks '" + w + "'");
  return ::testing::AssertionSuccess();
}

// Expected: the message the loader gives today (see docs/task-file.md, "Errors").
const std::vector<BadTask>& goodMessages() {
  static const std::vector<BadTask> cases = {
      {"unknown_top_level_key", 40, "solvr", {"unknown key (allowed: name, robot,"}},
      {"unknown_constraint_key", 33, "constraints[0].gian", {"unknown key (allowed: name, output, trajectory, gain"}},
      {"unknown_encoder_key", 43, "simulation.encoder.resolutoin", {"unknown key (allowed: resolution, noise)"}},
      {"missing_robot_urdf", 6, "robot", {"missing required key 'urdf'"}},
      {"missing_constraints", 4, "(top level)", {"missing required key 'constraints'"}},
      {"missing_feature_o1", 24, "features.a", {"missing required key 'o1'"}},
      {"string_for_number", 33, "constraints[0].gain", {"expected a number, got 'fast'"}},
      {"map_for_list", 30, "constraints", {"expected a list"}},
      {"unknown_parent_link", 20, "objects.laser_a.parent", {"link 'wrist' is not on the robot's chain"}},
      {"unknown_feature_object", 27, "features.a.o2", {"unknown object 'laser_b'"}},
      {"unknown_output_feature", 36, "constraints[1].output", {"unknown feature 'b'"}},
      {"unknown_output_coordinate", 37, "constraints[1].output", {"feature 'a' has no coordinate or output 'alpha'"}},
      {"unknown_output_joint", 36, "constraints[1].output", {"unknown joint 'joint7'"}},
      {"unknown_uncertainty_coordinate", 19, "objects.plane.frame[2].ry", {"unknown uncertainty coordinate 'beta_a'"}},
      {"unknown_initial_coordinate", 28, "features.a.initial.alpha", {"feature 'a' has no coordinate 'alpha'"}},
      {"unknown_primitive", 18, "objects.plane.frame[1]", {"unknown primitive 'rw'"}},
      {"translation_in_degrees", 21, "objects.laser_a.frame[0].tz_deg", {"a translation takes metres, not degrees"}},
      {"xyz_wrong_length", 21, "objects.laser_a.frame[0].xyz", {"expected a list of 3 numbers, got 2"}},
      {"nan_number", 34, "constraints[0].trajectory.amplitude", {"must be a finite number", "'.nan'"}},
      {"inf_number", 10, "robot.q0[3]", {"must be a finite number", "'.inf'"}},
      {"number_out_of_range", 33, "constraints[0].gain", {"'1e400' is out of range (a double holds magnitudes up to 1.8e308)"}},
      {"velocity_limits_not_positive", 11, "robot.velocity_limits[2]", {"must be positive, got 0"}},
      {"sine_period_zero", 34, "constraints[0].trajectory.period", {"must be positive, got 0"}},
      {"sine_period_negative", 38, "constraints[1].trajectory.period", {"must be positive, got -4"}},
      {"ramp_end_before_start", 34, "constraints[0].trajectory.t_end", {"must be after t_start"}},
      {"unknown_trajectory_type", 34, "constraints[0].trajectory.type", {"unknown trajectory type 'cosine'"}},
      {"q0_wrong_length", 10, "robot.q0", {"expected 6 values", "got 5"}},
      {"q0_outside_limits", 10, "robot.q0[1]", {"joint 'joint2' starts outside its limits", "3.92699"}},
      {"unknown_feature_type", 25, "features.a.type", {"unknown feature type 'laser_on_sphere'"}},
      {"yaml_syntax_error", 22, nullptr, {"YAML syntax error"}},
      {"missing_urdf_file", 7, "robot.urdf", {"puma561.urdf", "cannot open the file"}},
      {"priority_zero", 38, "constraints[1].priority", {"must be an integer from 1 (highest) to 100"}},
      {"negative_weight", 34, "constraints[0].weight", {"must be positive, got -1"}},
      {"duplicate_constraint_name", 35, "constraints[1]", {"constraint name 'xa' is used twice"}},
      {"bounds_lower_above_upper", 37, "constraints[1].bounds", {"lower bound 0.8 exceeds upper bound 0.2"}},
      {"bounds_unknown_output", 36, "constraints[1].output", {"unknown feature 'c'"}},
      {"bounds_not_a_number", 37, "constraints[1].bounds[1]", {"expected a number, got 'far'"}},
      {"bounds_wrong_length", 37, "constraints[1].bounds", {"expected [lower, upper]"}},
      {"bounds_gain_zero", 38, "constraints[1].bounds_gain", {"must be positive, got 0"}},
      {"bounds_and_bounds_deg", 38, "constraints[1].bounds_deg", {"give bounds or bounds_deg, not both"}},
      {"measurement_of_derived_output", 40, "measurements[0].of", {"a measurement is a feature coordinate"}},
      {"both_angle_forms", 14, "uncertainty[1]", {"give 'value' or 'value_deg', not both"}},
      {"estimated_without_sigma", 13, "uncertainty[0]", {"an estimated coordinate needs 'sigma'"}},
      {"not_a_bool", 13, "uncertainty[0].estimated", {"expected true or false, got 'maybe'"}},
      {"fading_below_one", 16, "fading.plane", {"a fading factor must be >= 1, got 0.5"}},
      {"process_noise_on_constant", 13, "uncertainty[0].process_noise", {"a constant coordinate has no process noise (use model: random_walk)"}},
      {"measurement_of_joint", 41, "measurements[0].of", {"a measurement is a feature coordinate"}},
      {"velocity_limit_factor_above_one", 40, "solver.velocity_limit_factor", {"must be in (0, 1]"}},
      {"consistency_zero_iterations", 40, "consistency.max_iterations", {"must be from 1 to 1000"}},
      {"consistency_closed_form_not_bool", 40, "consistency.closed_form", {"expected true or false, got 'maybe'"}},
      {"estimator_negative_gate", 40, "estimator.gate", {"must be positive, got -16"}},
      {"simulation_zero_dt", 40, "simulation.dt", {"must be positive, got 0"}},
      {"estimator_second_order_unknown", 40, "estimator.second_order", {"expected auto, on or off, got 'sometimes'"}},
      {"estimator_iterations_zero", 40, "estimator.iterations", {"must be from 1 to 20"}},
      {"estimator_lockout_zero", 40, "estimator.lockout", {"must be from 1 to 1e8 readings"}},
      {"estimator_observability_window_zero", 40, "estimator.observability_window", {"must be positive, got 0"}},
      {"estimator_observability_check_zero", 40, "estimator.observability_check", {"must be from 1 to 1000000 updates"}},
      {"estimator_second_order_recheck_zero", 40, "estimator.second_order_recheck", {"must be from 1 to 1000000 cycles"}},
      {"estimator_fading_period_negative", 40, "estimator.fading_period", {"must be positive, got -1"}},
      {"estimator_startup_batch_with_fading", 43, "estimator.startup_batch",
       {"needs every estimated coordinate constant and without fading; 'h_a' is in a fading group"}},
      {"estimator_smoother_with_startup_batch", 40, "estimator.startup_batch",
       {"not with estimator type smoother: the smoother re-linearises its window itself"}},
      {"estimator_startup_batch_negative", 40, "estimator.startup_batch", {"must be from 0 (off) to 1000000 cycles"}},
      {"solver_cholesky_fast_path_not_bool", 40, "solver.cholesky_fast_path", {"expected true or false, got 'sometimes'"}},
      {"solver_active_set_not_bool", 40, "solver.active_set", {"expected true or false, got 'maybe'"}},
      {"solver_box_path_not_bool", 40, "solver.box_path", {"expected true or false, got 'often'"}},
      {"solver_dual_bound_not_bool", 40, "solver.dual_bound", {"expected true or false, got 'seldom'"}},
      {"estimator_startup_batch_per_cycle_one", 40, "estimator.startup_batch_per_cycle", {"must be from 2 to 1000000 stored cycles"}},
      {"estimator_type_unknown", 40, "estimator.type", {"unknown estimator type 'kalman' (ekf, ukf, particle, multi_hypothesis, smoother)"}},
      {"estimator_smoother_window_zero", 40, "estimator.window",
       {"must be from 1 to 100000 cycles (a window shorter than one cycle holds no reading)"}},
      {"estimator_smoother_window_too_long", 40, "estimator.window", {"must be from 1 to 100000 cycles"}},
      {"estimator_smoother_iterations_zero", 40, "estimator.iterations", {"must be from 1 to 20 Gauss-Newton passes per cycle"}},
      {"estimator_window_with_ekf", 40, "estimator.window", {"applies to estimator type smoother only (this estimator is ekf)"}},
      {"estimator_smoother_second_order", 40, "estimator.second_order", {"applies to estimator type ekf only (this estimator is smoother)"}},
      {"estimator_particles_zero", 40, "estimator.particles", {"must be from 1 to 1000000 particles"}},
      {"estimator_particles_with_ekf", 40, "estimator.particles", {"applies to estimator type particle only (this estimator is ekf)"}},
      {"estimator_tempering_stages_zero", 40, "estimator.tempering_stages", {"must be from 1 to 100 stages per cycle"}},
      {"estimator_resample_ess_above_one", 40, "estimator.resample_ess", {"must be in (0, 1]", "got 1.5"}},
      {"estimator_liu_west_discount_one", 40, "estimator.liu_west_discount", {"must be in (1/3, 1), got 1"}},
      {"estimator_seed_negative", 40, "estimator.seed", {"must not be negative, got -1"}},
      {"estimator_hypotheses_one", 40, "estimator.hypotheses", {"must be from 2 to 256 hypotheses"}},
      {"estimator_hypotheses_with_particle", 40, "estimator.hypotheses", {"applies to estimator type multi_hypothesis only (this estimator is particle)"}},
      {"estimator_hand_over_unknown", 40, "estimator.hand_over.to", {"unknown estimator 'kalman' to hand over to (ekf, ukf, smoother)"}},
      {"estimator_hand_over_from_ekf", 40, "estimator.hand_over", {"a hand-over starts from estimator type particle or multi_hypothesis (this estimator is ekf)"}},
      {"estimator_hand_over_after_zero", 40, "estimator.hand_over.after", {"must be positive, got 0"}},
      {"estimator_hand_over_missing_to", 40, "estimator.hand_over", {"missing required key 'to'"}},
      {"estimator_hand_over_unknown_key", 40, "estimator.hand_over.when", {"unknown key (allowed: to, after, covariance)"}},
      {"estimator_hand_over_covariance_unknown", 40, "estimator.hand_over.covariance",
       {"unknown hand-over covariance 'shrunk' (handed, prior)"}},
      {"estimator_particle_key_with_hand_over_target", 40, "estimator.second_order", {"applies to estimator type ekf only (this estimator is particle handing over to ukf)"}},
      {"estimator_ukf_alpha_zero", 40, "estimator.ukf_alpha", {"must be in (0, 1], got 0"}},
      {"estimator_ukf_alpha_above_one", 40, "estimator.ukf_alpha", {"must be in (0, 1], got 2"}},
      {"estimator_ukf_beta_negative", 40, "estimator.ukf_beta", {"must not be negative, got -1"}},
      {"estimator_ukf_kappa_negative", 40, "estimator.ukf_kappa", {"must not be negative, got -2"}},
      {"estimator_ukf_retries_too_many", 40, "estimator.ukf_retries", {"must be from 0 to 20 retries"}},
      {"estimator_ukf_key_with_ekf", 40, "estimator.ukf_alpha", {"applies to estimator type ukf only"}},
      {"estimator_second_order_with_ukf", 40, "estimator.second_order", {"applies to estimator type ekf only"}},
      {"runtime_watchdog_negative", 40, "runtime.watchdog_timeout", {"must not be negative, got -0.5"}},
      {"runtime_limit_not_bool", 40, "runtime.limit_joint_positions", {"expected true or false, got 'sometimes'"}},
      {"runtime_unknown_key", 40, "runtime.watchdog",
       {"unknown key (allowed: watchdog_timeout, limit_joint_positions, joint_limit_margin, required, transition_time, "
        "reacquire_time, rejoin_time, rejoin_speed)"}},
      {"runtime_margin_negative", 40, "runtime.joint_limit_margin", {"must not be negative, got -0.1"}},
      {"runtime_ramp_zero", 40, "runtime.transition_time", {"must be positive, got 0"}},
      {"runtime_reacquire_negative", 40, "runtime.reacquire_time", {"must not be negative, got -1"}},
      {"runtime_rejoin_speed_zero", 40, "runtime.rejoin_speed", {"must be positive, got 0"}},
      {"runtime_required_unknown", 40, "runtime.required[1]", {"unknown feature 'barrel'"}},
      {"measurement_on_timeout_unknown", 40, "measurements[0].on_timeout",
       {"unknown action 'stop' (drop_measurement, drop_feature, hold)"}},
      {"feature_on_loss_unknown", 29, "features.a.on_loss", {"unknown policy 'stop' (drop, hold)"}},
      {"acceleration_limits_count", 10, "robot.acceleration_limits", {"expected a list of 6 numbers, got 2"}},
      {"acceleration_limits_zero", 10, "robot.acceleration_limits[2]", {"must be positive and finite"}},
      {"acceleration_limits_negative", 10, "robot.acceleration_limits", {"must be positive and finite"}},
      {"fault_unknown_type", 42, "simulation.faults[0].type", {"unknown fault 'flicker'"}},
      {"fault_unknown_measurement", 42, "simulation.faults[0].measurement", {"unknown measurement 'z9'"}},
      {"fault_ends_before_start", 42, "simulation.faults[0].to", {"must be after 'from'"}},
      {"sigma_too_large", 14, "uncertainty[1].sigma", {"a prior standard deviation of 1e+30 m or rad is outside the sane range"}},
      {"sigma_too_small", 14, "uncertainty[1].sigma_deg", {"is outside the sane range 1e-9 to 100"}},
      {"simulation_shorter_than_a_step", 40, "simulation.duration", {"the run is shorter than one step (duration 0.005 s, dt 0.01 s)"}},
  };
  return cases;
}

// Faults the first loader got wrong (no line, wrong key, escaping exceptions, accepted
// silently); kept as their own group so a regression names them.
const std::vector<BadTask>& knownLoaderBugs() {
  static const std::vector<BadTask> cases = {
      // std::invalid_argument "cylinder radius must be positive" escapes (no file, no line; CLI exit 3).
      {"cylinder_radius_zero", 38, "features.b.radius", {"must be positive"}},
      // "<file>: uncertainty[1].sigma: must not be negative": no line, and the key is sigma_deg.
      {"sigma_deg_negative", 14, "uncertainty[1].sigma_deg", {"must not be negative"}},
      // "<file>: task '...': uncertainty coordinates are estimated but ...": no line, no key path.
      {"estimated_without_measurements", 14, "uncertainty[0]", {"measurements"}},
      // YAML::BadConversion escapes: "yaml-cpp: error at line 40, column 3: bad conversion" (CLI exit 3).
      {"non_scalar_key", 40, nullptr, {"key"}},
      // Accepted silently: yaml-cpp keeps both keys and the loader reads the first.
      {"duplicate_key", 34, "constraints[0].gain", {"twice"}},
  };
  return cases;
}

class BadTaskFile : public ::testing::TestWithParam<BadTask> {};

TEST_P(BadTaskFile, ConfigErrorNamesFileLineKeyPathAndFault) {
  const BadTask& c = GetParam();
  const std::string path = fixturePath(c.file);
  ASSERT_TRUE(fs::exists(path)) << path;
  try {
    (void)loadTaskFile(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const ConfigError& e) {
    EXPECT_TRUE(hasFormat(e.what(), path, c.line, c.key_path, c.what));
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a ConfigError: " << e.what();
  }
}

TEST_P(BadTaskFile, CliRunExitsWith2AndCreatesNothing) {
  const BadTask& c = GetParam();
  const std::string path = fixturePath(c.file);
  const fs::path tool = fs::read_symlink("/proc/self/exe").parent_path() / "itasc";
  ASSERT_TRUE(fs::exists(tool)) << tool << " not found: build the itasc command-line tool (next to this test binary)";
  const std::string out = "/tmp/itasc_bad_" + std::to_string(::getpid()) + "_" + c.file;
  const std::string err = out + ".stderr";
  ASSERT_FALSE(fs::exists(out)) << out << " exists before the run";
  const std::string cmd =
      "'" + tool.string() + "' run '" + path + "' --out '" + out + "' --quiet >/dev/null 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  ASSERT_NE(status, -1) << cmd;
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  EXPECT_EQ(WEXITSTATUS(status), 2) << cmd;
  EXPECT_FALSE(fs::exists(out)) << "'itasc run' on a bad task created " << out;
  std::ifstream in(err);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("itasc: error: " + path + ":"), std::string::npos) << text.str();
  std::error_code ec;
  fs::remove_all(out, ec);
  fs::remove(err, ec);
}

std::string caseName(const ::testing::TestParamInfo<BadTask>& info) { return info.param.file; }

INSTANTIATE_TEST_SUITE_P(Fixtures, BadTaskFile, ::testing::ValuesIn(goodMessages()), caseName);
INSTANTIATE_TEST_SUITE_P(FormerLoaderBugs, BadTaskFile, ::testing::ValuesIn(knownLoaderBugs()), caseName);

TEST(BadTaskFiles, EveryFixtureIsTestedAndStatesItsFault) {
  std::set<std::string> listed;
  for (const auto* list : {&goodMessages(), &knownLoaderBugs()})
    for (const auto& c : *list) EXPECT_TRUE(listed.insert(c.file).second) << c.file << " is listed twice";
  std::set<std::string> found;
  for (const auto& entry : fs::directory_iterator(sourceDir() + "/tests/data/bad_tasks")) {
    if (entry.path().extension() != ".yaml") continue;
    found.insert(entry.path().stem().string());
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first.rfind("# FAULT: ", 0), 0u) << entry.path() << " does not start with '# FAULT: ...'";
  }
  EXPECT_EQ(found, listed) << "fixtures on disk and test cases differ";
}

// Command-line overrides get the same scrutiny as the task file: a message naming the option,
// exit 2 (1 for a value the command line itself cannot take), nothing created.
TEST(BadTaskFiles, CliOverridesAreCheckedLikeTheTaskFile) {
  const fs::path tool = fs::read_symlink("/proc/self/exe").parent_path() / "itasc";
  ASSERT_TRUE(fs::exists(tool)) << tool;
  struct Case {
    std::string args;
    int exit_code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"--dt 0", 2, "itasc: error: --dt 0: must be a positive, finite number of seconds"},
      {"--dt nan", 2, "itasc: error: --dt nan: must be a positive, finite number of seconds"},
      {"--duration -1", 2, "itasc: error: --duration -1: must be a positive, finite number of seconds"},
      {"--duration inf", 2, "itasc: error: --duration inf: must be a positive, finite number of seconds"},
      {"--dt 0.5 --duration 0.1", 2, "itasc: error: --duration: the run is shorter than one step (duration 0.1 s, dt 0.5 s)"},
      {"--dt 1e-9 --duration 10", 2, "itasc: error: --duration: more than 1e8 steps (duration 10 s, dt 1e-09 s)"},
      {"--seed -3", 1, "--seed: must not be negative, got -3"},
      {"--dt fast", 1, "--dt"},
  };
  const std::string task = sourceDir() + "/examples/laser_tracing_known.yaml";
  for (const Case& c : cases) {
    const std::string out = "/tmp/itasc_cli_" + std::to_string(::getpid());
    const std::string err = out + ".stderr";
    const std::string cmd = "'" + tool.string() + "' run '" + task + "' " + c.args + " --out '" + out + "' --quiet >/dev/null 2>'" + err + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << cmd;
    EXPECT_EQ(WEXITSTATUS(status), c.exit_code) << cmd;
    EXPECT_FALSE(fs::exists(out)) << cmd << " created " << out;
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find(c.message), std::string::npos) << cmd << "\n" << text.str();
    std::error_code ec;
    fs::remove_all(out, ec);
    fs::remove(err, ec);
  }
}

// itasc batch --prior-scale K takes a positive, finite factor only (exit 2, nothing created).
TEST(BadTaskFiles, BatchPriorScaleIsChecked) {
  const fs::path tool = fs::read_symlink("/proc/self/exe").parent_path() / "itasc";
  ASSERT_TRUE(fs::exists(tool)) << tool;
  const std::string task = sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml";
  for (const char* k : {"0", "-2", "inf"}) {
    const std::string out = "/tmp/itasc_prior_scale_" + std::to_string(::getpid());
    const std::string err = out + ".stderr";
    const std::string cmd = "'" + tool.string() + "' batch '" + task + "' --runs 1 --duration 0.01 --prior-scale " + k +
                            " --out '" + out + "' >/dev/null 2>'" + err + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << cmd;
    EXPECT_EQ(WEXITSTATUS(status), 2) << cmd;
    EXPECT_FALSE(fs::exists(out)) << cmd << " created " << out;
    std::ifstream in(err);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find("itasc: error: batch: --prior-scale must be a positive, finite factor"), std::string::npos)
        << cmd << "\n" << text.str();
    std::error_code ec;
    fs::remove_all(out, ec);
    fs::remove(err, ec);
  }
}

TEST(BadTaskFiles, MissingTaskFileIsNamedWithoutALine) {
  const std::string path = sourceDir() + "/tests/data/bad_tasks/no_such_task.yaml";
  try {
    (void)loadTaskFile(path);
    FAIL() << "no error for " << path;
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open the file");
  }
}

// bounds: one-sided with null or .inf, and beside a trajectory (two constraints: the equality
// and '<name>_bounds'); the bounds-only constraint's gain is its damper's.
TEST(TaskFile, BoundsOneSidedAndBesideATrajectory) {
  std::ifstream in(fixturePath("bounds_lower_above_upper"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::string dir = sourceDir() + "/tests/data/bad_tasks";
  auto with = [&](const std::string& bounds) {
    std::string t = text;
    t.replace(t.find("bounds: [0.8, 0.2]"), std::string("bounds: [0.8, 0.2]").size(), bounds);
    return parseTaskFile(t, "bounds.yaml", dir).task;
  };
  Task t = with("bounds: [null, 0.32]");
  ASSERT_EQ(t.numConstraints(), 2);
  EXPECT_TRUE(t.constraints[1].inequality);
  EXPECT_TRUE(std::isinf(t.constraints[1].lower) && t.constraints[1].lower < 0);
  EXPECT_DOUBLE_EQ(t.constraints[1].upper, 0.32);
  EXPECT_DOUBLE_EQ(t.constraints[1].gain, 10.0);
  t = with("bounds: [0.27, .inf]\n    gain: 5");
  EXPECT_DOUBLE_EQ(t.constraints[1].lower, 0.27);
  EXPECT_TRUE(std::isinf(t.constraints[1].upper) && t.constraints[1].upper > 0);
  EXPECT_DOUBLE_EQ(t.constraints[1].gain, 5.0);
  t = with("bounds: [0.27, 0.32]\n    bounds_gain: 30\n    trajectory: 0.3");
  ASSERT_EQ(t.numConstraints(), 3);
  EXPECT_FALSE(t.constraints[1].inequality);
  EXPECT_EQ(t.constraints[1].name, "za");
  EXPECT_TRUE(t.constraints[2].inequality);
  EXPECT_EQ(t.constraints[2].name, "za_bounds");
  EXPECT_EQ(t.constraints[2].priority, t.constraints[1].priority);
  EXPECT_DOUBLE_EQ(t.constraints[2].gain, 30.0);
  EXPECT_THROW(with("bounds: [~, .inf]"), ConfigError);      // no finite bound
  EXPECT_THROW(with("bounds: [.inf, 0.3]"), ConfigError);    // a lower bound of +inf
  EXPECT_THROW(with("bounds: [0.2, 0.3]\n    bounds_gain: -1"), ConfigError);
  // bounds_deg: degrees, for an angle output; here on the derived output a.incidence.
  std::string inc = text;
  inc.replace(inc.find("output: a.z"), std::string("output: a.z").size(), "output: a.incidence");
  inc.replace(inc.find("bounds: [0.8, 0.2]"), std::string("bounds: [0.8, 0.2]").size(), "bounds_deg: [null, 30]");
  t = parseTaskFile(inc, "incidence.yaml", dir).task;
  EXPECT_EQ(t.constraints[1].output.kind, Output::Kind::Derived);
  EXPECT_EQ(t.outputName(t.constraints[1].output), "a.incidence");
  EXPECT_EQ(t.constraints[1].name, "za");
  EXPECT_DOUBLE_EQ(t.constraints[1].upper, 30.0 * M_PI / 180.0);
}

// A boolean solver option: on by default, off where the file says false (a non-boolean is an
// error, in the fixture table above). The fixture's line `solver: {key: bad}` is rewritten.
template <typename Get>
void solverSwitchDefaultsOnAndTurnsOff(const std::string& fixture, const std::string& key, const std::string& bad,
                                       Get get) {
  std::ifstream in(fixturePath(fixture));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string dir = sourceDir() + "/tests/data/bad_tasks";
  const std::string bad_line = "solver: {" + key + ": " + bad + "}", off = "solver: {" + key + ": false}";
  ASSERT_NE(text.find(bad_line), std::string::npos) << fixture;
  text.replace(text.find(bad_line), bad_line.size(), off);
  EXPECT_FALSE(get(parseTaskFile(text, "off.yaml", dir).task.solver)) << key;
  text.replace(text.find(off), off.size(), "");
  EXPECT_TRUE(get(parseTaskFile(text, "default.yaml", dir).task.solver)) << key;
}

TEST(TaskFile, SolverActiveSetDefaultsOnAndTurnsOff) {
  solverSwitchDefaultsOnAndTurnsOff("solver_active_set_not_bool", "active_set", "maybe",
                                    [](const SolverOptions& o) { return o.active_set; });
}

TEST(TaskFile, SolverBoxPathDefaultsOnAndTurnsOff) {
  solverSwitchDefaultsOnAndTurnsOff("solver_box_path_not_bool", "box_path", "often",
                                    [](const SolverOptions& o) { return o.box_path; });
}

TEST(TaskFile, SolverDualBoundDefaultsOnAndTurnsOff) {
  solverSwitchDefaultsOnAndTurnsOff("solver_dual_bound_not_bool", "dual_bound", "seldom",
                                    [](const SolverOptions& o) { return o.dual_bound; });
}

TEST(TaskFile, TheLaserTracingExampleLoads) {
  const std::string path = sourceDir() + "/examples/laser_tracing_known.yaml";
  TaskFile tf;
  ASSERT_NO_THROW(tf = loadTaskFile(path));
  EXPECT_EQ(tf.path, path);
  const Task& t = tf.task;
  EXPECT_EQ(t.name, "laser_tracing_known");
  EXPECT_EQ(t.numJoints(), 6);
  EXPECT_EQ(t.numUncertain(), 5);
  EXPECT_EQ(t.objects.size(), 5u);  // world, plane, barrel, laser_a, laser_b
  ASSERT_EQ(t.numFeatures(), 2);
  EXPECT_EQ(t.features[1].kind, &laserOnCylinderKind());
  EXPECT_DOUBLE_EQ(t.features[1].radius, 0.285);
  ASSERT_EQ(t.numConstraints(), 4);
  EXPECT_EQ(t.constraints[3].name, "alphab");
  EXPECT_EQ(t.outputName(t.constraints[3].output), "b.alpha");
  EXPECT_DOUBLE_EQ(t.constraints[0].gain, 20.0);
  EXPECT_DOUBLE_EQ(t.constraints[0].weight, 1.0);  // default
  EXPECT_EQ(t.constraints[0].priority, 1);         // default
  EXPECT_EQ(t.constraints[0].trajectory.kind, Trajectory::Kind::Sine);
  EXPECT_DOUBLE_EQ(t.constraints[0].trajectory.period, 8.0);
  EXPECT_DOUBLE_EQ(tf.simulation.dt, 0.001);
  EXPECT_DOUBLE_EQ(tf.simulation.duration, 16.0);
  EXPECT_EQ(tf.simulation.seed, 1u);  // default
}

}  // namespace
}  // namespace itasc::test
