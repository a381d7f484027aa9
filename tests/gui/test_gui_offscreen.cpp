// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc-gui end to end, offscreen, as CI and a report script run it: the session the flags
// describe runs, and the window, every plot, the summary and the frame statistics are
// written. Checked: exit status, PNG sizes and that they are not blank, the error against
// the truth far smaller compensated than uncompensated, both colours in the Allan plot, and
// the summary equal to `rlgc bench` with the same flags (every figure but the run's own
// wall time, CPU, memory and recording name). No golden images: fonts differ by machine.
#include <gtest/gtest.h>
#include "support/command_run.hpp"

#include <QColor>
#include <QImage>
#include <QString>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

using CommandRun = rlgc::test::CommandRun;

CommandRun run(const std::string& command) {
  return rlgc::test::run_command(command);
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

/// Distinct colours in the image: a blank (or single-colour) PNG has one or two.
std::size_t colours(const QImage& img) {
  std::set<QRgb> seen;
  for (int y = 0; y < img.height(); y += 3) {
    for (int x = 0; x < img.width(); x += 3) seen.insert(img.pixel(x, y));
  }
  return seen.size();
}

/// Pixels within a small distance of `rgb` (antialiasing blends the edges of a line).
std::size_t pixels_near(const QImage& img, QRgb rgb) {
  const QColor want(rgb);
  std::size_t n = 0;
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      const QColor c(img.pixel(x, y));
      if (std::abs(c.red() - want.red()) + std::abs(c.green() - want.green()) + std::abs(c.blue() - want.blue()) < 24) ++n;
    }
  }
  return n;
}

/// The summary less what belongs to the run rather than the data.
nlohmann::json physics(nlohmann::json j) {
  for (const char* k : {"wall_time_s", "cpu_s", "cpu_percent_of_one_core", "max_rss_mb", "snapshot_interval_s",
                        "snapshot_max_gap_s"}) {
    j.erase(k);  // the machine and the front end, not the gyro
  }
  if (j.contains("recording")) {
    j["recording"].erase("path");
    j["recording"].erase("max_queue_events");
  }
  return j;
}

class GuiOffscreen : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rlgc_test_gui_offscreen_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

constexpr const char* kSessionFlags = "--source sim --seed 1 --duration 5 --pace max --estimator model";

TEST_F(GuiOffscreen, RunsTheSessionAndWritesEveryOutput) {
  const std::string cd = "cd '" + dir_.string() + "' && ";
  const CommandRun gui = run(cd + "XDG_RUNTIME_DIR='" + dir_.string() + "' '" RLGC_GUI_BINARY "' --offscreen " + kSessionFlags +
                      " --autostart --quit-when-done --size 1600x1000 --screenshot out.png --plots plots"
                      " --summary-json s.json --stats-json stats.json");
  ASSERT_EQ(gui.status, 0) << gui.output;
  EXPECT_NE(gui.output.find("status        Ended: duration reached"), std::string::npos) << gui.output;

  const QImage shot(QString::fromStdString((dir_ / "out.png").string()));
  ASSERT_FALSE(shot.isNull());
  EXPECT_EQ(shot.width(), 1600);
  EXPECT_EQ(shot.height(), 1000);
  EXPECT_GT(colours(shot), 50U);
  for (const char* name : {"angle", "angle-detrended", "angle-error", "allan", "turnaround-steps", "turnaround-history"}) {
    const QImage img(QString::fromStdString((dir_ / "plots" / (std::string(name) + ".png")).string()));
    ASSERT_FALSE(img.isNull()) << name;
    EXPECT_EQ(img.width(), 1600) << name;
    EXPECT_EQ(img.height(), 1000) << name;
    EXPECT_GT(colours(img), 20U) << name;
  }
  // Both traces of the Allan plot, in their colours (uncompensated warm, compensated cool).
  const QImage allan(QString::fromStdString((dir_ / "plots" / "allan.png").string()));
  EXPECT_GT(pixels_near(allan, 0xd95f02), 200U);
  EXPECT_GT(pixels_near(allan, 0x1f78b4), 200U);

  // The error against the truth: compensated far inside uncompensated.
  const nlohmann::json stats = read_json(dir_ / "stats.json");
  ASSERT_EQ(stats["error_extent"].size(), 1U) << stats.dump();
  const double unc = stats["error_extent"][0]["uncompensated_arcsec"];
  const double comp = stats["error_extent"][0]["compensated_arcsec"];
  EXPECT_GT(unc, 0.0);
  EXPECT_LT(comp, 0.2 * unc) << stats.dump();
  EXPECT_GT(stats["frames"].get<int>(), 0);
  EXPECT_LE(stats["most_points_in_a_trace"].get<int>(), 4 * stats["plot_width_px"].get<int>());

  // The same summary as the terminal's.
  const CommandRun cli = run(cd + "'" RLGC_BINARY "' bench " + kSessionFlags + " --json b.json");
  ASSERT_EQ(cli.status, 0) << cli.output;
  EXPECT_EQ(physics(read_json(dir_ / "s.json")), physics(read_json(dir_ / "b.json")));
}

TEST_F(GuiOffscreen, RendersASummaryWithoutASession) {
  const std::string cd = "cd '" + dir_.string() + "' && ";
  ASSERT_EQ(run(cd + "'" RLGC_BINARY "' bench " + kSessionFlags + " --no-record --json b.json").status, 0);
  const CommandRun r = run(cd + "XDG_RUNTIME_DIR='" + dir_.string() + "' '" RLGC_GUI_BINARY "' render b.json --plots p --size 800x500");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"allan", "angle-detrended"}) {
    const QImage img(QString::fromStdString((dir_ / "p" / (std::string(name) + ".png")).string()));
    ASSERT_FALSE(img.isNull()) << name << "\n" << r.output;
    EXPECT_EQ(img.width(), 800);
    EXPECT_GT(colours(img), 20U);
  }
}

TEST_F(GuiOffscreen, BadInputIsOneLineAndAStatus) {
  const CommandRun bad_size = run("'" RLGC_GUI_BINARY "' --offscreen --size 12 --autostart --quit-when-done");
  EXPECT_EQ(bad_size.status, 2);
  EXPECT_NE(bad_size.output.find("--size must be WxH"), std::string::npos) << bad_size.output;
  const CommandRun missing = run("'" RLGC_GUI_BINARY "' render /nonexistent/summary.json --plots p");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("cannot read /nonexistent/summary.json"), std::string::npos) << missing.output;
  // A source that cannot open: the session never starts, the window says why, exit 1.
  const CommandRun no_file = run("cd '" + dir_.string() + "' && XDG_RUNTIME_DIR='" + dir_.string() + "' '" RLGC_GUI_BINARY
                          "' --offscreen --source replay:/nonexistent/x.rlg --autostart --quit-when-done");
  EXPECT_EQ(no_file.status, 1) << no_file.output;
  EXPECT_NE(no_file.output.find("/nonexistent/x.rlg"), std::string::npos) << no_file.output;
}

}  // namespace
