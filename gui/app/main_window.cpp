// SPDX-License-Identifier: GPL-3.0-or-later
#include "main_window.hpp"

#include "turnaround_table_view.hpp"

#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFile>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenuBar>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QSplitter>
#include <QTableWidget>
#include <QTabWidget>
#include <QVBoxLayout>
#include <qcustomplot.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "rlgc/core/analysis/running_figures.hpp"
#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/session/devices.hpp"

namespace rlgc::gui {
namespace {

/// The status column: what the compensator is doing with this gyro's turnarounds.
QString state_of(const rlgc::session::GyroSnapshot& s) {
  switch (s.model_health) {
    case rlgc::ModelHealth::learning: return QStringLiteral("learning");
    case rlgc::ModelHealth::blended: return QStringLiteral("model disagrees: blended");
    case rlgc::ModelHealth::fallback: return QStringLiteral("model fails: fell back");
    case rlgc::ModelHealth::consistent:
    case rlgc::ModelHealth::not_used: break;
  }
  return s.learning ? QStringLiteral("learning") : QStringLiteral("compensating");
}

constexpr double kAllanEvery_s = 3.0;   // the Allan deviation is recomputed this often
constexpr double kRssEvery_s = 5.0;     // the stats' RSS timeline
constexpr double kFollowDefault_s = 60.0;
constexpr int kStopPoll_ms = 20;
constexpr int kColumns = 11;  // the live table: see build_ui

double rss_mb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0;
  long resident = 0;
  in >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1048576.0;
}

QString figure(const std::optional<double>& v, int digits) {
  return v ? QString::number(*v, 'g', digits) : QStringLiteral("n/a");
}

/// An angle turned, to the µdeg (n/a: no angle sample yet).
QString angle_deg(const std::optional<double>& deg) {
  return deg ? QString::number(*deg, 'f', 6) : QStringLiteral("n/a");
}

/// Allan curves for the plot from the running results (rad/s → deg/h).
AllanCurves curves_of(const std::string& serial, const AllanResult& unc, const AllanResult& comp) {
  AllanCurves out;
  out.serial = serial;
  out.uncompensated = to_deg_per_h(unc.curve);
  out.compensated = to_deg_per_h(comp.curve);
  if (unc.noise.arw > 0.0) out.arw_uncompensated_deg_rth = rad_per_rt_s_to_deg_per_rt_h(unc.noise.arw);
  if (comp.noise.arw > 0.0) out.arw_compensated_deg_rth = rad_per_rt_s_to_deg_per_rt_h(comp.noise.arw);
  const auto interval = [](const NoiseTerms& n) -> std::optional<std::array<double, 2>> {
    if (!(n.arw > 0.0 && n.arw_hi > 0.0 && std::isfinite(n.arw_hi))) return std::nullopt;
    return std::array<double, 2>{rad_per_rt_s_to_deg_per_rt_h(n.arw_lo), rad_per_rt_s_to_deg_per_rt_h(n.arw_hi)};
  };
  out.arw_uncompensated_95_deg_rth = interval(unc.noise);
  out.arw_compensated_95_deg_rth = interval(comp.noise);
  return out;
}

/// The calibration report's training ARW over skip × fit, one map per estimator.
std::vector<HeatMapData> heat_maps_of(const QJsonObject& report) {
  std::vector<HeatMapData> out;
  for (const QJsonValue& gv : report["gyros"].toArray()) {
    const QJsonObject g = gv.toObject();
    const QJsonObject chosen = g["chosen"].toObject();
    std::map<std::string, std::map<int, std::map<int, double>>> values;  // estimator → skip → fit
    const double lambda = g["baseline"].toObject()["forgetting"].toDouble();
    for (const QJsonValue& rv : g["rows"].toArray()) {
      const QJsonObject r = rv.toObject();
      if (r["estimator"].toString() == "model" && r["forgetting"].toDouble() != lambda) continue;
      const QJsonValue arw = r["train"].toObject()["arw_deg_rth"];
      values[r["estimator"].toString().toStdString()][r["skip"].toInt()][r["fit"].toInt()] =
          arw.isDouble() ? 1e4 * arw.toDouble() : std::nan("");
    }
    for (const auto& [estimator, by_skip] : values) {
      HeatMapData d;
      d.title = "Training ARW over skip × fit: gyro " + g["serial"].toString().toStdString() + ", " + estimator +
                " (×1e-4 deg/√h; ★ chosen)";
      for (const auto& [skip, by_fit] : by_skip) {
        d.skips.push_back(skip);
        if (d.fits.empty()) {
          for (const auto& [fit, v] : by_fit) d.fits.push_back(fit);
        }
      }
      for (const int skip : d.skips) {
        std::vector<double> row;
        for (const int fit : d.fits) {
          const auto& by_fit = by_skip.at(skip);
          row.push_back(by_fit.contains(fit) ? by_fit.at(fit) : std::nan(""));
        }
        d.values.push_back(row);
      }
      if (chosen["estimator"].toString().toStdString() == estimator) d.chosen = std::pair{chosen["skip"].toInt(), chosen["fit"].toInt()};
      out.push_back(d);
    }
  }
  return out;
}

}  // namespace

