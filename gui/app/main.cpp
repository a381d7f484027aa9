// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc-gui: the Qt front end. With --offscreen it runs without a display (CI, reports):
// --autostart --quit-when-done run the session the flags describe and write --screenshot,
// --plots, --summary-json (the summary of `rlgc bench` with the same flags) and --stats-json.
// `rlgc-gui render FILE.json --plots DIR` draws a session's or a calibration's JSON.
#include <QApplication>
#include <QDir>
#include <QFile>
#include <QFont>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTimer>
#include <qcustomplot.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "main_window.hpp"
#include "rlgc/core/version.hpp"
#include "turnaround_table_view.hpp"
#include "rlgc/frontend/bench_flags.hpp"
#include "rlgc/frontend/usage_error.hpp"
#include "rlgc/gui/plots.hpp"
#include "rlgc/session/session_error.hpp"

namespace {

using namespace rlgc;

constexpr double kMaxRefresh_hz = 30.0;

struct GuiOptions {
  frontend::BenchFlags session;
  bool offscreen = false;
  bool autostart = false;
  bool quit_when_done = false;
  std::string size = "1600x1000";
  std::string screenshot;
  std::string plots;
  std::string summary_json;
  std::string stats_json;
  double refresh_hz = 25.0;
  bool dark = false;
  // render
  std::string render_file;
  // table
  std::string table_file;
  double table_from_s = 0.0;
  double table_to_s = 60.0;
  int table_gyro = -1;
};

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0;
  int h = 0;
  if (std::sscanf(s.c_str(), "%dx%d", &w, &h) != 2 || w < 200 || h < 150 || w > 10000 || h > 10000) {
    throw frontend::UsageError("--size must be WxH in pixels, e.g. 1600x1000 (got '" + s + "')");
  }
  return {w, h};
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::min(p * static_cast<double>(v.size()), static_cast<double>(v.size() - 1)));
  return v[i];
}

bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  return static_cast<bool>(out);
}

