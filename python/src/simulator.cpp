// itasc.Simulator (the simulator of section VI, as `itasc run`), the log reader, itasc.batch.
//
// The log is the command line's: a RunLog hands over each row's numbers (no parsing), whatever
// its columns, named by its header, and writes log.csv and summary.json into `out` if given;
// itasc.Log (python/itasc/_log.py) groups them.

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "common.hpp"
#include "itasc/io/batch.hpp"
#include "itasc/io/run_log.hpp"
#include "itasc/sim/simulator.hpp"
#include "status.hpp"

namespace itasc::python {

namespace {

// Follows a log.csv as it grows: the header's names, then every complete row (an empty field:
// NaN). Parses only what is new since the last call.
class LogReader {
 public:
  void read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path + ": cannot open the log");
    in.seekg(0, std::ios::end);
    const auto end = static_cast<std::size_t>(in.tellg());
    if (end <= offset_) return;
    std::string chunk(end - offset_, '\0');
    in.seekg(static_cast<std::streamoff>(offset_));
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    chunk.resize(static_cast<std::size_t>(in.gcount()));
    if (!columns_.empty()) values_.reserve(values_.size() + chunk.size() / 8);
    std::size_t start = 0;
    for (std::size_t nl = chunk.find('\n'); nl != std::string::npos; nl = chunk.find('\n', start)) {
      line(chunk.data() + start, chunk.data() + nl, path);
      start = nl + 1;
    }
    offset_ += start;  // a partial last line waits for the next call
  }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return columns_.empty() ? 0 : values_.size() / columns_.size(); }
  const std::vector<double>& values() const { return values_; }

 private:
  void line(const char* b, const char* e, const std::string& path) {
    if (!header_) {
      for (const char* p = b; p <= e;) {
        const char* c = std::find(p, e, ',');
        columns_.emplace_back(p, c);
        p = c + 1;
      }
      header_ = true;
      return;
    }
    std::size_t fields = 0;
    for (const char* p = b; p <= e; ++fields) {
      const char* c = std::find(p, e, ',');
      double v = std::numeric_limits<double>::quiet_NaN();
      if (c != p) {
        const auto r = std::from_chars(p, c, v);
        // A feature's state (health_<feature>): its FeatureState index, as the value sink has it.
        const std::string_view text(p, static_cast<std::size_t>(c - p));
        bool state = false;
        for (int s = 0; s < 5 && r.ec != std::errc(); ++s)
          if (text == itasc::toString(static_cast<itasc::FeatureState>(s))) {
            v = s;
            state = true;
          }
        if (!state && (r.ec != std::errc() || r.ptr != c))
          throw std::runtime_error(path + ": row " + std::to_string(rows() + 1) + ": not a number: '" + std::string(p, c) + "'");
      }
      values_.push_back(v);
      p = c + 1;
    }
    if (fields != columns_.size())
      throw std::runtime_error(path + ": row " + std::to_string(rows()) + " has " + std::to_string(fields) +
                               " fields, the header " + std::to_string(columns_.size()));
  }
  bool header_ = false;
  std::size_t offset_ = 0;
  std::vector<std::string> columns_;
  std::vector<double> values_;
};

py::object makeLog(const std::vector<std::string>& columns, const std::vector<double>& values, const py::object& summary,
                   const py::object& directory) {
  const auto cols = static_cast<py::ssize_t>(columns.size());
  const auto rows = cols ? static_cast<py::ssize_t>(values.size()) / cols : 0;
  py::array_t<double> data({rows, cols});
  if (rows * cols > 0) std::memcpy(data.mutable_data(), values.data(), static_cast<std::size_t>(rows * cols) * sizeof(double));
  return py::module_::import("itasc._log").attr("Log")(columns, data, summary, directory);
}

py::object makeLog(const LogReader& r, const py::object& summary, const py::object& directory) {
  return makeLog(r.columns(), r.values(), summary, directory);
}

std::vector<std::string> splitHeader(std::string h) {
  while (!h.empty() && (h.back() == '\n' || h.back() == '\r')) h.pop_back();
  std::vector<std::string> out;
  for (std::size_t p = 0;;) {
    const std::size_t c = h.find(',', p);
    out.push_back(h.substr(p, c == std::string::npos ? std::string::npos : c - p));
    if (c == std::string::npos) return out;
    p = c + 1;
  }
}