MainWindow::MainWindow(session::SessionConfig base, double refresh_hz, bool dark, QWidget* parent)
    : QMainWindow(parent), base_(std::move(base)), model_(std::make_unique<LiveModel>(base_.history_s)), dark_(dark) {
  setWindowTitle("rlgc — lock-in compensation");
  style_ = PlotStyle::make(dark_);
  build_ui();
  build_menus();
  restore_settings();
  apply_palette();
  set_running(false);
  frame_budget_ms_ = 1000.0 / refresh_hz;
  timer_.setInterval(static_cast<int>(std::lround(1000.0 / refresh_hz)));
  connect(&timer_, &QTimer::timeout, this, &MainWindow::frame);
  rss_timer_.setInterval(static_cast<int>(kRssEvery_s * 1000.0));
  connect(&rss_timer_, &QTimer::timeout, this, [this] { stats_.rss_mb.emplace_back(static_cast<double>(wall_.elapsed()) / 1000.0, rss_mb()); });
  wall_.start();
  rss_timer_.start();
  connect(&runner_, &SessionRunner::started, this, [this](const session::SessionStart& start) {
    begin_view(start);
    QString notes;
    for (const std::string& n : start.notes) notes += QString::fromStdString(n) + "\n";
    status_->setText(QString("Running: %1.%2").arg(QString::fromStdString(start.description),
                                                   start.recording_path.empty()
                                                       ? QString()
                                                       : QString(" Recording to %1.").arg(QString::fromStdString(start.recording_path))));
    status_->setToolTip(notes);
    timer_.start();
    emit session_started();
  });
  connect(&runner_, &SessionRunner::ended, this, [this](const session::SessionSummary& s) {
    summary_ = s;
    frame();  // the last of the data
    update_allan_now();
    timer_.stop();
    update_table_from(s);
    QString sentence = QString("Ended: %1").arg(QString::fromStdString(s.ended));
    if (!s.source_end.empty()) sentence += QString(": %1").arg(QString::fromStdString(s.source_end));
    if (s.file && s.file->chunks_bad > 0) {
      sentence += QString("; %1 damaged chunk(s) skipped").arg(s.file->chunks_bad);
    }
    if (s.file && !s.file->end_reason.empty()) sentence += QString("; file: %1").arg(QString::fromStdString(s.file->end_reason));
    if (s.recording) {
      sentence += s.recording->error.empty()
                      ? QString("; recording closed: %1").arg(QString::fromStdString(s.recording->path))
                      : QString("; recording failed: %1 (intact up to its last chunk)").arg(QString::fromStdString(s.recording->error));
    }
    // What the signal itself says (not a quadrature pair, no dither), once per gyro.
    for (const session::GyroSummary& g : s.gyros) {
      if (g.compensations.empty()) continue;
      for (const std::string& w : g.compensations.front().signal_warnings()) {
        sentence += QString("; %1: %2").arg(QString::fromStdString(g.serial), QString::fromStdString(w));
      }
    }
    status_->setText(sentence + ".");
    set_running(false);
    emit session_ended();
  });
  connect(&runner_, &SessionRunner::failed, this, [this](const QString& why) {
    timer_.stop();
    // One sentence: whether the session never began (the source would not open) or broke
    // off; either way it has ended and its file is closed.
    QString sentence = QString(model_->started() ? "Stopped: %1" : "Could not start the session: %1").arg(why.trimmed());
    if (!sentence.endsWith('.')) sentence += '.';
    status_->setText(sentence);
    set_running(false);
    emit session_ended();
  });
}

MainWindow::~MainWindow() {
  runner_.stop();
  runner_.join();
  if (allan_job_.valid()) allan_job_.wait();
}

