#include "itasc/io/view_log.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "itasc/error.hpp"
#include "itasc/task/feature_kind.hpp"

namespace itasc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Index of the last segment before the first segment of submotion `s` or later (-1: none
// before it, the frame is o1).
int lastSegmentBefore(const VirtualKinematicChain& f, int s) {
  for (int k = 0; k < f.chain.size(); ++k) {
    const int c = f.chain[k].coordinate;
    if (c >= 0 && f.submotion[static_cast<std::size_t>(c)] >= s) return k - 1;
  }
  return f.chain.size() - 1;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the robot's URDF file for the view data");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const char* kPoseSuffix[12] = {"r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22", "px", "py", "pz"};
}  // namespace

ViewLog::ViewLog(const Simulator& sim, const std::string& dir, const std::string& urdf_path, double rate)
    : sim_(sim), dir_(dir), decimator_(rate), truth_robot_(sim.task().robot) {
  using nlohmann::json;
  const Task& t = sim.task();
  for (const auto& o : t.objects) {
    chains_.emplace_back(o.chain);
    truth_chains_.emplace_back(o.chain);
  }
  for (const auto& f : t.features) {
    feature_chains_.emplace_back(f.chain);
    f1_end_.push_back(lastSegmentBefore(f, 2));
    f2_end_.push_back(lastSegmentBefore(f, 3));
  }
  lasers_ = sim.laserFeatures();
  const auto& est = sim.controller().estimatedIndices();
  for (int o = 0; o < static_cast<int>(t.objects.size()); ++o) {
    bool has = false;
    const auto& ch = t.objects[static_cast<std::size_t>(o)].chain;
    for (int k = 0; k < ch.size(); ++k)
      for (int e : est) has = has || ch[k].coordinate == e;
    if (has) cov_objects_.push_back(o);
  }
  J_.resize(6, t.numUncertain());
  J_est_.resize(6, static_cast<Eigen::Index>(est.size()));
  cov_.resize(6, 6);

  // The scene.
  json j;
  j["format"] = "itasc-view-scene 1";
  j["task"] = t.name;
  j["dt_s"] = sim.options().dt;
  j["frame_rate_hz"] = rate;
  json r;
  r["name"] = t.robot.name();
  r["urdf_file"] = urdf_path;
  r["urdf"] = readFile(urdf_path);
  r["base"] = t.robot.baseLink();
  r["tip"] = t.robot.tipLink();
  r["links"] = t.robot.linkNames();
  json joints = json::array();
  for (const auto& jt : t.robot.joints()) joints.push_back(jt.name);
  r["joints"] = joints;
  j["robot"] = r;
  json objs = json::array();
  for (int o = 0; o < static_cast<int>(t.objects.size()); ++o) {
    const auto& ob = t.objects[static_cast<std::size_t>(o)];
    const bool cov = std::find(cov_objects_.begin(), cov_objects_.end(), o) != cov_objects_.end();
    objs.push_back({{"name", ob.name}, {"parent", ob.parent}, {"covariance", cov}});
  }
  j["objects"] = objs;
  json feats = json::array();
  for (int f = 0; f < t.numFeatures(); ++f) {
    const auto& fe = t.features[static_cast<std::size_t>(f)];
    json jf;
    jf["name"] = fe.name;
    jf["type"] = fe.typeName();
    jf["o1"] = t.objects[static_cast<std::size_t>(fe.o1)].name;
    jf["o2"] = t.objects[static_cast<std::size_t>(fe.o2)].name;
    jf["radius"] = fe.radius;
    jf["laser"] = std::find(lasers_.begin(), lasers_.end(), f) != lasers_.end();
    jf["coordinates"] = fe.coordinate_names;
    json ms = json::array();
    for (const auto& m : t.measurements)
      if (m.feature == f) ms.push_back(m.name);
    jf["measurements"] = ms;
    json cs = json::array();
    for (const auto& c : t.constraints)
      if (c.output.kind == Output::Kind::Feature && c.output.feature == f)
        cs.push_back({{"name", c.name}, {"coordinate", fe.coordinate_names[static_cast<std::size_t>(c.output.coordinate)]}});
    jf["constraints"] = cs;
    feats.push_back(jf);
  }
  j["features"] = feats;
  json us = json::array();
  for (int i = 0; i < t.numUncertain(); ++i) {
    const auto& u = t.uncertainty[static_cast<std::size_t>(i)];
    bool angle = false;
    for (const auto& o : t.objects)
      for (int k = 0; k < o.chain.size(); ++k)
        if (o.chain[k].coordinate == i) angle = o.chain[k].type == MotionType::Revolute;
    us.push_back({{"name", u.name}, {"estimated", u.estimated}, {"unit", angle ? "rad" : "m"}});
  }
  j["uncertainty"] = us;
  {
    std::ofstream js(dir_ + "/view_scene.json.partial", std::ios::binary | std::ios::trunc);
    js << j.dump(1) << "\n";
    if (!js) throw ConfigError(dir_ + "/view_scene.json.partial: write failed");
  }

  out_.open(dir_ + "/view_frames.csv.partial", std::ios::binary | std::ios::trunc);
  if (!out_) throw ConfigError(dir_ + "/view_frames.csv.partial: cannot open for writing");
  std::string h = "t";
  auto pose = [&](const std::string& prefix) {
    for (const char* s : kPoseSuffix) h += "," + prefix + "_" + s;
  };
  for (int k = 0; k < t.robot.chain().size(); ++k) pose("link_" + t.robot.segmentLink(k));
  for (const auto& o : t.objects) pose("obj_" + o.name);
  for (const auto& o : t.objects) pose("true_" + o.name);
  for (const auto& f : t.features) {
    pose("f1_" + f.name);
    pose("f2_" + f.name);
  }
  for (int f : lasers_) {
    const std::string& n = t.features[static_cast<std::size_t>(f)].name;
    h += ",dspot_" + n + "_x,dspot_" + n + "_y,dspot_" + n + "_z";
  }
  for (int o : cov_objects_)
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b)
        h += ",cov_" + t.objects[static_cast<std::size_t>(o)].name + "_" + std::to_string(a) + std::to_string(b);
  out_ << h << "\n";
  line_.reserve(1 << 14);
}

