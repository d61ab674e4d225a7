// itasc view DIR: DIR/view.html, the browser replay of a run (viewer/README.md).
//
// Reads DIR/log.csv, DIR/view_frames.csv and DIR/view_scene.json (written by itasc run,
// io/view_log.hpp), keeps the rows of view_frames.csv (at most 60 per simulated second) and
// log.csv's rows at the same t, and writes one HTML file with the viewer's bundle
// (viewer/src, built by npm + esbuild at build time) and the data inline: it opens from
// file:// with no network. Errors (missing or cut-short files, no bundle) write nothing.
#include "commands.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "itasc/error.hpp"

namespace itasc::cli {

namespace {
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> f;
  std::size_t a = 0;
  while (true) {
    const std::size_t b = line.find(',', a);
    f.push_back(line.substr(a, b == std::string_view::npos ? std::string_view::npos : b - a));
    if (b == std::string_view::npos) break;
    a = b + 1;
  }
  return f;
}

double number(std::string_view s, const std::string& where) {
  if (s.empty()) return kNaN;  // no value
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw ConfigError(where + ": '" + std::string(s) + "' is not a number");
  return v;
}

// A CSV file of itasc's logs: a header, rows of exactly as many fields, every line ended by a
// newline. `keep(t_text)` selects the rows that are parsed into numbers.
struct Table {
  std::string path;
  std::vector<std::string> header;
  std::map<std::string, int> column;
  std::vector<std::string> t_text;         // of the kept rows
  std::vector<std::vector<double>> rows;   // kept rows (text columns health_*: NaN)
  std::vector<std::string> raw;            // kept rows as text
  long lines = 0;                          // data rows in the file
  std::string last_t;                      // t of the file's last row

  int col(const std::string& name) const {
    const auto it = column.find(name);
    return it == column.end() ? -1 : it->second;
  }
};

template <class Keep>
Table readTable(const std::string& path, const std::string& what, Keep keep) {
  Table tb;
  tb.path = path;
  const std::string text = slurp(path);
  if (text.empty()) throw ConfigError(path + ": empty file: the " + what + " is cut short (no header)");
  if (text.back() != '\n')
    throw ConfigError(path + ": the last line does not end with a newline: the " + what +
                      " is cut short (the run did not finish, or the file was truncated)");
  std::string_view all(text);
  std::size_t pos = all.find('\n');
  for (auto h : split(all.substr(0, pos))) tb.header.emplace_back(h);
  for (std::size_t i = 0; i < tb.header.size(); ++i) tb.column[tb.header[i]] = static_cast<int>(i);
  if (tb.header.empty() || tb.header[0] != "t") throw ConfigError(path + ":1: the first column is not 't'");
  std::vector<char> text_col(tb.header.size(), 0);  // the per-feature health states are words
  for (std::size_t i = 0; i < tb.header.size(); ++i) text_col[i] = tb.header[i].rfind("health_", 0) == 0;
  ++pos;
  long line = 1;
  while (pos < all.size()) {
    const std::size_t end = all.find('\n', pos);
    const std::string_view row = all.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    const auto f = split(row);
    const std::string where = path + ":" + std::to_string(line);
    if (f.size() != tb.header.size())
      throw ConfigError(where + ": " + std::to_string(f.size()) + " fields, expected " + std::to_string(tb.header.size()) +
                        ": the " + what + " is cut short or damaged");
    ++tb.lines;
    tb.last_t = std::string(f[0]);
    if (!keep(f[0])) continue;
    std::vector<double> v(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) v[i] = text_col[i] ? kNaN : number(f[i], where);
    tb.t_text.emplace_back(f[0]);
    tb.raw.emplace_back(row);
    tb.rows.push_back(std::move(v));
  }
  if (tb.lines == 0) throw ConfigError(path + ": no rows: the " + what + " is cut short");
  return tb;
}

std::string base64(const void* data, std::size_t n) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string s;
  s.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const unsigned v = (p[i] << 16) | ((i + 1 < n ? p[i + 1] : 0) << 8) | (i + 2 < n ? p[i + 2] : 0);
    s.push_back(k[(v >> 18) & 63]);
    s.push_back(k[(v >> 12) & 63]);
    s.push_back(i + 1 < n ? k[(v >> 6) & 63] : '=');
    s.push_back(i + 2 < n ? k[v & 63] : '=');
  }
  return s;
}

