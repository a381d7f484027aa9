// SPDX-License-Identifier: GPL-3.0-or-later
// The window against a counter card emulated under umockdev (the real libusb code of daq/):
// the card is unplugged mid-session; the window says so in one sentence, the session ends
// cleanly and its recording is closed and intact, with every event the card sent.
// The emulator (glib, which names a struct field `signals`) before any Qt header (which
// makes `signals` a macro).
#include "usb/emulated_card.hpp"

#include <gtest/gtest.h>
#include <sys/prctl.h>

#include <QPushButton>
#include <QApplication>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTest>

#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "main_window.hpp"
#include "rlgc/replay/recording_reader.hpp"

namespace {

using namespace rlgc;

constexpr int kStartTimeout_ms = 10000;
constexpr int kEndTimeout_ms = 10000;

TEST(WindowUsb, AnUnpluggedCardIsOneSentenceAndTheRecordingIsClosed) {
  (void)prctl(PR_SET_TIMERSLACK, 1);  // the preload sleeps after every ioctl
  UMockdevTestbed* testbed = umockdev_testbed_new();
  ASSERT_TRUE(umockdev_in_mock_environment());
  test::EmulatedCardOptions o;
  o.serial = "EMU-GUI";
  o.sim.duration_s = 60.0;
  o.sim.seed = 7;
  o.paced = true;
  auto card = std::make_unique<test::EmulatedCard>(testbed, o);
  card->plug();

  const std::string rlg = (std::filesystem::temp_directory_path() / ("rlgc_test_gui_usb_" + std::to_string(::getpid()) + ".rlg")).string();
  session::SessionConfig c;
  c.source.spec = "usb:EMU-GUI";
  c.source.usb.reconnect_s = 0.0;  // end at the unplug (the bench default waits 10 s for a replug)
  c.recording.enabled = true;
  c.recording.path = rlg;
  gui::MainWindow w(c, 25.0, false);
  w.show();
  QSignalSpy started(&w, &gui::MainWindow::session_started);
  QSignalSpy ended(&w, &gui::MainWindow::session_ended);
  ASSERT_TRUE(w.start_session());
  ASSERT_TRUE(started.count() == 1 || started.wait(kStartTimeout_ms)) << w.status_text().toStdString();
  ASSERT_TRUE(card->wait_sent(20000, 10.0));
  QTest::qWait(500);  // the window keeps drawing while the card streams
  std::thread unplugger([&] { card->unplug(); });
  ASSERT_TRUE(ended.count() == 1 || ended.wait(kEndTimeout_ms)) << w.status_text().toStdString();
  unplugger.join();

  const std::string s = w.status_text().toStdString();
  EXPECT_NE(s.find("card EMU-GUI unplugged"), std::string::npos) << s;
  EXPECT_NE(s.find("recording closed"), std::string::npos) << s;
  EXPECT_EQ(s.find('\n'), std::string::npos) << s;
  EXPECT_FALSE(w.session_running());
  EXPECT_TRUE(w.start_button()->isEnabled());
  ASSERT_TRUE(w.summary().has_value());

  // Everything the card sent is in the closed file.
  rec::RecordingReader reader(rlg);
  std::uint64_t in_file = 0;
  while (auto chunk = reader.next()) in_file += chunk->events.size();
  EXPECT_TRUE(reader.diagnostics().clean_end) << reader.diagnostics().end_reason;
  EXPECT_EQ(reader.diagnostics().chunks_bad, 0U);
  EXPECT_EQ(in_file, card->sent_digest().count);
  std::uint64_t summarised = 0;
  for (const auto& g : w.summary()->gyros) summarised += g.events;
  EXPECT_EQ(summarised, in_file);
  std::filesystem::remove(rlg);
  card.reset();
  g_clear_object(&testbed);
}

}  // namespace

int main(int argc, char** argv) {
  qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  QApplication::setOrganizationName("rlgc-test");
  QApplication::setApplicationName("test_gui_usb");
  QStandardPaths::setTestModeEnabled(true);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