void ViewLog::put(double v) {
  line_.push_back(',');
  if (!std::isfinite(v)) return;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  line_.append(buf, r.ptr);
}

void ViewLog::putPose(const Pose& X) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) put(X.R(a, b));
  for (int a = 0; a < 3; ++a) put(X.p[a]);
}

void ViewLog::record(const StepRecord& r) {
  if (!decimator_.keep(r.t)) return;
  const Task& t = sim_.task();
  const Controller& ctl = sim_.controller();
  const RobotData& model_robot = ctl.robotData();
  const bool truth = r.chiu_true != nullptr;
  line_.clear();
  {
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, r.t);
    line_.append(buf, res.ptr);
  }
  forwardKinematics(t.robot, *r.q, truth_robot_);
  for (int k = 0; k < t.robot.chain().size(); ++k) putPose(linkPose(truth_robot_, k));
  const std::size_t no = t.objects.size();
  std::vector<Pose>& est = est_poses_;
  std::vector<Pose>& tru = true_poses_;
  est.resize(no);
  tru.resize(no);
  for (std::size_t o = 0; o < no; ++o) {
    const ObjectFrame& ob = t.objects[o];
    est[o] = forwardKinematics(ob.chain, ctl.chiu().data(), linkPose(model_robot, ob.link), chains_[o]);
    putPose(est[o]);
  }
  for (std::size_t o = 0; o < no; ++o) {
    const ObjectFrame& ob = t.objects[o];
    if (truth) {
      tru[o] = forwardKinematics(ob.chain, r.chiu_true->data(), linkPose(truth_robot_, ob.link), truth_chains_[o]);
      putPose(tru[o]);
    } else {
      for (int k = 0; k < 12; ++k) put(kNaN);
    }
  }
  for (int f = 0; f < t.numFeatures(); ++f) {
    const auto& fe = t.features[static_cast<std::size_t>(f)];
    ChainData& cd = feature_chains_[static_cast<std::size_t>(f)];
    const Pose& X_W_O1 = est[static_cast<std::size_t>(fe.o1)];
    forwardKinematics(fe.chain, ctl.chif(f).data(), X_W_O1, cd);
    const int e1 = f1_end_[static_cast<std::size_t>(f)], e2 = f2_end_[static_cast<std::size_t>(f)];
    putPose(e1 < 0 ? X_W_O1 : cd.X_W_frame[static_cast<std::size_t>(e1)]);
    putPose(e2 < 0 ? X_W_O1 : cd.X_W_frame[static_cast<std::size_t>(e2)]);
  }
  for (int f : lasers_) {
    const auto& fe = t.features[static_cast<std::size_t>(f)];
    Vector6 c = ctl.chif(f);
    for (int i = 0; i < t.numConstraints(); ++i) {
      const auto& con = t.constraints[static_cast<std::size_t>(i)];
      if (con.output.kind == Output::Kind::Feature && con.output.feature == f &&
          fe.kind->surfaceScale(fe, con.output.coordinate) > 0)
        c[con.output.coordinate] = ctl.yd()[i];
    }
    ChainData& cd = feature_chains_[static_cast<std::size_t>(f)];
    const Pose& X_W_O1 = (truth ? tru : est)[static_cast<std::size_t>(fe.o1)];
    forwardKinematics(fe.chain, c.data(), X_W_O1, cd);
    const int e1 = f1_end_[static_cast<std::size_t>(f)];
    const Eigen::Vector3d p = e1 < 0 ? X_W_O1.p : cd.X_W_frame[static_cast<std::size_t>(e1)].p;
    for (int a = 0; a < 3; ++a) put(p[a]);
  }
  const auto& ei = ctl.estimatedIndices();
  for (int o : cov_objects_) {
    const ObjectFrame& ob = t.objects[static_cast<std::size_t>(o)];
    const Pose& X = est[static_cast<std::size_t>(o)];
    // chains_[o] holds this cycle's evaluation at the estimate (above).
    J_.setZero();
    addJacobian(ob.chain, chains_[static_cast<std::size_t>(o)], ob.chain.size() - 1, X.p, 1.0, J_);
    for (std::size_t k = 0; k < ei.size(); ++k) {
      const auto col = J_.col(ei[k]);
      J_est_.col(static_cast<Eigen::Index>(k)).head<3>() = X.R.transpose() * col.head<3>();
      J_est_.col(static_cast<Eigen::Index>(k)).tail<3>() = X.R.transpose() * col.tail<3>();
    }
    cov_ = J_est_ * ctl.estimator()->covariance() * J_est_.transpose();
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b) put(cov_(a, b));
  }
  line_.push_back('\n');
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

void ViewLog::finish() {
  out_.close();
  if (!out_) throw ConfigError(dir_ + "/view_frames.csv.partial: write failed");
  std::filesystem::rename(dir_ + "/view_scene.json.partial", dir_ + "/view_scene.json");
  std::filesystem::rename(dir_ + "/view_frames.csv.partial", dir_ + "/view_frames.csv");
}

}  // namespace itasc