TaskFile withOverrides(const TaskFile& in, std::optional<std::uint64_t> seed, std::optional<double> dt,
                       std::optional<double> duration) {
  TaskFile tf = in;
  auto seconds = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0))
      throw ConfigError(std::string(name) + " " + std::to_string(v) + ": must be a positive, finite number of seconds");
    return v;
  };
  if (seed) tf.simulation.seed = *seed;
  if (dt) tf.simulation.dt = seconds("dt", *dt);
  if (duration) tf.simulation.duration = seconds("duration", *duration);
  if (dt || duration)
    if (const std::string e = simulationStepsError(tf.simulation.dt, tf.simulation.duration); !e.empty())
      throw ConfigError(std::string(duration ? "duration" : "dt") + ": " + e);
  return tf;
}

class PySimulator {
 public:
  PySimulator(const PyTask& task, std::optional<std::uint64_t> seed, std::optional<double> dt,
              std::optional<double> duration, std::optional<std::string> out, bool draw_initial_estimate)
      : task_(task), tf_(withOverrides(*task.file, seed, dt, duration)),
        estimated_(std::make_shared<const std::vector<int>>(tf_.task.estimatedIndices())) {
    sim_ = withTaskPath(tf_, [&] { return std::make_unique<Simulator>(tf_.task, tf_.simulation); });
    if (draw_initial_estimate) redraws_ = drawInitialEstimate(*sim_, tf_.simulation.seed);
    if (out) {
      if (out->empty()) throw py::value_error("out: an empty directory name (None: no files)");
      dir_ = *out;
    }
  }

  py::object run() {
    Busy b(this);
    own("run");
    {
      py::gil_scoped_release release;
      ensureLog();
      sim_->run([&](const StepRecord& r) { record(r); });
      finish();
    }
    return currentLog();
  }

  py::dict step() {
    Busy b(this);
    own("step");
    if (sim_->done())
      throw py::value_error("step: the run has ended (all " + std::to_string(sim_->cycles()) + " cycles ran)");
    ensureLog();
    PyStatus s;
    sim_->step([&](const StepRecord& r) {
      record(r);
      s.status = r.status;
      t_ = r.t;
      q_ = *r.q;
      q_meas_ = *r.q_meas;
      qdot_ = *r.qdot;
      z_ = *r.z;
      chiu_true_ = *r.chiu_true;
    });
    s.task = task_.task();  // the names of the task (the simulator holds a copy of it)
    s.estimated = estimated_;
    py::dict d;
    d["t"] = t_;
    d["q"] = toArray(q_);
    d["q_meas"] = toArray(q_meas_);
    d["qdot"] = toArray(qdot_);
    d["z"] = toArray(z_);
    d["true_uncertainty"] = toArray(chiu_true_);
    d["status"] = py::cast(std::move(s));
    return d;
  }

  py::object log() {
    Busy b(this);
    if (mode_ == Mode::Plant) throw py::value_error("log: a Simulator driven with measure()/apply() keeps no log");
    ensureLog();
    if (sim_->done()) {
      finish();
    } else {
      log_->flush();
    }
    return currentLog();
  }

  py::tuple measure() {
    Busy b(this);
    plant("measure");
    if (sim_->done()) throw py::value_error("measure: the run has ended (all " + std::to_string(sim_->cycles()) + " cycles ran)");
    sim_->measure();
    measured_ = true;
    return py::make_tuple(toArray(sim_->measuredJoints()), toArray(sim_->readings()));
  }

  void apply(const py::handle& qdot) {
    Busy b(this);
    plant("apply");
    if (!measured_) throw py::value_error("apply: call measure() first in each cycle (it senses at time t, apply moves on to t + dt)");
    Eigen::VectorXd v(sim_->task().numJoints());
    readVector(qdot, "qdot", "joint", v);
    requireFinite(v, "qdot");
    sim_->apply(v);
    measured_ = false;
  }

  Simulator& sim() { return *sim_; }
  const PyTask& task() const { return task_; }
  int redraws() const { return redraws_; }
  py::object summary() const { return summary_.empty() ? py::object(py::none()) : py::module_::import("json").attr("loads")(summary_); }
  py::object directory() const { return dir_.empty() ? py::object(py::none()) : py::object(py::str(dir_)); }