/// rlgc-gui render: the plots of a summary (bench/replay --json) or a calibration report.
int render(const GuiOptions& o) {
  const auto [w, h] = parse_size(o.size);
  QFile f(QString::fromStdString(o.render_file));
  if (!f.open(QIODevice::ReadOnly)) {
    std::fprintf(stderr, "rlgc-gui: error: cannot read %s\n", o.render_file.c_str());
    return 2;
  }
  const QJsonDocument doc = QJsonDocument::fromJson(f.readAll());
  if (!doc.isObject()) {
    std::fprintf(stderr, "rlgc-gui: error: %s is not JSON\n", o.render_file.c_str());
    return 2;
  }
  if (o.plots.empty()) {
    std::fprintf(stderr, "rlgc-gui: error: --plots DIR is needed\n");
    return 2;
  }
  QDir().mkpath(QString::fromStdString(o.plots));
  const gui::PlotStyle style = gui::PlotStyle::make(o.dark);
  const QJsonObject root = doc.object();
  // A summary keeps its gyros at "gyros" (bench) or at the top (simulate, replay).
  QJsonArray gyros = root["gyros"].toArray();
  if (gyros.isEmpty() && root.contains("allan_compensated")) gyros.append(root);
  int written = 0;
  if (!gyros.isEmpty() && gyros[0].toObject().contains("rows")) {
    // A calibration report: the heat maps.
    const session::SessionConfig no_session;  // (named: GCC 12 warns falsely on the temporary)
    gui::MainWindow window(no_session, 25.0, o.dark);
    if (const auto why = window.load_calibration(QString::fromStdString(o.render_file))) {
      std::fprintf(stderr, "rlgc-gui: error: %s\n", why->toStdString().c_str());
      return 2;
    }
    for (const QString& p : window.save_plots(QString::fromStdString(o.plots), w, h)) {
      if (p.contains("calibration")) {
        std::printf("%s\n", p.toStdString().c_str());
        ++written;
      }
    }
    return written > 0 ? 0 : 1;
  }
  std::vector<gui::AllanCurves> curves;
  for (const QJsonValue& gv : gyros) {
    const QJsonObject g = gv.toObject();
    gui::AllanCurves c;
    c.serial = g["serial"].toString().toStdString();
    for (int which = 0; which < 2; ++which) {
      const QJsonObject a = g[which == 0 ? "allan_uncompensated" : "allan_compensated"].toObject();
      const QJsonArray tau = a["tau_s"].toArray();
      const QJsonArray dev = a["oadev_deg_per_h"].toArray();
      const QJsonArray lo = a["oadev_lo_deg_per_h"].toArray();
      const QJsonArray hi = a["oadev_hi_deg_per_h"].toArray();
      std::vector<AllanPoint>& pts = which == 0 ? c.uncompensated : c.compensated;
      for (int i = 0; i < tau.size(); ++i) {
        AllanPoint p;
        p.tau_s = tau[i].toDouble();
        p.oadev = dev[i].toDouble();
        p.oadev_lo = i < lo.size() ? lo[i].toDouble() : p.oadev;
        p.oadev_hi = i < hi.size() ? hi[i].toDouble() : p.oadev;
        pts.push_back(p);
      }
    }
    if (g["arw_allan_uncompensated_deg_rth"].isDouble()) c.arw_uncompensated_deg_rth = g["arw_allan_uncompensated_deg_rth"].toDouble();
    if (g["arw_allan_compensated_deg_rth"].isDouble()) c.arw_compensated_deg_rth = g["arw_allan_compensated_deg_rth"].toDouble();
    // The intervals, where the summary has them (older summaries do not).
    const auto interval = [&](const char* lo, const char* hi) -> std::optional<std::array<double, 2>> {
      if (!g[lo].isDouble() || !g[hi].isDouble()) return std::nullopt;
      return std::array<double, 2>{g[lo].toDouble(), g[hi].toDouble()};
    };
    c.arw_uncompensated_95_deg_rth = interval("arw_allan_uncompensated_lo_deg_rth", "arw_allan_uncompensated_hi_deg_rth");
    c.arw_compensated_95_deg_rth = interval("arw_allan_compensated_lo_deg_rth", "arw_allan_compensated_hi_deg_rth");
    curves.push_back(c);
  }
  QCustomPlot allan;
  allan.resize(w, h);
  gui::AllanPlot plot(allan, style);
  plot.draw(curves);
  const QString path = QDir(QString::fromStdString(o.plots)).filePath("allan.png");
  if (!gui::save_png(allan, path, w, h)) return 1;
  std::printf("%s\n", path.toStdString().c_str());
  // The angle, when the summary carries its series.
  QCustomPlot angle;
  angle.resize(w, h);
  gui::style_plot(angle, style, "Dither-free angle less its mean rate, uncompensated and compensated", "card time (s)",
                  "angle less its mean rate (arcsec)");
  angle.legend->setVisible(true);
  int traces = 0;
  for (int g = 0; g < gyros.size(); ++g) {
    const QJsonObject s = gyros[g].toObject()["angle_series"].toObject();
    const QJsonArray t = s["time_s"].toArray();
    if (t.size() < 2) continue;
    // As the window does: the compensated angle's mean rate (its random walk is the smaller)
    // is the input rate, removed from both.
    const QJsonArray vc = s["compensated_deg"].toArray();
    if (vc.size() < 2) continue;
    const double rate = (vc[vc.size() - 1].toDouble() - vc[0].toDouble()) / (t[t.size() - 1].toDouble() - t[0].toDouble());
    for (int which = 0; which < 2; ++which) {
      const QJsonArray v = s[which == 0 ? "uncompensated_deg" : "compensated_deg"].toArray();
      QVector<double> x, y;
      for (int i = 0; i < t.size() && i < v.size(); ++i) {
        x.push_back(t[i].toDouble());
        y.push_back((v[i].toDouble() - v[0].toDouble() - rate * (t[i].toDouble() - t[0].toDouble())) * 3600.0);
      }
      QCPGraph* graph = angle.addGraph();
      graph->setName(gyros[g].toObject()["serial"].toString() + (which == 0 ? " uncompensated" : " compensated"));
      graph->setPen(QPen(which == 0 ? style.uncompensated(static_cast<std::size_t>(g)) : style.compensated(static_cast<std::size_t>(g)), 2));
      graph->setData(x, y, true);
      ++traces;
    }
  }
  if (traces > 0) {
    angle.rescaleAxes();
    const QString apath = QDir(QString::fromStdString(o.plots)).filePath("angle-detrended.png");
    if (gui::save_png(angle, apath, w, h)) std::printf("%s\n", apath.toStdString().c_str());
  }
  return 0;
}

}  // namespace

