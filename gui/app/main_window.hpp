// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The rlgc-gui window: session control, the live table, and the plots -- angle, Allan,
// turnarounds, calibration. One more observer of a session: it never opens a source or runs
// a compensator itself; SessionRunner does, on its own thread.
#include <QElapsedTimer>
#include <QMainWindow>
#include <QTimer>

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <optional>
#include <vector>

#include "rlgc/gui/live_model.hpp"
#include "rlgc/gui/plots.hpp"
#include "session_runner.hpp"

class QCheckBox;
class QComboBox;
class QCustomPlot;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QPushButton;
class QSpinBox;
class QTableWidget;
class QTabWidget;

namespace rlgc::gui {

/// Frame statistics for --stats-json and the benchmark.
struct FrameStats {
  std::vector<double> frame_ms;  ///< drain + model + every replot, per timer tick
  std::size_t most_points = 0;   ///< the most points drawn in one trace
  int plot_width_px = 0;
  std::vector<std::pair<double, double>> rss_mb;  ///< (wall s, RSS) every few seconds
};

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  /// `base`: the session the flags describe (the panel starts from it; Start runs it with
  /// the panel's changes). `refresh_hz`: the replot timer (at most 30).
  MainWindow(session::SessionConfig base, double refresh_hz, bool dark, QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Starts the session of the panel; false (and the reason shown) if it cannot.
  bool start_session();
  void stop_session();
  [[nodiscard]] bool session_running() const;
  /// The summary of the last session that ended (empty before).
  [[nodiscard]] const std::optional<session::SessionSummary>& summary() const { return summary_; }
  /// The sentence the status line shows.
  [[nodiscard]] QString status_text() const;
  [[nodiscard]] const FrameStats& frame_stats() const { return stats_; }
  [[nodiscard]] const LiveModel& model() const { return *model_; }
  /// The Allan plot's curves, per gyro (whole session, as the worker last computed them).
  [[nodiscard]] const std::vector<AllanCurves>& allan_curves() const { return allan_; }
  [[nodiscard]] QTableWidget* table() const { return table_; }
  [[nodiscard]] QPushButton* start_button() const { return start_button_; }
  [[nodiscard]] QPushButton* stop_button() const { return stop_button_; }

  /// Every plot as its own PNG in `dir` (angle, angle-detrended, angle-error, allan,
  /// turnaround-steps, turnaround-history, calibration-*); the files written.
  std::vector<QString> save_plots(const QString& dir, int width, int height);
  /// Loads calib-report.json into the calibration view; the reason if it cannot.
  std::optional<QString> load_calibration(const QString& path);
  /// One frame now (drain, model, replot), as the timer does.
  void frame();
  /// A view for a session that starts (what the window does when its own session starts;
  /// the frame benchmark feeds a recorded session's results this way).
  void begin_view(const session::SessionStart& start);
  /// The angle view follows the last `seconds` of card time.
  void follow_last(double seconds);
  /// One frame from `inbox` instead of the running session's (the frame benchmark).
  void frame_with(Inbox& inbox);
  /// Recomputes the Allan deviation now and waits for it (offscreen reports).
  void update_allan_now();

 signals:
  void session_started();
  void session_ended();

 private:
  void draw_frame(Inbox& inbox, std::chrono::steady_clock::time_point t0);
  void build_ui();
  void build_menus();
  void restore_settings();
  void save_settings() const;
  void set_running(bool running);
  void apply_palette();
  void update_table();
  void update_table_from(const session::SessionSummary& summary);
  void refresh_devices();
  void schedule_allan();
  void collect_allan();
  void export_view_csv();
  void export_pngs();
  void update_cursors();
  session::SessionConfig panel_config() const;
  void closeEvent(QCloseEvent* event) override;

  session::SessionConfig base_;
  SessionRunner runner_;
  std::unique_ptr<LiveModel> model_;
  Inbox inbox_;
  QTimer timer_;
  QTimer rss_timer_;
  QElapsedTimer wall_;
  FrameStats stats_;
  PlotStyle style_;
  bool dark_ = false;
  std::optional<session::SessionSummary> summary_;
  double frame_budget_ms_ = 40.0;

  // The Allan worker: one job in flight. It owns the whole session's Allan sums per gyro
  // (their phase spilled to unlinked files) and is handed only the samples since its last job.
  struct GyroAllan;
  std::shared_ptr<std::vector<GyroAllan>> allan_state_;
  std::future<std::vector<AllanCurves>> allan_job_;
  std::vector<AllanCurves> allan_;
  QElapsedTimer allan_clock_;

  // Panel.
  QComboBox* source_ = nullptr;
  QLineEdit* profile_ = nullptr;
  QComboBox* estimator_ = nullptr;
  QSpinBox* skip_ = nullptr;
  QSpinBox* fit_ = nullptr;
  QCheckBox* record_ = nullptr;
  QLineEdit* record_path_ = nullptr;
  QComboBox* speed_ = nullptr;
  QPushButton* start_button_ = nullptr;
  QPushButton* stop_button_ = nullptr;
  QListWidget* devices_ = nullptr;
  QLabel* status_ = nullptr;
  QTableWidget* table_ = nullptr;
  QLabel* session_line_ = nullptr;  ///< the session-wide figures under the table
  std::optional<double> previous_wall_s_;
  std::vector<std::uint64_t> previous_events_;

  // Plots.
  QTabWidget* tabs_ = nullptr;
  QComboBox* angle_mode_ = nullptr;
  QCheckBox* follow_ = nullptr;
  QDoubleSpinBox* follow_s_ = nullptr;
  QLabel* cursor_label_ = nullptr;
  QCustomPlot* angle_widget_ = nullptr;
  QCustomPlot* allan_widget_ = nullptr;
  QCustomPlot* scatter_widget_ = nullptr;
  QCustomPlot* history_widget_ = nullptr;
  QCustomPlot* heat_widget_ = nullptr;
  std::unique_ptr<AnglePlot> angle_plot_;
  std::unique_ptr<AllanPlot> allan_plot_;
  std::unique_ptr<StepScatterPlot> scatter_plot_;
  std::unique_ptr<HistoryPlot> history_plot_;
  std::unique_ptr<HeatMapPlot> heat_plot_;
  std::vector<HeatMapData> heat_maps_;
  std::optional<double> cursor_a_;
  std::optional<double> cursor_b_;
  bool user_zoomed_ = false;
};

}  // namespace rlgc::gui