void MainWindow::build_ui() {
  auto* splitter = new QSplitter(Qt::Horizontal, this);
  // ---- the session panel
  auto* panel = new QGroupBox("Session", splitter);
  auto* form = new QFormLayout(panel);
  source_ = new QComboBox(panel);
  source_->setEditable(true);
  source_->addItems({"auto", "sim"});
  auto* open_file = new QPushButton("Open recording…", panel);
  connect(open_file, &QPushButton::clicked, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Recording or PTU file", QString(), "Recordings (*.rlg *.ptu);;All (*)");
    if (!f.isEmpty()) source_->setCurrentText("replay:" + f);
  });
  auto* source_row = new QHBoxLayout;
  source_row->addWidget(source_, 1);
  source_row->addWidget(open_file);
  form->addRow("Source", source_row);
  profile_ = new QLineEdit(panel);
  profile_->setPlaceholderText("gyro profile (.toml), optional");
  auto* profile_browse = new QPushButton("…", panel);
  connect(profile_browse, &QPushButton::clicked, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Gyro profile", QString(), "Profiles (*.toml)");
    if (!f.isEmpty()) profile_->setText(f);
  });
  auto* profile_row = new QHBoxLayout;
  profile_row->addWidget(profile_, 1);
  profile_row->addWidget(profile_browse);
  form->addRow("Profile", profile_row);
  estimator_ = new QComboBox(panel);
  estimator_->addItems({"(profile)", "none", "paper", "joint", "model"});
  form->addRow("Estimator", estimator_);
  skip_ = new QSpinBox(panel);
  skip_->setRange(-1, 50);
  skip_->setSpecialValueText("(profile)");
  skip_->setValue(-1);
  fit_ = new QSpinBox(panel);
  fit_->setRange(1, 50);
  fit_->setMinimum(1);
  fit_->setSpecialValueText("(profile)");
  fit_->setValue(1);
  auto* window_row = new QHBoxLayout;
  window_row->addWidget(new QLabel("skip", panel));
  window_row->addWidget(skip_);
  window_row->addWidget(new QLabel("fit", panel));
  window_row->addWidget(fit_);
  form->addRow("Window", window_row);
  record_ = new QCheckBox("Record", panel);
  record_path_ = new QLineEdit(panel);
  record_path_->setPlaceholderText("rlgc-bench-<source>-<UTC time>.rlg");
  auto* record_row = new QHBoxLayout;
  record_row->addWidget(record_);
  record_row->addWidget(record_path_, 1);
  form->addRow("Recording", record_row);
  speed_ = new QComboBox(panel);
  speed_->addItems({"1×", "10×", "max"});
  form->addRow("Replay speed", speed_);
  start_button_ = new QPushButton("Start", panel);
  stop_button_ = new QPushButton("Stop", panel);
  connect(start_button_, &QPushButton::clicked, this, [this] { start_session(); });
  connect(stop_button_, &QPushButton::clicked, this, [this] { stop_session(); });
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(start_button_);
  buttons->addWidget(stop_button_);
  form->addRow(buttons);
  devices_ = new QListWidget(panel);
  devices_->setMaximumHeight(90);
  connect(devices_, &QListWidget::itemDoubleClicked, this,
          [this](QListWidgetItem* item) { source_->setCurrentText(item->data(Qt::UserRole).toString()); });
  auto* refresh = new QPushButton("Refresh devices", panel);
  connect(refresh, &QPushButton::clicked, this, [this] { refresh_devices(); });
  form->addRow("Devices", devices_);
  form->addRow(refresh);
  status_ = new QLabel("Idle.", panel);
  status_->setWordWrap(true);
  form->addRow(status_);
  panel->setMinimumWidth(330);
  panel->setMaximumWidth(420);

  // ---- the table and the plots
  auto* right = new QWidget(splitter);
  auto* layout = new QVBoxLayout(right);
  table_ = new QTableWidget(0, kColumns, right);
  table_->setHorizontalHeaderLabels({"gyro", "events", "events/s", "turns", "angle unc\n(deg)", "angle comp\n(deg)",
                                     "ARW unc\n(deg/√h)", "ARW comp\n(deg/√h)", "Ω_L learned\n(deg/s)",
                                     "β learned\n(rad)", "state"});
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->horizontalHeader()->setMinimumHeight(40);
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->setMaximumHeight(130);
  table_->setToolTip("n/a: not enough data yet for the Allan deviation (ARW), or the estimator learns no constants");
  layout->addWidget(table_);
  session_line_ = new QLabel("No session yet.", right);
  session_line_->setWordWrap(true);
  layout->addWidget(session_line_);
  tabs_ = new QTabWidget(right);
  layout->addWidget(tabs_, 1);

  auto* angle_tab = new QWidget(tabs_);
  auto* angle_layout = new QVBoxLayout(angle_tab);
  auto* controls = new QHBoxLayout;
  angle_mode_ = new QComboBox(angle_tab);
  angle_mode_->addItems({"raw", "detrended", "error against truth"});
  follow_ = new QCheckBox("follow the last", angle_tab);
  follow_->setChecked(true);
  follow_s_ = new QDoubleSpinBox(angle_tab);
  follow_s_->setRange(1.0, 86400.0);
  follow_s_->setValue(kFollowDefault_s);
  follow_s_->setSuffix(" s");
  auto* whole = new QPushButton("whole session", angle_tab);
  connect(whole, &QPushButton::clicked, this, [this] {
    follow_->setChecked(false);
    user_zoomed_ = false;
  });
  auto* csv = new QPushButton("Export view (CSV)…", angle_tab);
  connect(csv, &QPushButton::clicked, this, [this] { export_view_csv(); });
  auto* png = new QPushButton("Save plots (PNG)…", angle_tab);
  connect(png, &QPushButton::clicked, this, [this] { export_pngs(); });
  controls->addWidget(new QLabel("show", angle_tab));
  controls->addWidget(angle_mode_);
  controls->addWidget(follow_);
  controls->addWidget(follow_s_);
  controls->addWidget(whole);
  controls->addStretch(1);
  controls->addWidget(csv);
  controls->addWidget(png);
  angle_layout->addLayout(controls);
  angle_widget_ = new QCustomPlot(angle_tab);
  angle_layout->addWidget(angle_widget_, 1);
  cursor_label_ = new QLabel("Cursors: Ctrl+click sets A, Shift+click sets B.", angle_tab);
  angle_layout->addWidget(cursor_label_);
  tabs_->addTab(angle_tab, "Angle");
  allan_widget_ = new QCustomPlot(tabs_);
  tabs_->addTab(allan_widget_, "Allan deviation");
  auto* turns = new QSplitter(Qt::Vertical, tabs_);
  scatter_widget_ = new QCustomPlot(turns);
  history_widget_ = new QCustomPlot(turns);
  tabs_->addTab(turns, "Turnarounds");
  auto* calib_tab = new QWidget(tabs_);
  auto* calib_layout = new QVBoxLayout(calib_tab);
  auto* calib_controls = new QHBoxLayout;
  auto* open_report = new QPushButton("Open calibration report…", calib_tab);
  auto* which_map = new QComboBox(calib_tab);
  calib_controls->addWidget(open_report);
  calib_controls->addWidget(which_map, 1);
  calib_layout->addLayout(calib_controls);
  heat_widget_ = new QCustomPlot(calib_tab);
  calib_layout->addWidget(heat_widget_, 1);
  tabs_->addTab(calib_tab, "Calibration");
  connect(open_report, &QPushButton::clicked, this, [this, which_map] {
    const QString f = QFileDialog::getOpenFileName(this, "Calibration report", QString(), "calib-report.json (*.json)");
    if (f.isEmpty()) return;
    if (const auto why = load_calibration(f)) status_->setText(*why);
    which_map->clear();
    for (const HeatMapData& d : heat_maps_) which_map->addItem(QString::fromStdString(d.title));
  });
  connect(which_map, QOverload<int>::of(&QComboBox::currentIndexChanged), this, [this](int i) {
    if (i >= 0 && static_cast<std::size_t>(i) < heat_maps_.size()) {
      heat_plot_->draw(heat_maps_[static_cast<std::size_t>(i)]);
      heat_widget_->replot();
    }
  });
  splitter->setStretchFactor(1, 1);
  setCentralWidget(splitter);

  angle_plot_ = std::make_unique<AnglePlot>(*angle_widget_, style_);
  allan_plot_ = std::make_unique<AllanPlot>(*allan_widget_, style_);
  scatter_plot_ = std::make_unique<StepScatterPlot>(*scatter_widget_, style_);
  history_plot_ = std::make_unique<HistoryPlot>(*history_widget_, style_);
  heat_plot_ = std::make_unique<HeatMapPlot>(*heat_widget_, style_);

  // Linked zoom and pan: the history follows the angle's time axis; a drag or a wheel stops
  // following the newest data (a double click resumes it).
  connect(angle_widget_->xAxis, QOverload<const QCPRange&>::of(&QCPAxis::rangeChanged), this, [this](const QCPRange& r) {
    if (history_widget_->xAxis->range() != r) {
      history_widget_->xAxis->setRange(r);
      history_widget_->replot(QCustomPlot::rpQueuedReplot);
    }
  });
  for (QCustomPlot* p : {angle_widget_, history_widget_}) {
    connect(p, &QCustomPlot::mouseWheel, this, [this] { user_zoomed_ = true; });
    connect(p, &QCustomPlot::mousePress, this, [this, p](QMouseEvent* e) {
      const double t = p->xAxis->pixelToCoord(e->pos().x());
      if (e->modifiers() & Qt::ControlModifier) {
        cursor_a_ = t;
      } else if (e->modifiers() & Qt::ShiftModifier) {
        cursor_b_ = t;
      } else {
        user_zoomed_ = true;
        return;
      }
      update_cursors();
    });
    connect(p, &QCustomPlot::mouseDoubleClick, this, [this] {
      user_zoomed_ = false;
      follow_->setChecked(true);
    });
  }
  connect(history_widget_->xAxis, QOverload<const QCPRange&>::of(&QCPAxis::rangeChanged), this, [this](const QCPRange& r) {
    if (angle_widget_->xAxis->range() != r) angle_widget_->xAxis->setRange(r);
  });
  refresh_devices();
}