// Feature health codes (the loop-failure issue's states), as the page colours them.
enum Health { kOk = 0, kDegraded = 1, kDropped = 2, kReacquiring = 3, kHeld = 4 };
int healthCode(const std::string& s) {
  if (s == "ok") return kOk;
  if (s == "degraded") return kDegraded;
  if (s == "dropped") return kDropped;
  if (s == "re-acquiring") return kReacquiring;
  if (s == "held") return kHeld;
  return -1;
}

// Where the viewer's bundle is: $ITASC_VIEWER_BUNDLE, the build tree's, the installed one.
std::string findBundle() {
  if (const char* env = std::getenv("ITASC_VIEWER_BUNDLE")) {
    if (!fs::exists(env)) throw ConfigError(std::string("ITASC_VIEWER_BUNDLE=") + env + ": no such file");
    return env;
  }
#ifdef ITASC_VIEWER_BUNDLE
  if (fs::exists(ITASC_VIEWER_BUNDLE)) return ITASC_VIEWER_BUNDLE;
#endif
  const std::string installed = std::string(ITASC_INSTALL_DATADIR) + "/viewer/viewer.js";
  if (fs::exists(installed)) return installed;
#ifdef ITASC_VIEWER_BUNDLE
  throw ConfigError(std::string("the viewer's bundle ") + ITASC_VIEWER_BUNDLE +
                    " is missing: build it (cmake --build BUILD --target itasc_viewer)");
#else
  throw ConfigError(std::string("the viewer is not built: ITASC_BUILD_VIEWER is OFF in this build (") + ITASC_VIEWER_OFF_REASON +
                    "); install node and npm (scripts/install-deps.sh) and configure again");
#endif
}
}  // namespace

void requireViewer() { (void)findBundle(); }

