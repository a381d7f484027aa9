// SPDX-License-Identifier: GPL-3.0-or-later
#include "turnaround_table_view.hpp"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QVBoxLayout>
#include <qcustomplot.h>

#include <cmath>
#include <limits>
#include <vector>

#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/session/session_error.hpp"
#include "rlgc/session/turnaround_table.hpp"

namespace rlgc::gui {
namespace {

/// Rows the plot and the table show at most (an hour of one gyro is 2.9 M rows; a table item
/// per cell costs ≈ 100 bytes): the figures always cover every row of the span.
constexpr std::size_t kMaxPlottedRows = 200000;
constexpr std::size_t kMaxTableRows = 20000;
constexpr double kMaxSpan_s = 1e9;
constexpr int kColumns = 8;

QString number(double v, int digits = 6) { return std::isfinite(v) ? QString::number(v, 'g', digits) : QString("n/a"); }

}  // namespace

TurnaroundTableView::TurnaroundTableView(QWidget* parent) : QDialog(parent) {
  setWindowTitle("Turnaround table");
  auto* layout = new QVBoxLayout(this);
  auto* controls = new QHBoxLayout;
  from_ = new QDoubleSpinBox;
  to_ = new QDoubleSpinBox;
  for (QDoubleSpinBox* b : {from_, to_}) {
    b->setRange(0.0, kMaxSpan_s);
    b->setDecimals(3);
    b->setSuffix(" s");
  }
  gyro_ = new QComboBox;
  gyro_->addItem("every gyro", -1);
  for (int g = 0; g < 8; ++g) gyro_->addItem(QString("gyro %1").arg(g), g);
  auto* show = new QPushButton("Show");
  controls->addWidget(new QLabel("card time from"));
  controls->addWidget(from_);
  controls->addWidget(new QLabel("to"));
  controls->addWidget(to_);
  controls->addWidget(gyro_);
  controls->addWidget(show);
  controls->addStretch();
  layout->addLayout(controls);
  figures_ = new QLabel;
  figures_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  figures_->setWordWrap(true);
  layout->addWidget(figures_);
  plot_ = new QCustomPlot;
  plot_->setMinimumHeight(260);
  plot_->xAxis->setLabel("card time (s)");
  plot_->yAxis->setLabel("step (mrad)");
  plot_->legend->setVisible(true);
  layout->addWidget(plot_, 2);
  table_ = new QTableWidget(0, kColumns);
  table_->setHorizontalHeaderLabels({"gyro", "time (s)", "direction", "fit step (mrad)", "fit σ (mrad)",
                                     "applied (mrad)", "model", "reversals"});
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  layout->addWidget(table_, 3);
  connect(show, &QPushButton::clicked, this, [this] {
    const int g = gyro_->currentData().toInt();
    show_span(path_, from_->value(), to_->value(), g < 0 ? std::nullopt : std::optional<int>(g));
  });
}

std::optional<QString> TurnaroundTableView::show_span(const QString& path, double from_s, double to_s,
                                                      std::optional<int> gyro) {
  path_ = path;
  setWindowTitle(QString("Turnaround table — %1").arg(path));
  from_->setValue(from_s);
  to_->setValue(to_s);
  gyro_->setCurrentIndex(gyro ? *gyro + 1 : 0);
  session::TurnaroundQuery q;
  q.from_s = from_s;
  q.to_s = to_s;
  if (gyro) q.gyro = static_cast<std::size_t>(*gyro);
  std::vector<TurnaroundRecord> rows;
  session::TurnaroundSpan span;
  try {
    span = session::read_turnaround_table(path.toStdString(), q, [&](const TurnaroundRecord& t) {
      if (rows.size() < kMaxPlottedRows) rows.push_back(t);
    });
  } catch (const session::SessionError& e) {
    const QString why = QString::fromStdString(e.what());
    figures_->setText(why);
    table_->setRowCount(0);
    plot_->clearGraphs();
    plot_->replot();
    return why;
  }
  QStringList lines;
  if (!span.has_table) lines << "This file holds no turnaround table (recorded by an older rlgc, or not by a session).";
  if (span.has_table && span.gyros.empty()) lines << "No turnarounds in this span.";
  std::uint64_t total = 0;
  for (const session::TurnaroundSpanFigures& g : span.gyros) {
    total += g.rows;
    lines << QString("gyro %1: %2 turnarounds from %3 to %4 s, %5 estimated, applied step RMS %6 mrad, fits' σ median %7; "
                     "model %8 consistent, %9 blended, %10 fallback, %11 learning")
                 .arg(g.gyro)
                 .arg(g.rows)
                 .arg(g.first_s, 0, 'f', 3)
                 .arg(g.last_s, 0, 'f', 3)
                 .arg(g.estimated)
                 .arg(number(g.rms_applied_rad * 1e3, 4))
                 .arg(g.median_fit_sigma_rad ? number(*g.median_fit_sigma_rad * 1e3, 3) + " mrad" : QString("n/a"))
                 .arg(g.health[static_cast<std::size_t>(ModelHealth::consistent)])
                 .arg(g.health[static_cast<std::size_t>(ModelHealth::blended)])
                 .arg(g.health[static_cast<std::size_t>(ModelHealth::fallback)])
                 .arg(g.health[static_cast<std::size_t>(ModelHealth::learning)]);
  }
  const std::size_t tabled = std::min(rows.size(), kMaxTableRows);
  if (total > tabled) {
    lines << QString("Plotted the first %1 and listed the first %2 of %3 rows; narrow the span for the rest.")
                 .arg(rows.size())
                 .arg(tabled)
                 .arg(total);
  }
  if (span.by_index) {
    lines << QString("Read %1 table chunks, found by the file's table index; %2 other table chunks not read.")
                 .arg(span.chunks_read)
                 .arg(span.chunks_skipped);
  } else {
    lines << QString("Read %1 table chunks, found by walking the chunk headers (no usable index: %2); %3 other chunks passed over.")
                 .arg(span.chunks_read)
                 .arg(QString::fromStdString(span.walk_reason))
                 .arg(span.chunks_skipped);
  }
  figures_->setText(lines.join("\n"));

  table_->setRowCount(static_cast<int>(tabled));
  QVector<double> t, fit, applied;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const TurnaroundRecord& r = rows[i];
    t.push_back(r.time_s);
    fit.push_back(r.fit_step_rad * 1e3);
    applied.push_back(r.estimated ? r.applied_step_rad * 1e3 : std::numeric_limits<double>::quiet_NaN());
    if (i >= tabled) continue;
    const int row = static_cast<int>(i);
    const QString cells[kColumns] = {QString::number(r.gyro), QString::number(r.time_s, 'f', 6),
                                     r.phase_minimum ? "minimum" : "maximum", number(r.fit_step_rad * 1e3),
                                     number(r.fit_sigma_rad * 1e3, 3), number(r.applied_step_rad * 1e3),
                                     QString::fromStdString(std::string(to_string(r.model_health))),
                                     QString::number(r.reversals)};
    for (int c = 0; c < kColumns; ++c) table_->setItem(row, c, new QTableWidgetItem(cells[c]));
  }
  plot_->clearGraphs();
  auto add = [&](const QVector<double>& y, const QString& name, const QColor& colour) {
    QCPGraph* g = plot_->addGraph();
    g->setName(name);
    g->setLineStyle(QCPGraph::lsNone);
    g->setScatterStyle(QCPScatterStyle(QCPScatterStyle::ssDisc, colour, colour, 3));
    g->setData(t, y);
  };
  add(fit, "fitted step", QColor(160, 160, 160));
  add(applied, "applied step", QColor(200, 60, 40));
  plot_->rescaleAxes();
  // A margin, so the extreme steps are not drawn on the frame.
  constexpr double kMarginFraction = 0.05;
  const QCPRange y = plot_->yAxis->range();
  plot_->yAxis->setRange(y.lower - kMarginFraction * y.size(), y.upper + kMarginFraction * y.size());
  plot_->replot();
  return std::nullopt;
}

QString TurnaroundTableView::figures_text() const { return figures_->text(); }

}  // namespace rlgc::gui