void MainWindow::build_menus() {
  QMenu* file = menuBar()->addMenu("&File");
  file->addAction("Export view (CSV)…", this, [this] { export_view_csv(); });
  file->addAction("Save plots (PNG)…", this, [this] { export_pngs(); });
  file->addAction("Open calibration report…", this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Calibration report", QString(), "rlgc calibration (calib-report.json)");
    if (f.isEmpty()) return;
    if (const auto why = load_calibration(f)) {
      status_->setText(*why);
    } else {
      status_->setText(QString("Calibration report %1 loaded: see the Calibration tab.").arg(f));
      tabs_->setCurrentWidget(heat_widget_->parentWidget());  // the Calibration page
    }
  });
  file->addAction("Turnaround table of a recording…", this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Recording", QString(), "rlgc recording (*.rlg)");
    if (f.isEmpty()) return;
    auto* view = new TurnaroundTableView(this);
    view->setAttribute(Qt::WA_DeleteOnClose);
    view->resize(1200, 800);
    // The first minute; the view's own controls move the span.
    constexpr double kFirstSpan_s = 60.0;
    view->show_span(f, 0.0, kFirstSpan_s, std::nullopt);
    view->show();
  });
  file->addSeparator();
  file->addAction("Quit", this, [this] { close(); });
  QMenu* view = menuBar()->addMenu("&View");
  QAction* dark = view->addAction("Dark palette");
  dark->setCheckable(true);
  dark->setChecked(dark_);
  connect(dark, &QAction::toggled, this, [this](bool on) {
    dark_ = on;
    apply_palette();
  });
}

void MainWindow::apply_palette() {
  style_ = PlotStyle::make(dark_);
  QPalette p = QApplication::style()->standardPalette();
  if (dark_) {
    p.setColor(QPalette::Window, QColor(0x2b, 0x2b, 0x2e));
    p.setColor(QPalette::WindowText, QColor(0xdd, 0xdd, 0xdd));
    p.setColor(QPalette::Base, QColor(0x1e, 0x1f, 0x22));
    p.setColor(QPalette::AlternateBase, QColor(0x2b, 0x2b, 0x2e));
    p.setColor(QPalette::Text, QColor(0xdd, 0xdd, 0xdd));
    p.setColor(QPalette::Button, QColor(0x3a, 0x3a, 0x3e));
    p.setColor(QPalette::ButtonText, QColor(0xdd, 0xdd, 0xdd));
    p.setColor(QPalette::Highlight, QColor(0x1f, 0x78, 0xb4));
  }
  qApp->setPalette(p);
  angle_plot_->restyle(style_);
  allan_plot_->restyle(style_);
  scatter_plot_->restyle(style_);
  history_plot_->restyle(style_);
  heat_plot_->restyle(style_);
  for (QCustomPlot* w : {angle_widget_, allan_widget_, scatter_widget_, history_widget_, heat_widget_}) w->replot();
}

