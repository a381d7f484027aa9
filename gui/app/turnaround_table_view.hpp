// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A recording's turnaround table, any span of it: the fitted and applied steps over the span
// as a plot, the rows as a table, the per-gyro figures as a line. Only the span's chunks are
// read (session::read_turnaround_table), so a minute of an overnight run opens at once.
#include <QDialog>
#include <QString>

#include <optional>
#include <string>

class QComboBox;
class QCustomPlot;
class QDoubleSpinBox;
class QLabel;
class QTableWidget;

namespace rlgc::gui {

class TurnaroundTableView : public QDialog {
  Q_OBJECT

 public:
  explicit TurnaroundTableView(QWidget* parent = nullptr);
  /// Opens `path` and shows [from_s, to_s] of `gyro` (nullopt: every gyro). The reason when it
  /// cannot (not a recording, a bad span); also shown in the view.
  std::optional<QString> show_span(const QString& path, double from_s, double to_s, std::optional<int> gyro);
  [[nodiscard]] QString figures_text() const;

 private:
  QString path_;
  QDoubleSpinBox* from_ = nullptr;
  QDoubleSpinBox* to_ = nullptr;
  QComboBox* gyro_ = nullptr;
  QLabel* figures_ = nullptr;
  QCustomPlot* plot_ = nullptr;
  QTableWidget* table_ = nullptr;
};

}  // namespace rlgc::gui
