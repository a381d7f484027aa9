// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/gui/plots.hpp"

#include <qcustomplot.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "rlgc/core/units.hpp"

namespace rlgc::gui {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFallbackColumns = 800;  // a plot not laid out yet
constexpr int kTraceWidth = 2;

/// Traces of gyro 0, 1, 2, …: warm for uncompensated, cool for compensated.
constexpr std::array<QRgb, 4> kWarm{0xd95f02, 0xe7298a, 0xa6761d, 0xff7f00};
constexpr std::array<QRgb, 4> kCool{0x1f78b4, 0x1b9e77, 0x7570b3, 0x33a02c};

int columns_of(const QCustomPlot& plot) {
  const int w = plot.axisRect()->width();
  return w > 16 ? w : kFallbackColumns;
}

QCPTextElement* title_of(QCustomPlot& plot) {
  if (plot.plotLayout()->rowCount() > 1) {
    if (auto* t = qobject_cast<QCPTextElement*>(plot.plotLayout()->element(0, 0))) return t;
  }
  return nullptr;
}

void style_axis(QCPAxis* a, const PlotStyle& s) {
  a->setBasePen(QPen(s.foreground, 1));
  a->setTickPen(QPen(s.foreground, 1));
  a->setSubTickPen(QPen(s.foreground, 1));
  a->setTickLabelColor(s.foreground);
  a->setLabelColor(s.foreground);
  a->setTickLabelFont(s.font);
  a->setLabelFont(s.font);
  a->grid()->setPen(QPen(s.grid, 1, Qt::DotLine));
  a->grid()->setSubGridPen(QPen(s.grid.lighter(s.dark ? 80 : 115), 1, Qt::DotLine));
}

void set_points(QCPGraph* g, const std::vector<PlotPoint>& pts, double (*map)(double, double, double),
                double a, double b) {
  QVector<double> x;
  QVector<double> y;
  x.reserve(static_cast<int>(pts.size()));
  y.reserve(static_cast<int>(pts.size()));
  for (const PlotPoint& p : pts) {
    x.push_back(p.t);
    y.push_back(std::isnan(p.v) ? kNaN : map(p.t, p.v, a) + b);
  }
  g->setData(x, y, true);
}

double identity(double, double v, double) { return v; }

}  // namespace

QColor PlotStyle::uncompensated(std::size_t gyro) const { return QColor(kWarm[gyro % kWarm.size()]); }
QColor PlotStyle::compensated(std::size_t gyro) const { return QColor(kCool[gyro % kCool.size()]); }

PlotStyle PlotStyle::make(bool dark) {
  PlotStyle s;
  s.dark = dark;
  s.background = dark ? QColor(0x1e, 0x1f, 0x22) : QColor(Qt::white);
  s.foreground = dark ? QColor(0xdd, 0xdd, 0xdd) : QColor(0x20, 0x20, 0x20);
  s.grid = dark ? QColor(0x55, 0x55, 0x5a) : QColor(0xc8, 0xc8, 0xc8);
  s.font = QFont("DejaVu Sans", 10);
  s.title_font = QFont("DejaVu Sans", 12, QFont::Bold);
  return s;
}

void style_plot(QCustomPlot& plot, const PlotStyle& s, const QString& title, const QString& x_label,
                const QString& y_label) {
  plot.setBackground(QBrush(s.background));
  plot.axisRect()->setBackground(QBrush(s.background));
  for (QCPAxis* a : {plot.xAxis, plot.yAxis, plot.xAxis2, plot.yAxis2}) style_axis(a, s);
  plot.xAxis->setLabel(x_label);
  plot.yAxis->setLabel(y_label);
  plot.legend->setBrush(QBrush(s.background));
  plot.legend->setTextColor(s.foreground);
  plot.legend->setBorderPen(QPen(s.grid));
  plot.legend->setFont(s.font);
  QCPTextElement* t = title_of(plot);
  if (t == nullptr) {
    plot.plotLayout()->insertRow(0);
    t = new QCPTextElement(&plot, title, s.title_font);
    plot.plotLayout()->addElement(0, 0, t);
  }
  t->setText(title);
  t->setFont(s.title_font);
  t->setTextColor(s.foreground);
}

// ---- angle ---------------------------------------------------------------------------------

AnglePlot::AnglePlot(QCustomPlot& plot, const PlotStyle& style) : plot_(plot), style_(style) {
  plot_.legend->setVisible(true);
  plot_.setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  plot_.axisRect()->setRangeZoom(Qt::Horizontal | Qt::Vertical);
  restyle(style);
}

