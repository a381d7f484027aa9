// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The plots, shared by the window and the report renderer: each draws its data into a
// QCustomPlot with titles, axis labels with units and a legend, readable at 1600×1000, in a
// light or a dark palette.
#include <QColor>
#include <QFont>
#include <QString>
#include <QVector>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/gui/live_model.hpp"

class QCustomPlot;
class QCPTextElement;

namespace rlgc::gui {

struct PlotStyle {
  bool dark = false;
  QColor background;
  QColor foreground;
  QColor grid;
  QFont font;
  QFont title_font;
  /// The n-th gyro's colours: uncompensated (warm) and compensated (cool).
  [[nodiscard]] QColor uncompensated(std::size_t gyro) const;
  [[nodiscard]] QColor compensated(std::size_t gyro) const;
  static PlotStyle make(bool dark);
};

/// Colours, fonts, title and axis labels of a plot.
void style_plot(QCustomPlot& plot, const PlotStyle& style, const QString& title, const QString& x_label,
                const QString& y_label);

enum class AngleMode { raw, detrended, error_vs_truth };

/// Uncompensated against compensated angle, one pair of traces per gyro; gaps are gaps.
class AnglePlot {
 public:
  AnglePlot(QCustomPlot& plot, const PlotStyle& style);
  /// Draws [t0, t1] of the model at the plot's width; returns the most points in one trace.
  std::size_t draw(const LiveModel& model, AngleMode mode, double t0, double t1);
  void restyle(const PlotStyle& style);
  [[nodiscard]] QCustomPlot& plot() { return plot_; }
  /// The traces of [t0, t1] at full resolution, as CSV (the view's export).
  [[nodiscard]] std::string csv(const LiveModel& model, AngleMode mode, double t0, double t1) const;

 private:
  void ensure_graphs(const LiveModel& model);
  QCustomPlot& plot_;
  PlotStyle style_;
  std::size_t gyros_ = 0;
  AngleMode mode_ = AngleMode::raw;
};

/// One gyro's Allan deviation, uncompensated and compensated (deg/h), with 95 % bounds.
struct AllanCurves {
  std::string serial;
  std::vector<AllanPoint> uncompensated;  ///< of the rate, deg/h
  std::vector<AllanPoint> compensated;
  std::optional<double> arw_compensated_deg_rth;  ///< the τ^-½ guide goes through it
  std::optional<double> arw_uncompensated_deg_rth;
  /// Their 95 % intervals (low, high), which the guides' legend gives where known.
  std::optional<std::array<double, 2>> arw_compensated_95_deg_rth;
  std::optional<std::array<double, 2>> arw_uncompensated_95_deg_rth;
};

/// Converts core's Allan curve of rad/s into deg/h.
std::vector<AllanPoint> to_deg_per_h(const std::vector<AllanPoint>& curve_rad_per_s);

class AllanPlot {
 public:
  AllanPlot(QCustomPlot& plot, const PlotStyle& style);
  void draw(const std::vector<AllanCurves>& curves);
  void restyle(const PlotStyle& style);
  [[nodiscard]] QCustomPlot& plot() { return plot_; }

 private:
  QCustomPlot& plot_;
  PlotStyle style_;
};

/// Estimated against true step per turnaround (simulated sources) with the y = x line.
class StepScatterPlot {
 public:
  StepScatterPlot(QCustomPlot& plot, const PlotStyle& style);
  void draw(const LiveModel& model);
  void restyle(const PlotStyle& style);
  [[nodiscard]] QCustomPlot& plot() { return plot_; }

 private:
  QCustomPlot& plot_;
  PlotStyle style_;
};

/// The applied step per turnaround and the learned Ω_L over time, for every source.
class HistoryPlot {
 public:
  HistoryPlot(QCustomPlot& plot, const PlotStyle& style);
  std::size_t draw(const LiveModel& model, double t0, double t1);
  void restyle(const PlotStyle& style);
  [[nodiscard]] QCustomPlot& plot() { return plot_; }

 private:
  QCustomPlot& plot_;
  PlotStyle style_;
  std::size_t gyros_ = 0;
};

/// Calibration: the training ARW over skip × fit for one estimator (×1e-4 deg/√h).
struct HeatMapData {
  std::string title;
  std::vector<int> skips;
  std::vector<int> fits;
  std::vector<std::vector<double>> values;  ///< [skip][fit]; NaN: not scored
  std::optional<std::pair<int, int>> chosen;
};

class HeatMapPlot {
 public:
  HeatMapPlot(QCustomPlot& plot, const PlotStyle& style);
  void draw(const HeatMapData& data);
  void restyle(const PlotStyle& style);
  [[nodiscard]] QCustomPlot& plot() { return plot_; }

 private:
  QCustomPlot& plot_;
  PlotStyle style_;
};

/// A plot saved as PNG of its own size (or `width`×`height`); false if it could not be written.
bool save_png(QCustomPlot& plot, const QString& path, int width = 0, int height = 0);

}  // namespace rlgc::gui