 private:
  enum class Mode { None, Own, Plant };
  struct Busy {  // Simulator.run releases the GIL: no second call may enter meanwhile
    PySimulator* s;
    explicit Busy(PySimulator* p) : s(p) {
      if (s->busy_.exchange(true)) throw py::value_error("this Simulator is running in another thread");
    }
    ~Busy() { s->busy_ = false; }
  };
  void own(const char* what) {
    if (mode_ == Mode::Plant)
      throw py::value_error(std::string(what) + ": this Simulator is driven as a plant (measure()/apply()); build another");
    mode_ = Mode::Own;
  }
  void plant(const char* what) {
    if (mode_ == Mode::Own)
      throw py::value_error(std::string(what) + ": this Simulator runs its own controller (step()/run()); build another");
    mode_ = Mode::Plant;
  }
  void ensureLog() {
    if (log_) return;
    log_ = std::make_unique<RunLog>(*sim_, dir_);
    columns_ = splitHeader(log_->header());
    values_.reserve(columns_.size() * static_cast<std::size_t>(sim_->cycles() - sim_->cycle()));
    log_->setValueSink(&values_);
  }
  // One cycle into the RunLog, which writes log.csv and hands us the row's numbers. Should a
  // row's numbers not match the header (a column written around RunLog's value sink), the log
  // is read from log.csv instead: slower, the same values.
  void record(const StepRecord& r) {
    const std::size_t before = values_.size();
    log_->record(r);
    if (values_.size() - before != columns_.size()) direct_ = false;
  }
  py::object currentLog() {
    if (direct_) return makeLog(columns_, values_, summary(), directory());
    if (dir_.empty())
      throw std::runtime_error("log: a row of the log had another number of values than the header's " +
                               std::to_string(columns_.size()) + " columns (a column written around RunLog's value "
                               "sink); with out=DIR the log is read from DIR/log.csv instead");
    reader_.read(logPath());
    return makeLog(reader_, summary(), directory());
  }
  void finish() {
    if (summary_.empty()) summary_ = log_->finish(tf_.path);
  }
  std::string logPath() const { return dir_ + (summary_.empty() ? "/log.csv.partial" : "/log.csv"); }

  PyTask task_;
  TaskFile tf_;
  std::shared_ptr<const std::vector<int>> estimated_;
  std::unique_ptr<Simulator> sim_;
  std::unique_ptr<RunLog> log_;
  LogReader reader_;
  std::vector<std::string> columns_;
  std::vector<double> values_;
  bool direct_ = true;
  std::string dir_, summary_;
  bool measured_ = false;
  Mode mode_ = Mode::None;
  std::atomic<bool> busy_{false};
  int redraws_ = 0;
  double t_ = 0;
  Eigen::VectorXd q_, q_meas_, qdot_, z_, chiu_true_;
};

}  // namespace