void MainWindow::restore_settings() {
  QSettings s;
  if (s.contains("geometry")) restoreGeometry(s.value("geometry").toByteArray());
  dark_ = s.value("dark", dark_).toBool();
  follow_s_->setValue(s.value("follow_s", kFollowDefault_s).toDouble());
  angle_mode_->setCurrentIndex(s.value("angle_mode", 0).toInt());
  // The session panel starts from the flags' session; what was used last fills the rest.
  source_->setCurrentText(QString::fromStdString(base_.source.spec));
  if (base_.source.spec == "auto") source_->setCurrentText(s.value("source", "auto").toString());
  if (!base_.profile_paths.empty()) {
    profile_->setText(QString::fromStdString(base_.profile_paths.front()));
  } else {
    profile_->setText(s.value("profile").toString());
  }
  const auto& e = base_.overrides.estimator;
  estimator_->setCurrentText(e.kind ? QString::fromStdString(std::string(to_string(*e.kind)))
                                    : s.value("estimator", "(profile)").toString());
  skip_->setValue(e.skip ? *e.skip : s.value("skip", -1).toInt());
  fit_->setValue(e.fit ? *e.fit : s.value("fit", 1).toInt());
  record_->setChecked(base_.recording.enabled);
  record_path_->setText(QString::fromStdString(base_.recording.path));
  speed_->setCurrentIndex(base_.source.pacing == session::Pacing::max ? 2 : s.value("speed", 0).toInt());
}

void MainWindow::save_settings() const {
  QSettings s;
  s.setValue("geometry", saveGeometry());
  s.setValue("dark", dark_);
  s.setValue("follow_s", follow_s_->value());
  s.setValue("angle_mode", angle_mode_->currentIndex());
  s.setValue("source", source_->currentText());
  s.setValue("profile", profile_->text());
  s.setValue("estimator", estimator_->currentText());
  s.setValue("skip", skip_->value());
  s.setValue("fit", fit_->value());
  s.setValue("speed", speed_->currentIndex());
}

session::SessionConfig MainWindow::panel_config() const {
  session::SessionConfig c = base_;
  c.source.spec = source_->currentText().trimmed().toStdString();
  c.profile_paths.clear();
  if (!profile_->text().trimmed().isEmpty()) c.profile_paths.push_back(profile_->text().trimmed().toStdString());
  if (estimator_->currentIndex() > 0) c.overrides.estimator.kind = parse_estimator(estimator_->currentText().toStdString());
  if (skip_->value() >= 0) c.overrides.estimator.skip = skip_->value();
  if (fit_->value() >= 2) c.overrides.estimator.fit = fit_->value();
  c.recording.enabled = record_->isChecked();
  c.recording.path = record_path_->text().trimmed().toStdString();
  c.recording.default_prefix = "rlgc-bench";
  switch (speed_->currentIndex()) {
    case 0:
      if (base_.source.pacing != session::Pacing::automatic) {
        c.source.pacing = session::Pacing::paced;
        c.source.speed = 1.0;
      }
      break;
    case 1:
      c.source.pacing = session::Pacing::paced;
      c.source.speed = 10.0;
      break;
    default: c.source.pacing = session::Pacing::max; break;
  }
  // Four snapshots a second feed the table; the ARW in them every two seconds.
  c.snapshot_interval_s = 0.25;
  return c;
}

bool MainWindow::start_session() {
  if (runner_.running()) return false;
  const session::SessionConfig c = panel_config();
  if (!runner_.start(c)) return false;
  status_->setText("Opening the source…");
  set_running(true);
  return true;
}

void MainWindow::stop_session() {
  if (!runner_.running()) return;
  status_->setText("Stopping: the source is drained and the file closed…");
  stop_button_->setEnabled(false);
  runner_.stop();
}

bool MainWindow::session_running() const { return runner_.running(); }

QString MainWindow::status_text() const { return status_->text(); }

void MainWindow::set_running(bool running) {
  start_button_->setEnabled(!running);
  stop_button_->setEnabled(running);
  for (QWidget* w : std::initializer_list<QWidget*>{source_, profile_, estimator_, skip_, fit_, record_, record_path_, speed_}) {
    w->setEnabled(!running);
  }
}

void MainWindow::refresh_devices() {
  devices_->clear();
  try {
    for (const session::DeviceListing& d : session::list_devices(base_.source.usb)) {
      auto* item = new QListWidgetItem(
          QString("%1 %2 %3").arg(QString::fromStdString(d.location), QString::fromStdString(d.serial),
                                  d.problem.empty() ? QString("(%1 MHz, %2 ch)").arg(d.clock_hz / 1e6).arg(d.channels)
                                                    : QString::fromStdString(d.problem)),
          devices_);
      item->setData(Qt::UserRole, QString::fromStdString(d.source.empty() ? "usb" : d.source));
      if (!d.source.empty() && source_->findText(QString::fromStdString(d.source)) < 0) {
        source_->addItem(QString::fromStdString(d.source));
      }
    }
  } catch (const std::exception& e) {
    new QListWidgetItem(QString("USB unavailable: %1").arg(e.what()), devices_);
  }
  if (devices_->count() == 0) new QListWidgetItem("no counter card connected (the virtual gyro: source sim)", devices_);
  // Logic analyzers through libsigrok; a sigrok source also needs --map (and --samplerate).
  for (const session::DeviceListing& d : session::list_sigrok_devices()) {
    auto* item = new QListWidgetItem(QString("%1: %2").arg(QString::fromStdString(d.source), QString::fromStdString(d.location)), devices_);
    item->setData(Qt::UserRole, QString::fromStdString(d.source));
  }
}