void AnglePlot::restyle(const PlotStyle& style) {
  style_ = style;
  const char* y = mode_ == AngleMode::raw ? "angle turned (deg)"
                  : mode_ == AngleMode::detrended ? "angle less its mean rate (arcsec)"
                                                  : "error against the truth (arcsec)";
  const char* title = mode_ == AngleMode::raw ? "Dither-free angle, uncompensated and compensated"
                      : mode_ == AngleMode::detrended ? "Angle random walk: the angle less the input rate"
                                                      : "Lock-in error against the simulator's truth";
  style_plot(plot_, style_, title, "card time (s)", y);
  for (int i = 0; i < plot_.graphCount(); ++i) {
    const auto g = static_cast<std::size_t>(i / 2);
    plot_.graph(i)->setPen(QPen(i % 2 == 0 ? style_.uncompensated(g) : style_.compensated(g), kTraceWidth));
  }
}

void AnglePlot::ensure_graphs(const LiveModel& model) {
  if (gyros_ == model.gyros().size() && plot_.graphCount() == static_cast<int>(2 * gyros_)) return;
  plot_.clearGraphs();
  gyros_ = model.gyros().size();
  for (std::size_t g = 0; g < gyros_; ++g) {
    const QString serial = QString::fromStdString(model.gyros()[g].serial);
    QCPGraph* u = plot_.addGraph();
    u->setName(serial + " uncompensated");
    QCPGraph* c = plot_.addGraph();
    c->setName(serial + " compensated");
  }
  restyle(style_);
}

std::size_t AnglePlot::draw(const LiveModel& model, AngleMode mode, double t0, double t1) {
  if (mode != mode_) {
    mode_ = mode;
    restyle(style_);
  }
  ensure_graphs(model);
  const auto columns = static_cast<std::size_t>(columns_of(plot_));
  std::size_t most = 0;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (std::size_t g = 0; g < gyros_; ++g) {
    const GyroSeries& s = model.gyros()[g];
    const SeriesPyramid& pu = mode == AngleMode::error_vs_truth ? s.error_uncompensated_arcsec : s.angle_uncompensated_deg;
    const SeriesPyramid& pc = mode == AngleMode::error_vs_truth ? s.error_compensated_arcsec : s.angle_compensated_deg;
    std::vector<PlotPoint> u = pu.query(t0, t1, columns);
    std::vector<PlotPoint> c = pc.query(t0, t1, columns);
    if (mode == AngleMode::detrended && !pc.empty()) {
      // The input rate, estimated by the compensated angle's mean rate over the whole series
      // (its random walk is the smaller), removed from both; in arcsec.
      const double span = pc.last_t() - pc.first_t();
      const std::vector<PlotPoint> ends = pc.raw(pc.last_t(), pc.last_t());
      const double last = ends.empty() ? 0.0 : ends.back().v;
      const double rate = span > 0.0 ? last / span : 0.0;  // deg/s (the series starts at 0)
      for (auto* pts : {&u, &c}) {
        for (PlotPoint& p : *pts) {
          if (!std::isnan(p.v)) p.v = (p.v - rate * (p.t - pc.first_t())) * 3600.0;
        }
      }
    }
    set_points(plot_.graph(static_cast<int>(2 * g)), u, identity, 0.0, 0.0);
    set_points(plot_.graph(static_cast<int>(2 * g + 1)), c, identity, 0.0, 0.0);
    most = std::max({most, u.size(), c.size()});
    for (const auto* pts : {&u, &c}) {
      for (const PlotPoint& p : *pts) {
        if (std::isnan(p.v)) continue;
        lo = std::min(lo, p.v);
        hi = std::max(hi, p.v);
      }
    }
  }
  plot_.xAxis->setRange(t0, t1);
  if (lo <= hi) {
    const double pad = std::max(0.05 * (hi - lo), 1e-9);
    plot_.yAxis->setRange(lo - pad, hi + pad);
  }
  return most;
}

std::string AnglePlot::csv(const LiveModel& model, AngleMode mode, double t0, double t1) const {
  std::ostringstream out;
  out.precision(12);
  out << (mode == AngleMode::error_vs_truth ? "gyro,time_s,uncompensated_error_arcsec,compensated_error_arcsec\n"
                                            : "gyro,time_s,uncompensated_deg,compensated_deg\n");
  for (const GyroSeries& s : model.gyros()) {
    const SeriesPyramid& pu = mode == AngleMode::error_vs_truth ? s.error_uncompensated_arcsec : s.angle_uncompensated_deg;
    const SeriesPyramid& pc = mode == AngleMode::error_vs_truth ? s.error_compensated_arcsec : s.angle_compensated_deg;
    const std::vector<PlotPoint> u = pu.raw(t0, t1);
    const std::vector<PlotPoint> c = pc.raw(t0, t1);
    for (std::size_t i = 0; i < u.size() && i < c.size(); ++i) {
      if (std::isnan(u[i].v)) continue;
      out << s.serial << ',' << u[i].t << ',' << u[i].v << ',' << c[i].v << '\n';
    }
  }
  return out.str();
}

