// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Runs a session on its own thread for the window. The session's observer only appends what
// arrives to a small locked inbox and returns: it never waits for the GUI, so the GUI can
// never make the acquisition drop an event. The window drains the inbox on its timer. The
// start, the end and any error reach the window as queued calls on its own thread.
#include <QObject>
#include <QString>

#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "rlgc/session/session.hpp"

namespace rlgc::gui {

/// What arrived since the last drain.
struct Inbox {
  std::vector<TurnaroundRecord> turns;  ///< of the first compensator
  std::vector<AngleSample> angles;
  std::vector<TurnaroundTruth> truth;
  std::optional<session::SessionSnapshot> snapshot;  ///< the newest
  std::size_t snapshots = 0;

  void clear() {
    turns.clear();
    angles.clear();
    truth.clear();
    snapshot.reset();
    snapshots = 0;
  }
};

class SessionRunner : public QObject {
  Q_OBJECT

 public:
  explicit SessionRunner(QObject* parent = nullptr);
  ~SessionRunner() override;

  /// Opens and runs a session on a new thread (its source opens there: a card that is slow
  /// to answer does not freeze the window). False if one is already running.
  bool start(session::SessionConfig config);
  /// Asks the session to stop (a card is drained, the file closed); returns at once.
  void stop();
  /// Waits for the session thread to end (after stop()).
  void join();
  [[nodiscard]] bool running() const;

  /// Swaps what arrived into `out` (cleared first).
  void drain(Inbox& out);

 signals:
  void started(const rlgc::session::SessionStart& start);
  void ended(const rlgc::session::SessionSummary& summary);
  /// One sentence for the window; the session ended (or never began) and its file is closed.
  void failed(const QString& sentence);

 private:
  class Observer;
  std::mutex mutex_;
  Inbox inbox_;
  std::jthread thread_;
  std::atomic<bool> running_{false};
};

}  // namespace rlgc::gui

Q_DECLARE_METATYPE(rlgc::session::SessionStart)
Q_DECLARE_METATYPE(rlgc::session::SessionSummary)