void MainWindow::update_table() {
  const auto& snap = model_->snapshot();
  if (!snap) return;
  table_->setRowCount(static_cast<int>(snap->gyros.size()));
  const double dt_s = previous_wall_s_ ? snap->wall_s - *previous_wall_s_ : 0.0;
  previous_events_.resize(snap->gyros.size(), 0);
  for (std::size_t g = 0; g < snap->gyros.size(); ++g) {
    const session::GyroSnapshot& s = snap->gyros[g];
    const auto row = static_cast<int>(g);
    // Per gyro, over the wall time since the previous snapshot, as the terminal view counts.
    const QString rate = dt_s > 0.0 ? QString::number(static_cast<double>(s.events - previous_events_[g]) / dt_s, 'f', 0)
                                    : QStringLiteral("n/a");
    previous_events_[g] = s.events;
    // The snapshot's angle: turned over what the session's history holds (the summary's span;
    // the plot's axis counts from the session's first sample, and the two part after --history).
    const QStringList cells{QString::fromStdString(s.serial),
                            QString::number(s.events),
                            rate,
                            QString::number(s.turnarounds),
                            angle_deg(s.angle_uncompensated_deg),
                            angle_deg(s.angle_compensated_deg),
                            figure(s.arw_uncompensated_deg_rth, 4),
                            figure(s.arw_compensated_deg_rth, 4),
                            figure(s.lockin_deg_per_s, 5),
                            figure(s.beta_rad, 4),
                            state_of(s)};
    for (int c = 0; c < cells.size(); ++c) {
      QTableWidgetItem* item = table_->item(row, c);
      if (item == nullptr) {
        item = new QTableWidgetItem;
        table_->setItem(row, c, item);
      }
      if (item->text() != cells[c]) item->setText(cells[c]);
    }
  }
  previous_wall_s_ = snap->wall_s;
  session_line_->setText(QString("Card time %1 s%2 · %3 events, %4 M events/s · %5 gaps · %6 dropped · recorder queue max %7 events%8")
                             .arg(snap->card_s, 0, 'f', 1)
                             .arg(snap->duration_s > 0.0 ? QString(" of %1").arg(snap->duration_s, 0, 'f', 0) : QString())
                             .arg(snap->events)
                             .arg(snap->events_per_s / 1e6, 0, 'f', 3)
                             .arg(snap->gaps)
                             .arg(snap->dropped)
                             .arg(snap->max_queue_events)
                             .arg(snap->recording.empty() ? QString(" · not recording")
                                                          : QString(" · recording %1").arg(QString::fromStdString(snap->recording))));
}

void MainWindow::update_table_from(const session::SessionSummary& s) {
  // The session's own final figures: every turnaround, the Allan ARW over what it kept.
  table_->setRowCount(static_cast<int>(s.gyros.size()));
  for (std::size_t g = 0; g < s.gyros.size(); ++g) {
    const session::GyroSummary& gs = s.gyros[g];
    const auto row = static_cast<int>(g);
    auto set = [&](int c, const QString& text) {
      QTableWidgetItem* item = table_->item(row, c);
      if (item == nullptr) {
        item = new QTableWidgetItem;
        table_->setItem(row, c, item);
      }
      item->setText(text);
    };
    set(0, QString::fromStdString(gs.serial));
    set(1, QString::number(gs.events));
    // Ended: the rate over the whole session, not over the last snapshot's interval.
    set(2, s.wall_time_s > 0.0 ? QString::number(static_cast<double>(gs.events) / s.wall_time_s, 'f', 0) : QString("n/a"));
    if (gs.compensations.empty()) continue;
    const session::CompensationFigures& f = gs.compensations.front();
    set(3, QString::number(f.counters.turnarounds));
    auto arw = [](const session::Figure& x) {
      return x ? QString::number(rad_per_rt_s_to_deg_per_rt_h(*x), 'g', 4) : QString("n/a");
    };
    // The whole session's angle (a run too short for a snapshot showed none).
    set(4, angle_deg(f.angle_turned_uncompensated_deg));
    set(5, angle_deg(f.angle_turned_compensated_deg));
    set(6, arw(f.arw_allan_rad_per_rt_s(false)));
    set(7, arw(f.arw_allan_rad_per_rt_s(true)));
    // Each ARW's 95 % interval as its cell's tooltip: how far the session's length pins it down.
    for (const bool compensated : {false, true}) {
      const session::Figure lo = f.arw_allan_bound_rad_per_rt_s(compensated, false);
      const session::Figure hi = f.arw_allan_bound_rad_per_rt_s(compensated, true);
      table_->item(row, compensated ? 7 : 6)
          ->setToolTip(lo && hi ? QString("95 %: %1 – %2 deg/√h").arg(arw(lo), arw(hi))
                                : QString("no interval: %1").arg(QString::fromStdString(lo.why_not)));
    }
    const session::Figure lockin = f.learned_lockin_rad_per_s();
    set(8, lockin ? QString::number(rad_per_s_to_deg_per_s(*lockin), 'g', 5) : QString("n/a"));
    const session::Figure beta = f.learned_beta_rad();
    set(9, beta ? QString::number(*beta, 'g', 4) : QString("n/a"));
    set(10, "ended");
  }
  // Tenths of a second, or milliseconds for a run shorter than one (a 50 ms run read "0.1 s in 0.0 s").
  auto seconds = [](double t_s) { return QString::number(t_s, 'f', t_s < 1.0 ? 3 : 1); };
  session_line_->setText(QString("Ended after %1 s of card time in %2 s · %3 events, %4 M events/s on average · %5 gaps%6")
                             .arg(seconds(s.card_time_s))
                             .arg(seconds(s.wall_time_s))
                             .arg(s.events)
                             .arg(s.wall_time_s > 0.0 ? static_cast<double>(s.events) / s.wall_time_s / 1e6 : 0.0, 0, 'f', 3)
                             .arg(s.gaps)
                             .arg(s.recording ? QString(" · %1 dropped · recorder queue max %2 events · recorded %3")
                                                    .arg(s.recording->events_dropped)
                                                    .arg(s.recording->max_queue_events)
                                                    .arg(QString::fromStdString(s.recording->path))
                                              : QString(" · not recorded")));
}