/// Qt's own chatter that says nothing to a user (the offscreen platform cannot resize a
/// window from hints; the runtime directory is made for us) stays out of the output.
QtMessageHandler g_qt_default_handler = nullptr;

void quiet_messages(QtMsgType type, const QMessageLogContext& context, const QString& message) {
  if (type == QtDebugMsg || message.contains("propagateSizeHints") || message.contains("XDG_RUNTIME_DIR") ||
      message.contains("runtime directory")) {
    return;
  }
  if (g_qt_default_handler != nullptr) {
    g_qt_default_handler(type, context, message);
  } else {
    std::fprintf(stderr, "%s\n", message.toLocal8Bit().constData());
  }
}

int main(int argc, char** argv) {
  CLI::App app{"rlgc-gui: the Qt front end of rlgc (live angle, Allan deviation, turnarounds, calibration)"};
  app.set_version_flag("--version", std::string(kSoftwareVersion));
  GuiOptions o;
  o.session.add(app);
  app.add_flag("--offscreen", o.offscreen, "no display: render offscreen (CI, reports)");
  app.add_flag("--autostart", o.autostart, "start the session at once");
  app.add_flag("--quit-when-done", o.quit_when_done, "quit when the session ends, after writing the outputs");
  app.add_option("--size", o.size, "window size WxH (pixels)")->capture_default_str();
  app.add_option("--screenshot", o.screenshot, "when done: the whole window as PNG");
  app.add_option("--plots", o.plots, "when done: each plot as its own PNG in this directory");
  app.add_option("--summary-json", o.summary_json, "when done: the session's summary (as rlgc bench --json)");
  app.add_option("--stats-json", o.stats_json, "when done: frame times, points drawn, RSS");
  app.add_option("--refresh", o.refresh_hz, "replots per second (at most 30)")->capture_default_str();
  app.add_flag("--dark", o.dark, "the dark palette");
  CLI::App* render_cmd = app.add_subcommand("render", "Draw the plots of a summary or calibration JSON (no session)");
  render_cmd->add_option("FILE", o.render_file, "summary JSON (rlgc bench/replay --json) or calib-report.json")->required();
  render_cmd->add_option("--plots", o.plots, "directory for the PNGs")->required();
  render_cmd->add_option("--size", o.size, "WxH (pixels)")->capture_default_str();
  render_cmd->add_flag("--dark", o.dark, "the dark palette");
  CLI::App* table_cmd = app.add_subcommand(
      "table", "Show a recording's turnaround table for a span of card time (with --screenshot: save it and quit)");
  table_cmd->add_option("FILE", o.table_file, "recording (.rlg)")->required();
  table_cmd->add_option("--from", o.table_from_s, "start of the span, card time (s)")->capture_default_str();
  table_cmd->add_option("--to", o.table_to_s, "end of the span, card time (s)")->capture_default_str();
  table_cmd->add_option("--gyro", o.table_gyro, "only this gyro (default: every gyro)");
  table_cmd->add_option("--screenshot", o.screenshot, "the view as PNG, then quit");
  table_cmd->add_option("--size", o.size, "WxH (pixels)")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const bool rendering = render_cmd->parsed();
  const bool tabling = table_cmd->parsed();
  // The platform must be chosen before the application exists.
  if (o.offscreen || rendering || (tabling && !o.screenshot.empty())) qputenv("QT_QPA_PLATFORM", "offscreen");
  g_qt_default_handler = qInstallMessageHandler(quiet_messages);
  QApplication qt(argc, argv);
  QApplication::setOrganizationName("rlgc");
  QApplication::setApplicationName("rlgc-gui");
  QApplication::setFont(QFont("DejaVu Sans", 10));
  try {
    if (rendering) return render(o);
    if (tabling) {
      const auto [w, h] = parse_size(o.size);
      gui::TurnaroundTableView view;
      view.resize(w, h);
      const auto why = view.show_span(QString::fromStdString(o.table_file), o.table_from_s, o.table_to_s,
                                      o.table_gyro < 0 ? std::nullopt : std::optional<int>(o.table_gyro));
      std::printf("%s\n", view.figures_text().toStdString().c_str());
      if (why) return 2;
      view.show();
      if (o.screenshot.empty()) return QApplication::exec();
      return view.grab().save(QString::fromStdString(o.screenshot)) ? 0 : 1;
    }
    if (!(o.refresh_hz > 0.0 && o.refresh_hz <= kMaxRefresh_hz)) throw frontend::UsageError("--refresh must be in (0, 30] Hz");
    // Not a structured binding: the lambda below captures the two, which clang 14 refuses
    // for bindings (a C++20 change it lacks).
    const auto size = parse_size(o.size);
    const int w = size.first;
    const int h = size.second;
    session::SessionConfig config = o.session.to_config();
    gui::MainWindow window(config, o.refresh_hz, o.dark);
    window.resize(w, h);
    window.show();
    int status = 0;
    if (o.quit_when_done) {
      QObject::connect(&window, &gui::MainWindow::session_ended, &window, [&] {
        if (!window.summary()) status = 1;
        window.frame();
        if (!o.screenshot.empty() && !window.grab().save(QString::fromStdString(o.screenshot))) status = 1;
        if (!o.plots.empty()) {
          const auto files = window.save_plots(QString::fromStdString(o.plots), w, h);
          for (const QString& f : files) std::printf("plot          %s\n", f.toStdString().c_str());
        }
        if (!o.summary_json.empty() && window.summary() &&
            !write_file(o.summary_json, window.summary()->to_json().dump(2) + "\n")) {
          status = 1;
        }
        if (!o.stats_json.empty()) {
          const gui::FrameStats& s = window.frame_stats();
          nlohmann::json rss = nlohmann::json::array();
          for (const auto& [t, mb] : s.rss_mb) rss.push_back({{"wall_s", t}, {"rss_mb", mb}});
          // The extent of each error-against-truth trace (simulated sources): how far the
          // angle strayed from the truth, uncompensated and compensated.
          nlohmann::json extents = nlohmann::json::array();
          for (const gui::GyroSeries& g : window.model().gyros()) {
            if (!g.has_truth || g.error_compensated_arcsec.empty()) continue;
            auto extent = [](const gui::SeriesPyramid& p) {
              const auto [lo, hi] = p.value_range(p.first_t(), p.last_t());
              return hi - lo;
            };
            extents.push_back({{"serial", g.serial},
                               {"uncompensated_arcsec", extent(g.error_uncompensated_arcsec)},
                               {"compensated_arcsec", extent(g.error_compensated_arcsec)}});
          }
          const nlohmann::json j{{"error_extent", extents},
                                 {"frames", s.frame_ms.size()},
                                 {"frame_ms_p50", percentile(s.frame_ms, 0.50)},
                                 {"frame_ms_p99", percentile(s.frame_ms, 0.99)},
                                 {"frame_ms_max", percentile(s.frame_ms, 1.0)},
                                 {"most_points_in_a_trace", s.most_points},
                                 {"plot_width_px", s.plot_width_px},
                                 {"model_mb", static_cast<double>(window.model().bytes()) / 1048576.0},
                                 {"rss_timeline", rss}};
          if (!write_file(o.stats_json, j.dump(2) + "\n")) status = 1;
        }
        std::printf("status        %s\n", window.status_text().toStdString().c_str());
        QApplication::exit(status);
      });
    }
    if (o.autostart) {
      QTimer::singleShot(0, &window, [&] {
        if (!window.start_session() && o.quit_when_done) QApplication::exit(1);
      });
    }
    return QApplication::exec() == 0 ? status : 1;
  } catch (const frontend::UsageError& e) {
    std::fprintf(stderr, "rlgc-gui: error: %s\n", e.what());
    return 2;
  } catch (const session::SessionError& e) {
    std::fprintf(stderr, "rlgc-gui: error: %s\n", frontend::name_flag(app, e.what()).c_str());
    return 2;
  }
}
