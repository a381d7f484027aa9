// SPDX-License-Identifier: GPL-3.0-or-later
// The window under Qt Test, offscreen: the Start/Stop state machine (signals, button and
// panel states), the live table against the session's snapshot, Stop within a second, a
// replay in the window against `rlgc replay --json`, and the failures a bench meets -- a
// source that cannot open, a corrupted and a truncated recording -- each one sentence in
// the window with the session ended cleanly.
#include <gtest/gtest.h>

#include <memory>
#include "support/command_run.hpp"

#include <QApplication>
#include <QElapsedTimer>
#include <QPushButton>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTest>
#include <qcustomplot.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "main_window.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/gui/plots.hpp"
#include "rlgc/session/session.hpp"

namespace {

using namespace rlgc;
namespace fs = std::filesystem;

constexpr int kStartTimeout_ms = 10000;
constexpr int kStopWithin_ms = 1000;  // the bound: Stop takes effect within a second

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("rlgc_test_gui_" + std::to_string(::getpid()) + "_" + name)).string();
}

session::SessionConfig sim(double duration_s, session::Pacing pacing) {
  session::SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = pacing;
  c.duration_s = duration_s;
  return c;
}

/// A recording of the virtual gyro made by the session library.
std::string record(const std::string& name, double duration_s) {
  session::SessionConfig c = sim(duration_s, session::Pacing::max);
  c.source.simulator.seed = 3;
  c.recording.enabled = true;
  c.recording.path = temp_path(name);
  session::Session s(c);
  (void)s.run();
  return c.recording.path;
}

std::vector<char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string run(const std::string& command, int* status) {
  const rlgc::test::CommandRun r = rlgc::test::run_command(command);
  *status = r.status;
  return r.output;
}

/// Runs the window's session to its end (or fails after `timeout_ms`).
bool run_to_end(gui::MainWindow& w, int timeout_ms) {
  QSignalSpy ended(&w, &gui::MainWindow::session_ended);
  if (!w.start_session()) return false;
  return ended.wait(timeout_ms);
}

class Window : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { QStandardPaths::setTestModeEnabled(true); }  // QSettings of its own
};

TEST_F(Window, StartAndStopDriveTheButtonsAndTheTableFollowsTheSnapshot) {
  gui::MainWindow w(sim(3600.0, session::Pacing::paced), 25.0, false);
  w.resize(1600, 1000);
  w.show();
  ASSERT_TRUE(w.start_button()->isEnabled());
  ASSERT_FALSE(w.stop_button()->isEnabled());
  QSignalSpy started(&w, &gui::MainWindow::session_started);
  QSignalSpy ended(&w, &gui::MainWindow::session_ended);
  QTest::mouseClick(w.start_button(), Qt::LeftButton);
  ASSERT_TRUE(started.count() == 1 || started.wait(kStartTimeout_ms));
  EXPECT_TRUE(w.session_running());
  EXPECT_FALSE(w.start_button()->isEnabled());
  EXPECT_TRUE(w.stop_button()->isEnabled());
  // A second Start is refused while one runs.
  EXPECT_FALSE(w.start_session());

  // Let a few snapshots arrive (four a second), then compare in one go: the table is filled
  // in the same frame that takes the snapshot into the model.
  QTest::qWait(1500);
  const auto& snap = w.model().snapshot();
  ASSERT_TRUE(snap.has_value());
  ASSERT_EQ(w.table()->rowCount(), static_cast<int>(snap->gyros.size()));
  for (std::size_t g = 0; g < snap->gyros.size(); ++g) {
    const auto row = static_cast<int>(g);
    const session::GyroSnapshot& s = snap->gyros[g];
    EXPECT_EQ(w.table()->item(row, 0)->text().toStdString(), s.serial);
    EXPECT_EQ(w.table()->item(row, 1)->text().toULongLong(), s.events);
    EXPECT_EQ(w.table()->item(row, 3)->text().toULongLong(), s.turnarounds);
    ASSERT_TRUE(s.angle_uncompensated_deg && s.angle_compensated_deg);
    EXPECT_DOUBLE_EQ(w.table()->item(row, 4)->text().toDouble(), std::stod(QString::number(*s.angle_uncompensated_deg, 'f', 6).toStdString()));
    EXPECT_DOUBLE_EQ(w.table()->item(row, 5)->text().toDouble(), std::stod(QString::number(*s.angle_compensated_deg, 'f', 6).toStdString()));
    EXPECT_GT(s.events, 0U);
  }

  QElapsedTimer clock;
  clock.start();
  QTest::mouseClick(w.stop_button(), Qt::LeftButton);
  EXPECT_FALSE(w.stop_button()->isEnabled());  // at once: no second Stop
  ASSERT_TRUE(ended.count() == 1 || ended.wait(5 * kStopWithin_ms));
  EXPECT_LT(clock.elapsed(), kStopWithin_ms);
  EXPECT_FALSE(w.session_running());
  EXPECT_TRUE(w.start_button()->isEnabled());
  EXPECT_FALSE(w.stop_button()->isEnabled());
  ASSERT_TRUE(w.summary().has_value());
  EXPECT_EQ(w.summary()->ended, "stopped");
  EXPECT_TRUE(w.status_text().startsWith("Ended: stopped")) << w.status_text().toStdString();
  EXPECT_EQ(w.table()->item(0, 10)->text(), "ended");

  // And it starts again.
  QSignalSpy again(&w, &gui::MainWindow::session_started);
  ASSERT_TRUE(w.start_session());
  ASSERT_TRUE(again.wait(kStartTimeout_ms));
  w.stop_session();
  ASSERT_TRUE(ended.wait(5 * kStopWithin_ms));
}