// ---- Allan ---------------------------------------------------------------------------------

std::vector<AllanPoint> to_deg_per_h(const std::vector<AllanPoint>& curve) {
  std::vector<AllanPoint> out = curve;
  for (AllanPoint& p : out) {
    p.adev = rad_per_s_to_deg_per_h(p.adev);
    p.oadev = rad_per_s_to_deg_per_h(p.oadev);
    p.mdev = rad_per_s_to_deg_per_h(p.mdev);
    p.oadev_lo = rad_per_s_to_deg_per_h(p.oadev_lo);
    p.oadev_hi = rad_per_s_to_deg_per_h(p.oadev_hi);
  }
  return out;
}

AllanPlot::AllanPlot(QCustomPlot& plot, const PlotStyle& style) : plot_(plot), style_(style) {
  plot_.legend->setVisible(true);
  for (QCPAxis* a : {plot_.xAxis, plot_.yAxis}) {
    a->setScaleType(QCPAxis::stLogarithmic);
    QSharedPointer<QCPAxisTickerLog> ticker(new QCPAxisTickerLog);
    a->setTicker(ticker);
    a->setNumberFormat("eb");
    a->setNumberPrecision(0);
  }
  plot_.setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  restyle(style);
}

void AllanPlot::restyle(const PlotStyle& style) {
  style_ = style;
  style_plot(plot_, style_, "Overlapping Allan deviation of the dither-free rate (95 % bounds)", "averaging time τ (s)",
             "σ(τ) (deg/h)");
}

void AllanPlot::draw(const std::vector<AllanCurves>& curves) {
  plot_.clearPlottables();
  double tmin = std::numeric_limits<double>::infinity(), tmax = 0.0;
  double dmin = std::numeric_limits<double>::infinity(), dmax = 0.0;
  for (std::size_t g = 0; g < curves.size(); ++g) {
    const AllanCurves& c = curves[g];
    for (int which = 0; which < 2; ++which) {
      const std::vector<AllanPoint>& pts = which == 0 ? c.uncompensated : c.compensated;
      if (pts.empty()) continue;
      const QColor colour = which == 0 ? style_.uncompensated(g) : style_.compensated(g);
      QCPGraph* graph = plot_.addGraph();
      graph->setName(QString::fromStdString(c.serial) + (which == 0 ? " uncompensated" : " compensated"));
      graph->setPen(QPen(colour, kTraceWidth));
      graph->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, colour, 6));
      QVector<double> tau, dev, minus, plus;
      for (const AllanPoint& p : pts) {
        tau.push_back(p.tau_s);
        dev.push_back(p.oadev);
        minus.push_back(p.oadev - p.oadev_lo);
        plus.push_back(p.oadev_hi - p.oadev);
        tmin = std::min(tmin, p.tau_s);
        tmax = std::max(tmax, p.tau_s);
        dmin = std::min(dmin, p.oadev_lo > 0.0 ? p.oadev_lo : p.oadev);
        dmax = std::max(dmax, p.oadev_hi);
      }
      graph->setData(tau, dev, true);
      auto* bars = new QCPErrorBars(plot_.xAxis, plot_.yAxis);
      bars->removeFromLegend();
      bars->setDataPlottable(graph);
      bars->setData(minus, plus);
      bars->setPen(QPen(colour, 1));
      const std::optional<double>& arw = which == 0 ? c.arw_uncompensated_deg_rth : c.arw_compensated_deg_rth;
      if (arw && *arw > 0.0) {
        // σ(τ) = N/√τ: N in deg/√h is N·60 deg/h·√s.
        QCPGraph* guide = plot_.addGraph();
        const std::optional<std::array<double, 2>>& interval =
            which == 0 ? c.arw_uncompensated_95_deg_rth : c.arw_compensated_95_deg_rth;
        QString name = QString("τ^-½ through ARW %1 deg/√h").arg(*arw, 0, 'g', 3);
        if (interval) name += QString(" (95 %: %1–%2)").arg((*interval)[0], 0, 'g', 3).arg((*interval)[1], 0, 'g', 3);
        guide->setName(name);
        guide->setPen(QPen(colour, 1, Qt::DashLine));
        QVector<double> gt{tau.front(), tau.back()};
        QVector<double> gv{*arw * 60.0 / std::sqrt(tau.front()), *arw * 60.0 / std::sqrt(tau.back())};
        guide->setData(gt, gv, true);
      }
    }
  }
  if (tmax > 0.0) {
    plot_.xAxis->setRange(tmin / 1.5, tmax * 1.5);
    plot_.yAxis->setRange(dmin / 2.0, dmax * 2.0);
  }
}