void MainWindow::begin_view(const session::SessionStart& start) {
  model_ = std::make_unique<LiveModel>(base_.history_s);
  model_->start(start);
  previous_wall_s_.reset();
  previous_events_.clear();
  if (allan_job_.valid()) allan_job_.wait();
  allan_job_ = {};
  allan_state_.reset();
  allan_.clear();
  summary_.reset();
  allan_clock_.start();
}

void MainWindow::frame() {
  const auto t0 = std::chrono::steady_clock::now();
  runner_.drain(inbox_);
  draw_frame(inbox_, t0);
}

void MainWindow::follow_last(double seconds) {
  follow_->setChecked(true);
  follow_s_->setValue(seconds);
  user_zoomed_ = false;
}

void MainWindow::frame_with(Inbox& inbox) { draw_frame(inbox, std::chrono::steady_clock::now()); }

void MainWindow::draw_frame(Inbox& inbox, std::chrono::steady_clock::time_point t0) {
  model_->add_truth(inbox.truth);
  model_->add(inbox.turns, inbox.angles);
  if (inbox.snapshot) {
    model_->add_snapshot(*inbox.snapshot);
    update_table();
  }
  // The view: the last N s, the whole session, or where the user zoomed.
  double v1 = model_->last_t();
  double v0 = follow_->isChecked() ? std::max(model_->first_t(), v1 - follow_s_->value()) : model_->first_t();
  if (user_zoomed_) {
    v0 = angle_widget_->xAxis->range().lower;
    v1 = angle_widget_->xAxis->range().upper;
  }
  if (!(v1 > v0)) v1 = v0 + 1.0;
  const auto mode = static_cast<AngleMode>(angle_mode_->currentIndex());
  std::size_t most = angle_plot_->draw(*model_, mode, v0, v1);
  most = std::max(most, history_plot_->draw(*model_, v0, v1));
  scatter_plot_->draw(*model_);
  if (!allan_job_.valid() && static_cast<double>(allan_clock_.elapsed()) > kAllanEvery_s * 1000.0) schedule_allan();
  collect_allan();
  const int visible = tabs_->currentIndex();
  if (visible == 0 || !isVisible()) angle_widget_->replot();
  if (visible == 2 || !isVisible()) {
    scatter_widget_->replot();
    history_widget_->replot();
  }
  stats_.most_points = std::max(stats_.most_points, most);
  stats_.plot_width_px = angle_widget_->axisRect()->width();
  stats_.frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
}

struct MainWindow::GyroAllan {
  std::string serial;
  AngleAllan uncompensated;
  AngleAllan compensated;
};

void MainWindow::schedule_allan() {
  allan_clock_.restart();
  const std::vector<GyroSeries>& gyros = model_->gyros();
  if (!allan_state_ || allan_state_->size() != gyros.size()) {
    // A new session: new sums (the old job, if any, was collected: one job in flight).
    allan_state_ = std::make_shared<std::vector<GyroAllan>>();
    const std::string spill = std::filesystem::temp_directory_path().string();
    // A spill file where the temporary directory takes one, else memory (the plot must not
    // fail for want of a scratch file).
    auto store = [&]() -> std::unique_ptr<PhaseStore> {
      try {
        return std::make_unique<FilePhaseStore>(spill);
      } catch (const std::runtime_error&) {
        return std::make_unique<MemoryPhaseStore>();
      }
    };
    for (const GyroSeries& g : gyros) {
      const double k = g.k_fringes_per_rad > 0.0 ? g.k_fringes_per_rad : 1.0;
      allan_state_->push_back(GyroAllan{g.serial, AngleAllan(k, false, store()), AngleAllan(k, true, store())});
    }
  }
  struct Work {
    std::vector<AngleSample> fresh;
    double learning_end_s;
  };
  std::vector<Work> work;
  for (std::size_t g = 0; g < gyros.size(); ++g) work.push_back({model_->take_fresh_angles(g), gyros[g].learning_end_s});
  allan_job_ = std::async(std::launch::async, [state = allan_state_, work = std::move(work)] {
    std::vector<AllanCurves> out;
    for (std::size_t g = 0; g < work.size(); ++g) {
      GyroAllan& a = (*state)[g];
      // As the session's own figures: the learning phase left out, then every sample since.
      a.uncompensated.set_start(work[g].learning_end_s);
      a.compensated.set_start(work[g].learning_end_s);
      for (const AngleSample& s : work[g].fresh) {
        a.uncompensated.add(s);
        a.compensated.add(s);
      }
      out.push_back(curves_of(a.serial, a.uncompensated.result(), a.compensated.result()));
    }
    return out;
  });
}