void bindSimulator(py::module_& m) {
  m.def(
      "_read_log",
      [](const std::string& path) {
        LogReader r;
        {
          py::gil_scoped_release release;
          r.read(path);
        }
        return makeLog(r, py::none(), py::none());
      },
      py::arg("path"), "A log.csv as an itasc.Log (the module's reader; tests and benchmarks).");
  py::class_<PySimulator>(
      m, "Simulator",
      "The simulator of section VI, as `itasc run`: a true world (its own chi_u), a velocity-controlled robot (q "
      "integrated from qdot at dt, explicit Euler), encoders and lasers with their noise, and the task's Controller. "
      "Either run it (run(), or step() one cycle at a time; both log every cycle as log.csv does), or drive it as "
      "a plant for a controller of your own (measure(), apply()). Times in s, joints in rad or m.")
      .def(py::init<const PyTask&, std::optional<std::uint64_t>, std::optional<double>, std::optional<double>,
                    std::optional<std::string>, bool>(),
           py::arg("task"), py::arg("seed") = py::none(), py::arg("dt") = py::none(), py::arg("duration") = py::none(),
           py::arg("out") = py::none(), py::arg("draw_initial_estimate") = false,
           "seed, dt (s), duration (s) override the task's simulation section as `itasc run --seed/--dt/--duration` do; "
           "out: a directory for log.csv and summary.json, as `itasc run --out` writes them (default None: no files, the "
           "log in memory only); "
           "draw_initial_estimate: start the estimator from a draw of the prior, as `--draw-initial-estimate`. "
           "Raises ConfigError with the command line's message.")
      .def("run", &PySimulator::run,
           "Runs the remaining cycles to the duration (the GIL is released meanwhile) and returns the Log of the whole "
           "run (itasc.Log: the columns of log.csv as NumPy arrays, the summary).")
      .def("step", &PySimulator::step,
           "One cycle: sense at time t, the controller's step, the world moves on by dt. Returns a dict of copies: t "
           "(s), q (true joint positions), q_meas (what the controller saw), qdot (the command), z (readings, NaN: "
           "none), true_uncertainty (the true chi_u), status (CycleStatus). A loop of step() gives the cycles of "
           "run(), bit for bit. ValueError once every cycle has run.")
      .def("log", &PySimulator::log,
           "The Log of the cycles run so far (its summary once the run is complete, else None).")
      .def("measure", &PySimulator::measure,
           "Plant mode: senses at time t; returns (q_meas, z), copies: encoder values (rad or m) and readings (one per "
           "task measurement, NaN: none). Call apply(qdot) next.")
      .def("apply", &PySimulator::apply, py::arg("qdot"),
           "Plant mode: the true world moves on by dt with joint velocities qdot (1-D, rad/s or m/s, finite).")
      .def_property_readonly("time", [](PySimulator& s) { return s.sim().time(); }, "Time of the next cycle (s).")
      .def_property_readonly("cycle", [](PySimulator& s) { return s.sim().cycle(); }, "Index of the next cycle.")
      .def_property_readonly("cycles", [](PySimulator& s) { return s.sim().cycles(); },
                             "Cycles of the run: round(duration / dt) + 1.")
      .def_property_readonly("done", [](PySimulator& s) { return s.sim().done(); }, "Whether every cycle has run.")
      .def_property_readonly("dt", [](PySimulator& s) { return s.sim().options().dt; }, "Time step (s).")
      .def_property_readonly("seed", [](PySimulator& s) { return s.sim().options().seed; })
      .def_property_readonly("task", &PySimulator::task)
      .def_property_readonly("initial_estimate_redraws", &PySimulator::redraws,
                             "Infeasible initial estimates redrawn (draw_initial_estimate).")
      .def_property_readonly("true_joints", [](PySimulator& s) { return toArray(s.sim().trueJoints()); },
                             "The robot's true joint positions now (rad or m), a copy.")
      .def_property_readonly("true_uncertainty", [](PySimulator& s) { return toArray(s.sim().trueChiu()); },
                             "The true world's chi_u now (m or rad), a copy.")
      .def_property_readonly("estimate", [](PySimulator& s) { return estimateObject(s.sim().controller()); },
                             "The Simulator's own controller's estimate now (an Estimate of copies).");

  m.def(
      "batch",
      [](const PyTask& task, int runs, std::uint64_t seed, int jobs, std::optional<double> duration, double prior_scale,
         bool draw_initial_estimates) {
        const TaskFile tf = withOverrides(*task.file, std::nullopt, std::nullopt, duration);
        BatchOptions o;
        o.runs = runs;
        o.seed = seed;
        o.jobs = jobs;
        o.prior_scale = prior_scale;
        o.draw_initial_estimates = draw_initial_estimates;
        BatchResult r;
        {
          py::gil_scoped_release release;
          withTaskPath(tf, [&] { return Simulator(tf.task, tf.simulation).cycles(); });
          r = runBatch(tf, o);
        }
        const py::object loads = py::module_::import("json").attr("loads");
        py::list out;
        for (const auto& line : r.run_summaries) out.append(loads(line));
        return out;
      },
      py::arg("task"), py::arg("runs"), py::arg("seed") = 1, py::arg("jobs") = 0, py::arg("duration") = py::none(),
      py::arg("prior_scale") = 1.0, py::arg("draw_initial_estimates") = true,
      "Monte-Carlo runs, as `itasc batch`: run i uses seed + i and (draw_initial_estimates) an initial estimate drawn "
      "from the prior (sigma times prior_scale) around the truth. jobs: threads (0: all cores); the results do not "
      "depend on it. duration (s) overrides the task's. Returns one dict per run, in run order, as the lines of "
      "runs.jsonl. The GIL is released while the runs run.");
}

}  // namespace itasc::python