// ---- turnarounds ---------------------------------------------------------------------------

StepScatterPlot::StepScatterPlot(QCustomPlot& plot, const PlotStyle& style) : plot_(plot), style_(style) {
  plot_.legend->setVisible(true);
  plot_.setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  restyle(style);
}

void StepScatterPlot::restyle(const PlotStyle& style) {
  style_ = style;
  style_plot(plot_, style_, "Estimated against true step per turnaround", "true step (rad)", "estimated step (rad)");
}

void StepScatterPlot::draw(const LiveModel& model) {
  plot_.clearPlottables();
  plot_.clearItems();
  double lim = 0.0;
  for (std::size_t g = 0; g < model.gyros().size(); ++g) {
    const GyroSeries& s = model.gyros()[g];
    if (s.step_pairs.empty()) continue;
    QCPGraph* graph = plot_.addGraph();
    graph->setName(QString::fromStdString(s.serial));
    graph->setLineStyle(QCPGraph::lsNone);
    graph->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, style_.compensated(g), 3));
    QVector<double> x, y;
    for (const auto& [truth, estimate] : s.step_pairs) {
      x.push_back(truth);
      y.push_back(estimate);
      lim = std::max({lim, std::abs(truth), std::abs(estimate)});
    }
    graph->setData(x, y);
  }
  auto* diagonal = new QCPItemStraightLine(&plot_);
  diagonal->point1->setCoords(0.0, 0.0);
  diagonal->point2->setCoords(1.0, 1.0);
  diagonal->setPen(QPen(style_.foreground, 1, Qt::DashLine));
  if (lim > 0.0) {
    plot_.xAxis->setRange(-1.05 * lim, 1.05 * lim);
    plot_.yAxis->setRange(-1.05 * lim, 1.05 * lim);
  }
  if (plot_.graphCount() == 0) {
    auto* note = new QCPItemText(&plot_);
    note->position->setType(QCPItemPosition::ptAxisRectRatio);
    note->position->setCoords(0.5, 0.5);
    note->setText("n/a: the truth exists only for simulated sources");
    note->setColor(style_.foreground);
    note->setFont(style_.font);
  }
}

HistoryPlot::HistoryPlot(QCustomPlot& plot, const PlotStyle& style) : plot_(plot), style_(style) {
  plot_.legend->setVisible(true);
  plot_.yAxis2->setVisible(true);
  plot_.setInteractions(QCP::iRangeDrag | QCP::iRangeZoom);
  plot_.axisRect()->setRangeZoom(Qt::Horizontal);
  restyle(style);
}

void HistoryPlot::restyle(const PlotStyle& style) {
  style_ = style;
  style_plot(plot_, style_, "Applied step per turnaround and the learned lock-in rate", "card time (s)",
             "applied step (rad)");
  plot_.yAxis2->setLabel("learned Ω_L (deg/s)");
}

std::size_t HistoryPlot::draw(const LiveModel& model, double t0, double t1) {
  if (gyros_ != model.gyros().size()) {
    plot_.clearGraphs();
    gyros_ = model.gyros().size();
    for (std::size_t g = 0; g < gyros_; ++g) {
      const QString serial = QString::fromStdString(model.gyros()[g].serial);
      QCPGraph* steps = plot_.addGraph(plot_.xAxis, plot_.yAxis);
      steps->setName(serial + " applied step");
      steps->setLineStyle(QCPGraph::lsNone);
      steps->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, style_.compensated(g), 3));
      QCPGraph* lockin = plot_.addGraph(plot_.xAxis, plot_.yAxis2);
      lockin->setName(serial + " learned Ω_L");
      lockin->setPen(QPen(style_.uncompensated(g), kTraceWidth));
    }
  }
  const auto columns = static_cast<std::size_t>(columns_of(plot_));
  std::size_t most = 0;
  for (std::size_t g = 0; g < gyros_; ++g) {
    const GyroSeries& s = model.gyros()[g];
    const std::vector<PlotPoint> steps = s.step_applied_rad.query(t0, t1, columns);
    const std::vector<PlotPoint> lockin = s.lockin_deg_per_s.query(t0, t1, columns);
    set_points(plot_.graph(static_cast<int>(2 * g)), steps, identity, 0.0, 0.0);
    set_points(plot_.graph(static_cast<int>(2 * g + 1)), lockin, identity, 0.0, 0.0);
    most = std::max({most, steps.size(), lockin.size()});
  }
  plot_.xAxis->setRange(t0, t1);
  plot_.yAxis->rescale();
  plot_.yAxis2->rescale();
  return most;
}