int runView(const std::string& dir) {
  using nlohmann::json;
  const std::string log_path = dir + "/log.csv", frames_path = dir + "/view_frames.csv",
                    scene_path = dir + "/view_scene.json";
  if (!fs::is_directory(dir)) throw ConfigError(dir + ": no such directory");
  if (!fs::exists(log_path)) throw ConfigError(log_path + ": no such file (run 'itasc run' first)");
  for (const auto& p : {frames_path, scene_path})
    if (!fs::exists(p))
      throw ConfigError(p + ": no such file: the run has no view data (run it again with this version of itasc)");
  json scene;
  try {
    scene = json::parse(slurp(scene_path));
  } catch (const json::exception& e) {
    throw ConfigError(scene_path + ": not valid JSON (" + e.what() + "): cut short or damaged");
  }
  Table frames = readTable(frames_path, "view data", [](std::string_view) { return true; });
  std::map<std::string, std::size_t> wanted;  // t text -> frame index
  for (std::size_t i = 0; i < frames.t_text.size(); ++i) wanted[frames.t_text[i]] = i;
  Table log = readTable(log_path, "log", [&](std::string_view t) { return wanted.count(std::string(t)) > 0; });
  // The frames' rows are rows of the log: each must be there, else the log was cut short.
  std::vector<int> log_row(frames.rows.size(), -1);
  for (std::size_t r = 0; r < log.t_text.size(); ++r) log_row[wanted[log.t_text[r]]] = static_cast<int>(r);
  for (std::size_t i = 0; i < log_row.size(); ++i)
    if (log_row[i] < 0)
      throw ConfigError(log_path + ": no row at t = " + frames.t_text[i] + " s of " + frames_path + " (its last row is at t = " +
                        log.last_t + " s): the log is cut short");
  const std::size_t n = frames.rows.size();
  const std::string bundle_path = findBundle();  // after the inputs: their errors come first

  const auto& robot = scene["robot"];
  const std::size_t nj = robot["joints"].size();
  json channels = json::object();
  auto add = [&](const std::string& name, bool f64, const std::vector<std::string>& cols, const Table& tb, bool from_log) {
    std::vector<int> idx;
    for (const auto& c : cols) {
      const int k = tb.col(c);
      if (k < 0) return false;  // absent: no channel (a log without truth)
      idx.push_back(k);
    }
    bool any = false;
    std::vector<double> d;
    d.reserve(n * idx.size());
    for (std::size_t i = 0; i < n; ++i) {
      const auto& row = tb.rows[from_log ? static_cast<std::size_t>(log_row[i]) : i];
      for (int k : idx) {
        d.push_back(row[static_cast<std::size_t>(k)]);
        any = any || std::isfinite(d.back());
      }
    }
    if (!any) return false;  // empty columns: no value (a log without truth)
    std::string b;
    if (f64) {
      b = base64(d.data(), d.size() * sizeof(double));
    } else {
      std::vector<float> f(d.begin(), d.end());
      b = base64(f.data(), f.size() * sizeof(float));
    }
    channels[name] = {{"type", f64 ? "f64" : "f32"}, {"width", idx.size()}, {"columns", cols}, {"data", b}};
    return true;
  };
  auto poseCols = [](const std::string& prefix) {
    std::vector<std::string> c;
    for (const char* s : {"r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22", "px", "py", "pz"})
      c.push_back(prefix + "_" + s);
    return c;
  };
  auto concat = [](std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  add("t", true, {"t"}, frames, false);
  {
    std::vector<std::string> q;
    for (const auto& j : robot["joints"]) q.push_back("q_" + j.get<std::string>());
    if (!add("q", true, q, log, true)) throw ConfigError(log_path + ": no joint columns q_<joint> for the robot's " + std::to_string(nj) + " joints");
  }
  std::vector<std::string> est, tru, f1, f2, spot, dspot, cov, u_est, u_sig, u_true;
  for (const auto& o : scene["objects"]) {
    const std::string name = o["name"];
    est = concat(est, poseCols("obj_" + name));
    tru = concat(tru, poseCols("true_" + name));
    if (o["covariance"].get<bool>())
      for (int a = 0; a < 6; ++a)
        for (int b = a; b < 6; ++b) cov.push_back("cov_" + name + "_" + std::to_string(a) + std::to_string(b));
  }
  for (const auto& f : scene["features"]) {
    const std::string name = f["name"];
    f1 = concat(f1, poseCols("f1_" + name));
    f2 = concat(f2, poseCols("f2_" + name));
    if (f["laser"].get<bool>())
      for (const char* c : {"_x", "_y", "_z"}) {
        spot.push_back("spot_" + name + c);
        dspot.push_back("dspot_" + name + c);
      }
  }
  for (const auto& u : scene["uncertainty"]) {
    const std::string name = u["name"];
    u_est.push_back("est_" + name);
    u_sig.push_back("sigma_" + name);
    u_true.push_back("true_" + name);
  }
  add("obj", false, est, frames, false);
  add("obj_true", false, tru, frames, false);
  add("f1", false, f1, frames, false);
  add("f2", false, f2, frames, false);
  if (!spot.empty()) {
    add("spot", false, spot, log, true);
    add("dspot", false, dspot, frames, false);
  }
  if (!cov.empty()) add("cov", false, cov, frames, false);
  if (!u_est.empty()) {
    add("est", false, u_est, log, true);
    add("sigma", false, u_sig, log, true);
    add("true", false, u_true, log, true);
  }
  add("cycle_health", false, {"health"}, log, true);

  // Feature health: the log's health_<feature> columns where it has them (ok, degraded,
  // dropped, re-acquiring, held). Where it has not (logs before per-feature health), derived
  // from what it has, in this order: dropped when one of the feature's readings z_<m> is
  // missing, held when the cycle failed (health 2: the robot is held, e.g. by the watchdog for
  // another feature's reading), re-acquiring for 0.5 s after its readings came back, degraded
  // when the cycle was degraded (health 1), else ok. The page says "derived".
  std::string health_source = "log";
  {
    bool from_log = true;
    std::vector<int> hc;
    for (const auto& f : scene["features"]) {
      hc.push_back(log.col("health_" + f["name"].get<std::string>()));
      from_log = from_log && hc.back() >= 0;
    }
    const std::size_t nf = scene["features"].size();
    std::vector<double> flat(n * nf, 0.0);
    if (from_log && nf > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        const auto f = split(log.raw[static_cast<std::size_t>(log_row[i])]);
        for (std::size_t k = 0; k < nf; ++k) {
          const std::string v(f[static_cast<std::size_t>(hc[k])]);
          const int c = healthCode(v);
          if (c < 0)
            throw ConfigError(log_path + ": health_" + scene["features"][k]["name"].get<std::string>() + " = '" + v +
                              "' at t = " + frames.t_text[i] + " s (expected ok, degraded, dropped, re-acquiring or held)");
          flat[i * nf + k] = c;
        }
      }
    } else {
      health_source = "derived";
      const int hcol = log.col("health");
      std::vector<double> back_at(nf, -1e300);
      std::vector<char> was_dropped(nf, 0);
      for (std::size_t i = 0; i < n; ++i) {
        const auto& row = log.rows[static_cast<std::size_t>(log_row[i])];
        const double t = row[0];
        const double h = hcol >= 0 ? row[static_cast<std::size_t>(hcol)] : 0;
        for (std::size_t k = 0; k < nf; ++k) {
          bool dropped = false;
          for (const auto& m : scene["features"][k]["measurements"]) {
            const int c = log.col("z_" + m.get<std::string>());
            if (c >= 0 && !std::isfinite(row[static_cast<std::size_t>(c)])) dropped = true;
          }
          if (was_dropped[k] && !dropped) back_at[k] = t;
          was_dropped[k] = dropped;
          int code = kOk;
          if (dropped) code = kDropped;
          else if (h == 2) code = kHeld;
          else if (t - back_at[k] < 0.5) code = kReacquiring;
          else if (h == 1) code = kDegraded;
          flat[i * nf + k] = code;
        }
      }
    }
    std::vector<float> f(flat.begin(), flat.end());
    std::vector<std::string> cols;
    for (const auto& fe : scene["features"]) cols.push_back("health_" + fe["name"].get<std::string>());
    channels["health"] = {{"type", "f32"}, {"width", nf}, {"columns", cols}, {"data", base64(f.data(), f.size() * sizeof(float))}};
  }

  json data;
  data["format"] = "itasc-view-data 1";
  data["scene"] = scene;
  data["frames"] = n;
  data["log_rows"] = log.lines;
  data["health_source"] = health_source;
  data["channels"] = channels;
  if (fs::exists(dir + "/summary.json")) {
    try {
      const json s = json::parse(slurp(dir + "/summary.json"));
      data["summary"] = {{"duration_s", s.value("duration_s", 0.0)}, {"cycles", s.value("cycles", 0)}};
    } catch (const json::exception&) {
      throw ConfigError(dir + "/summary.json: not valid JSON: cut short or damaged");
    }
  }
  std::string payload = data.dump();
  // Inside <script>: no "</" may close the element early.
  std::string safe;
  safe.reserve(payload.size());
  for (char c : payload) {
    if (c == '<') safe += "\\u003c";
    else safe.push_back(c);
  }
  std::string js = slurp(bundle_path);
  for (std::size_t p = 0; (p = js.find("</script", p)) != std::string::npos;) js.replace(p, 2, "<\\/");

  std::string title = scene.value("task", std::string("run"));
  std::string html;
  html.reserve(safe.size() + js.size() + 4096);
  html += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
          "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
          "style-src 'unsafe-inline'; img-src data: blob:; connect-src data: blob:\">\n<title>itasc view: ";
  for (char c : title) html += (c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c));
  html += "</title>\n</head><body>\n<script type=\"application/json\" id=\"itasc-data\">";
  html += safe;
  html += "</script>\n<script>";
  html += js;
  html += "</script>\n</body></html>\n";

  const std::string out = dir + "/view.html";
  {
    std::ofstream o(out + ".partial", std::ios::binary | std::ios::trunc);
    o << html;
    if (!o) {
      std::error_code ec;
      fs::remove(out + ".partial", ec);
      throw ConfigError(out + ".partial: write failed");
    }
  }
  fs::rename(out + ".partial", out);
  std::printf("itasc: %s (%zu frames of %ld log rows, %.2f MB)\n", out.c_str(), n, log.lines,
              static_cast<double>(html.size()) / 1e6);
  return 0;
}

}  // namespace itasc::cli