/// A window replaying `rlg` as fast as it reads, run to its end (a failure if it does not end).
std::unique_ptr<gui::MainWindow> replayed(const std::string& rlg) {
  session::SessionConfig c;
  c.source.spec = "replay:" + rlg;
  c.source.pacing = session::Pacing::max;
  auto w = std::make_unique<gui::MainWindow>(c, 25.0, false);
  w->show();
  EXPECT_TRUE(run_to_end(*w, 60000)) << w->status_text().toStdString();
  return w;
}

TEST_F(Window, AReplayGivesTheTurnaroundCountOfTheTerminal) {
  const std::string rlg = record("replay.rlg", 8.0);
  const std::unique_ptr<gui::MainWindow> window = replayed(rlg);
  const gui::MainWindow& w = *window;
  ASSERT_TRUE(w.summary().has_value()) << w.status_text().toStdString();
  const auto& comp = w.summary()->gyros.at(0).compensations.at(0);

  int status = -1;
  const std::string json = temp_path("replay.json");
  const std::string out = run("'" RLGC_BINARY "' replay '" + rlg + "' --json '" + json + "'", &status);
  ASSERT_EQ(status, 0) << out;
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  const std::uint64_t cli_turns = j.contains("gyros") ? j["gyros"][0]["turnarounds"].get<std::uint64_t>()
                                                      : j["turnarounds"].get<std::uint64_t>();
  EXPECT_GT(cli_turns, 1000U);
  EXPECT_EQ(comp.counters.turnarounds, cli_turns);
  EXPECT_EQ(w.table()->item(0, 3)->text().toULongLong(), cli_turns);
  // The ended table gives the whole session's angle turned and the learned constants.
  ASSERT_TRUE(comp.angle_turned_uncompensated_deg && comp.angle_turned_compensated_deg);
  EXPECT_EQ(w.table()->item(0, 4)->text(), QString::number(*comp.angle_turned_uncompensated_deg, 'f', 6));
  EXPECT_EQ(w.table()->item(0, 5)->text(), QString::number(*comp.angle_turned_compensated_deg, 'f', 6));
  ASSERT_TRUE(comp.learned_lockin_rad_per_s());
  EXPECT_NE(w.table()->item(0, 8)->text(), "n/a");
  // The uncompensated ARW's 95 % interval is its cell's tooltip, the summary's figures.
  const session::Figure lo = comp.arw_allan_bound_rad_per_rt_s(false, false);
  const session::Figure hi = comp.arw_allan_bound_rad_per_rt_s(false, true);
  ASSERT_TRUE(lo && hi);
  EXPECT_EQ(w.table()->item(0, 6)->toolTip(), QString("95 %: %1 – %2 deg/√h")
                                                  .arg(QString::number(rad_per_rt_s_to_deg_per_rt_h(*lo), 'g', 4),
                                                       QString::number(rad_per_rt_s_to_deg_per_rt_h(*hi), 'g', 4)));
  // The Allan plot is the summary's whole-session curve, though the window's worker keeps
  // its own running sums from the samples it was handed a few at a time.
  ASSERT_EQ(w.allan_curves().size(), 1U);
  const auto plotted = w.allan_curves()[0].compensated;
  const auto summary = gui::to_deg_per_h(comp.allan_compensated.curve);
  ASSERT_EQ(plotted.size(), summary.size());
  ASSERT_GE(plotted.size(), 8U);
  for (std::size_t i = 0; i < plotted.size(); ++i) {
    EXPECT_EQ(plotted[i].tau_s, summary[i].tau_s);
    EXPECT_EQ(plotted[i].oadev, summary[i].oadev);
  }
  EXPECT_EQ(w.allan_curves()[0].uncompensated.size(), gui::to_deg_per_h(comp.allan_uncompensated.curve).size());
  // The plot's τ^-½ guide carries the summary's interval of the ARW it goes through.
  const auto& interval = w.allan_curves()[0].arw_uncompensated_95_deg_rth;
  ASSERT_TRUE(interval.has_value());
  EXPECT_EQ((*interval)[0], rad_per_rt_s_to_deg_per_rt_h(*lo));
  EXPECT_EQ((*interval)[1], rad_per_rt_s_to_deg_per_rt_h(*hi));
  QCustomPlot drawn;
  gui::AllanPlot plot(drawn, gui::PlotStyle::make(false));
  plot.draw(w.allan_curves());
  bool named = false;
  for (int i = 0; i < drawn.graphCount(); ++i) {
    named = named || drawn.graph(i)->name() == QString("τ^-½ through ARW %1 deg/√h (95 %: %2–%3)")
                                                    .arg(*w.allan_curves()[0].arw_uncompensated_deg_rth, 0, 'g', 3)
                                                    .arg((*interval)[0], 0, 'g', 3)
                                                    .arg((*interval)[1], 0, 'g', 3);
  }
  EXPECT_TRUE(named) << "no guide's legend gives the uncompensated ARW's interval";
  fs::remove(rlg);
  fs::remove(json);
}