// ---- calibration ---------------------------------------------------------------------------

HeatMapPlot::HeatMapPlot(QCustomPlot& plot, const PlotStyle& style) : plot_(plot), style_(style) { restyle(style); }

void HeatMapPlot::restyle(const PlotStyle& style) {
  style_ = style;
  style_plot(plot_, style_, "Training ARW over skip × fit", "fit: crossings fitted per side",
             "skip: crossings skipped per side");
}

void HeatMapPlot::draw(const HeatMapData& d) {
  plot_.clearPlottables();
  plot_.clearItems();
  for (int i = plot_.plotLayout()->elementCount() - 1; i >= 0; --i) {
    if (auto* scale = qobject_cast<QCPColorScale*>(plot_.plotLayout()->elementAt(i))) plot_.plotLayout()->remove(scale);
  }
  if (d.skips.empty() || d.fits.empty()) return;
  if (QCPTextElement* t = title_of(plot_)) t->setText(QString::fromStdString(d.title));
  auto* map = new QCPColorMap(plot_.xAxis, plot_.yAxis);
  map->data()->setSize(static_cast<int>(d.fits.size()), static_cast<int>(d.skips.size()));
  map->data()->setRange(QCPRange(d.fits.front(), d.fits.back()), QCPRange(d.skips.front(), d.skips.back()));
  for (std::size_t s = 0; s < d.skips.size(); ++s) {
    for (std::size_t f = 0; f < d.fits.size(); ++f) {
      const double v = d.values[s][f];
      // Log scale: the interesting windows differ by factors, not by increments.
      map->data()->setCell(static_cast<int>(f), static_cast<int>(s), std::isfinite(v) && v > 0.0 ? std::log10(v) : kNaN);
    }
  }
  auto* scale = new QCPColorScale(&plot_);
  plot_.plotLayout()->addElement(plot_.plotLayout()->rowCount() - 1, 1, scale);
  scale->setType(QCPAxis::atRight);
  scale->axis()->setLabel("log₁₀ ARW (×1e-4 deg/√h)");
  style_axis(scale->axis(), style_);
  map->setColorScale(scale);
  map->setGradient(QCPColorGradient(QCPColorGradient::gpThermal).inverted());
  map->setInterpolate(false);
  map->rescaleDataRange(true);
  plot_.xAxis->setRange(d.fits.front() - 0.5, d.fits.back() + 0.5);
  plot_.yAxis->setRange(d.skips.front() - 0.5, d.skips.back() + 0.5);
  for (QCPAxis* a : {plot_.xAxis, plot_.yAxis}) {
    QSharedPointer<QCPAxisTickerFixed> whole(new QCPAxisTickerFixed);
    whole->setTickStep(1.0);
    whole->setScaleStrategy(QCPAxisTickerFixed::ssNone);
    a->setTicker(whole);
  }
  const QCPRange range = map->dataRange();
  for (std::size_t s = 0; s < d.skips.size(); ++s) {
    for (std::size_t f = 0; f < d.fits.size(); ++f) {
      if (!std::isfinite(d.values[s][f])) continue;
      auto* label = new QCPItemText(&plot_);
      label->position->setCoords(d.fits[f], d.skips[s]);
      const bool chosen = d.chosen && d.chosen->first == d.skips[s] && d.chosen->second == d.fits[f];
      label->setText(QString::number(d.values[s][f], 'f', d.values[s][f] < 10.0 ? 2 : 0) + (chosen ? " ★" : ""));
      QFont font = style_.font;
      font.setPointSize(8);
      font.setBold(chosen);
      label->setFont(font);
      // Light text on the dark (high-ARW) end of the gradient.
      const double x = range.size() > 0.0 ? (std::log10(d.values[s][f]) - range.lower) / range.size() : 0.0;
      label->setColor(chosen || x < 0.55 ? QColor(Qt::black) : QColor(Qt::white));
      if (chosen) label->setBrush(QBrush(QColor(255, 255, 255, 200)));
    }
  }
}

bool save_png(QCustomPlot& plot, const QString& path, int width, int height) {
  return plot.savePng(path, width, height);
}

}  // namespace rlgc::gui