void MainWindow::collect_allan() {
  if (!allan_job_.valid() || allan_job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  allan_ = allan_job_.get();
  allan_plot_->draw(allan_);
  allan_widget_->replot(QCustomPlot::rpQueuedReplot);
}

void MainWindow::update_allan_now() {
  if (allan_job_.valid()) allan_job_.wait();
  collect_allan();
  schedule_allan();
  allan_job_.wait();
  collect_allan();
  allan_widget_->replot();
}

void MainWindow::update_cursors() {
  angle_widget_->clearItems();
  for (const auto& [t, name] : {std::pair{cursor_a_, "A"}, std::pair{cursor_b_, "B"}}) {
    if (!t) continue;
    auto* line = new QCPItemStraightLine(angle_widget_);
    line->point1->setCoords(*t, 0.0);
    line->point2->setCoords(*t, 1.0);
    line->setPen(QPen(style_.foreground, 1, Qt::DashDotLine));
    auto* label = new QCPItemText(angle_widget_);
    label->position->setType(QCPItemPosition::ptPlotCoords);
    label->position->setTypeY(QCPItemPosition::ptAxisRectRatio);
    label->position->setCoords(*t, 0.03);
    label->setText(name);
    label->setColor(style_.foreground);
  }
  if (cursor_a_ && cursor_b_ && !model_->gyros().empty()) {
    const GyroSeries& g = model_->gyros().front();
    auto at = [](const SeriesPyramid& p, double t) {
      const auto pts = p.raw(t - 0.01, t + 0.01);
      double best = std::nan("");
      double dist = 1e300;
      for (const PlotPoint& q : pts) {
        if (!std::isnan(q.v) && std::abs(q.t - t) < dist) {
          dist = std::abs(q.t - t);
          best = q.v;
        }
      }
      return best;
    };
    const double du = (at(g.angle_uncompensated_deg, *cursor_b_) - at(g.angle_uncompensated_deg, *cursor_a_)) * 3600.0;
    const double dc = (at(g.angle_compensated_deg, *cursor_b_) - at(g.angle_compensated_deg, *cursor_a_)) * 3600.0;
    cursor_label_->setText(QString("A→B: Δt = %1 s, Δangle %2: uncompensated %3 arcsec, compensated %4 arcsec")
                               .arg(*cursor_b_ - *cursor_a_, 0, 'g', 6)
                               .arg(QString::fromStdString(g.serial))
                               .arg(du, 0, 'g', 5)
                               .arg(dc, 0, 'g', 5));
  }
  angle_widget_->replot();
}

void MainWindow::export_view_csv() {
  const QString f = QFileDialog::getSaveFileName(this, "Export the visible range", "angle-view.csv", "CSV (*.csv)");
  if (f.isEmpty()) return;
  const QCPRange r = angle_widget_->xAxis->range();
  QFile out(f);
  if (!out.open(QIODevice::WriteOnly | QIODevice::Truncate)) {
    status_->setText(QString("Cannot write %1: %2.").arg(f, out.errorString()));
    return;
  }
  out.write(QByteArray::fromStdString(
      angle_plot_->csv(*model_, static_cast<AngleMode>(angle_mode_->currentIndex()), r.lower, r.upper)));
  status_->setText(QString("Exported %1 to %2.").arg(QString::number(r.upper - r.lower, 'g', 4) + " s", f));
}

void MainWindow::export_pngs() {
  const QString dir = QFileDialog::getExistingDirectory(this, "Save every plot as PNG into");
  if (dir.isEmpty()) return;
  const auto files = save_plots(dir, 1600, 1000);
  status_->setText(QString("%1 plots saved in %2.").arg(files.size()).arg(dir));
}

std::vector<QString> MainWindow::save_plots(const QString& dir, int width, int height) {
  QDir().mkpath(dir);
  std::vector<QString> files;
  auto save = [&](QCustomPlot& p, const QString& name) {
    const QString path = QDir(dir).filePath(name + ".png");
    p.replot();
    if (save_png(p, path, width, height)) files.push_back(path);
  };
  const double v1 = model_->last_t();
  const double v0 = model_->first_t();
  const bool have_session = !model_->gyros().empty();
  for (const auto& [mode, name] : {std::pair{AngleMode::raw, "angle"}, std::pair{AngleMode::detrended, "angle-detrended"},
                                   std::pair{AngleMode::error_vs_truth, "angle-error"}}) {
    if (!have_session) break;
    if (mode == AngleMode::error_vs_truth &&
        std::none_of(model_->gyros().begin(), model_->gyros().end(), [](const GyroSeries& g) { return g.has_truth; })) {
      continue;
    }
    angle_plot_->draw(*model_, mode, v0, v1 > v0 ? v1 : v0 + 1.0);
    save(*angle_widget_, name);
  }
  if (have_session) {
    angle_plot_->draw(*model_, static_cast<AngleMode>(angle_mode_->currentIndex()), v0, v1 > v0 ? v1 : v0 + 1.0);
    save(*allan_widget_, "allan");
    save(*scatter_widget_, "turnaround-steps");
    history_plot_->draw(*model_, v0, v1 > v0 ? v1 : v0 + 1.0);
    save(*history_widget_, "turnaround-history");
  }
  for (std::size_t i = 0; i < heat_maps_.size(); ++i) {
    heat_plot_->draw(heat_maps_[i]);
    save(*heat_widget_, QString("calibration-%1").arg(i));
  }
  return files;
}

std::optional<QString> MainWindow::load_calibration(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return QString("Cannot read %1: %2.").arg(path, f.errorString());
  QJsonParseError err{};
  const QJsonDocument doc = QJsonDocument::fromJson(f.readAll(), &err);
  if (doc.isNull() || !doc.object().contains("gyros")) {
    return QString("%1 is not an rlgc calibration report (%2).").arg(path, err.errorString());
  }
  heat_maps_ = heat_maps_of(doc.object());
  if (!heat_maps_.empty()) {
    heat_plot_->draw(heat_maps_.front());
    heat_widget_->replot();
  }
  return std::nullopt;
}

void MainWindow::closeEvent(QCloseEvent* event) {
  save_settings();
  if (runner_.running()) {
    runner_.stop();
    // The session drains and closes its file; the window waits for it (a card: up to the
    // link timeout), processing events so it never freezes.
    while (runner_.running()) {
      QApplication::processEvents(QEventLoop::AllEvents, kStopPoll_ms);
    }
  }
  runner_.join();
  event->accept();
}

}  // namespace rlgc::gui