TEST_F(Window, ARunTooShortForASnapshotStillFillsItsTableAndSaysWhatWasNotMeasured) {
  // 120 ms at the fastest pace ends before the first snapshot: the table is the summary's.
  // (The edge angle's samples start once the dither's frequency is measured, 64 half cycles
  // in: the run must hold them.)
  const std::string rlg = record("short.rlg", 0.12);
  const std::unique_ptr<gui::MainWindow> window = replayed(rlg);
  const gui::MainWindow& w = *window;
  ASSERT_TRUE(w.summary().has_value()) << w.status_text().toStdString();
  const auto& comp = w.summary()->gyros.at(0).compensations.at(0);
  ASSERT_TRUE(comp.angle_turned_uncompensated_deg);
  ASSERT_NE(w.table()->item(0, 4), nullptr);
  EXPECT_EQ(w.table()->item(0, 4)->text(), QString::number(*comp.angle_turned_uncompensated_deg, 'f', 6));
  ASSERT_NE(w.table()->item(0, 5), nullptr);
  EXPECT_FALSE(w.table()->item(0, 5)->text().isEmpty());
  EXPECT_EQ(w.table()->item(0, 6)->text(), "n/a");  // no Allan ARW from 120 ms
  EXPECT_TRUE(w.table()->item(0, 6)->toolTip().startsWith("no interval: ")) << w.table()->item(0, 6)->toolTip().toStdString();
  EXPECT_EQ(w.table()->item(0, 10)->text(), "ended");
  fs::remove(rlg);
}

TEST_F(Window, ASourceThatCannotOpenIsOneSentence) {
  session::SessionConfig c;
  c.source.spec = "replay:/nonexistent/x.rlg";
  gui::MainWindow w(c, 25.0, false);
  w.show();
  ASSERT_TRUE(run_to_end(w, kStartTimeout_ms));
  EXPECT_FALSE(w.session_running());
  EXPECT_FALSE(w.summary().has_value());
  EXPECT_TRUE(w.start_button()->isEnabled());
  const std::string s = w.status_text().toStdString();
  EXPECT_EQ(s.rfind("Could not start the session: ", 0), 0U) << s;
  EXPECT_NE(s.find("/nonexistent/x.rlg"), std::string::npos) << s;
  EXPECT_EQ(s.find('\n'), std::string::npos) << s;
}

/// Replays a damaged recording in the window to its end: the status must be one sentence
/// containing `says`, the window ready again, and at least `turnarounds` compensated.
void replays_cleanly(const std::string& rlg, const std::string& says, std::uint64_t turnarounds) {
  const std::unique_ptr<gui::MainWindow> window = replayed(rlg);
  const gui::MainWindow& w = *window;
  ASSERT_TRUE(w.summary().has_value()) << w.status_text().toStdString();
  const std::string s = w.status_text().toStdString();
  EXPECT_NE(s.find(says), std::string::npos) << s;
  EXPECT_EQ(s.find('\n'), std::string::npos) << s;
  EXPECT_TRUE(w.start_button()->isEnabled());
  EXPECT_GT(w.summary()->gyros.at(0).compensations.at(0).counters.turnarounds, turnarounds);
}

TEST_F(Window, ACorruptedRecordingEndsCleanlyAndSaysWhatWasSkipped) {
  const std::string rlg = record("corrupt.rlg", 4.0);
  std::vector<char> bytes = slurp(rlg);
  for (std::size_t i = 0; i < 8; ++i) bytes[bytes.size() / 2 + i] = static_cast<char>(bytes[bytes.size() / 2 + i] ^ 0x5a);
  spit(rlg, bytes);
  replays_cleanly(rlg, "damaged chunk(s) skipped", 1000U);
  fs::remove(rlg);
}

TEST_F(Window, ATruncatedRecordingEndsCleanlyAndSaysWhere) {
  const std::string rlg = record("truncated.rlg", 4.0);
  std::vector<char> bytes = slurp(rlg);
  bytes.resize(bytes.size() * 6 / 10);  // a crash mid-chunk: no closing record
  spit(rlg, bytes);
  replays_cleanly(rlg, "file: cut short", 500U);
  fs::remove(rlg);
}

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  QApplication::setOrganizationName("rlgc-test");
  QApplication::setApplicationName("test_gui");
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
