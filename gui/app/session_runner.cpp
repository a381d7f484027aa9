// SPDX-License-Identifier: GPL-3.0-or-later
#include "session_runner.hpp"

#include <QMetaObject>

#include "rlgc/session/session_error.hpp"

namespace rlgc::gui {

class SessionRunner::Observer final : public session::SessionObserver {
 public:
  Observer(std::mutex& mutex, Inbox& inbox) : mutex_(mutex), inbox_(inbox) {}
  [[nodiscard]] std::string_view name() const override { return "gui inbox"; }
  void on_block(const EventBlock& block) override {
    if (block.turnarounds.empty()) return;
    const std::lock_guard lock(mutex_);
    inbox_.truth.insert(inbox_.truth.end(), block.turnarounds.begin(), block.turnarounds.end());
  }
  void on_results(std::size_t compensator, std::span<const TurnaroundRecord> turns,
                  std::span<const AngleSample> angles) override {
    if (compensator != 0 || (turns.empty() && angles.empty())) return;
    const std::lock_guard lock(mutex_);
    inbox_.turns.insert(inbox_.turns.end(), turns.begin(), turns.end());
    inbox_.angles.insert(inbox_.angles.end(), angles.begin(), angles.end());
  }
  void on_snapshot(const session::SessionSnapshot& s) override {
    const std::lock_guard lock(mutex_);
    inbox_.snapshot = s;
    ++inbox_.snapshots;
  }

 private:
  std::mutex& mutex_;
  Inbox& inbox_;
};

SessionRunner::SessionRunner(QObject* parent) : QObject(parent) {
  qRegisterMetaType<rlgc::session::SessionStart>();
  qRegisterMetaType<rlgc::session::SessionSummary>();
}

SessionRunner::~SessionRunner() {
  stop();
  join();
}

bool SessionRunner::start(session::SessionConfig config) {
  if (running_) return false;
  join();
  {
    const std::lock_guard lock(mutex_);
    inbox_.clear();
  }
  running_ = true;
  thread_ = std::jthread([this, config = std::move(config)](std::stop_token stop) mutable {
    auto fail = [this](const std::string& why) {
      running_ = false;
      QMetaObject::invokeMethod(this, [this, why] { emit failed(QString::fromStdString(why)); }, Qt::QueuedConnection);
    };
    try {
      session::Session s(std::move(config));
      s.subscribe(std::make_shared<Observer>(mutex_, inbox_));
      const session::SessionStart start = s.start();
      QMetaObject::invokeMethod(this, [this, start] { emit started(start); }, Qt::QueuedConnection);
      const session::SessionSummary summary = s.run(stop);
      running_ = false;
      QMetaObject::invokeMethod(this, [this, summary] { emit ended(summary); }, Qt::QueuedConnection);
    } catch (const session::SessionError& e) {
      fail(e.what());
    } catch (const std::exception& e) {
      fail(std::string("the session failed: ") + e.what());
    }
  });
  return true;
}

void SessionRunner::stop() {
  if (thread_.joinable()) thread_.request_stop();
}

void SessionRunner::join() {
  if (thread_.joinable()) thread_.join();
}

bool SessionRunner::running() const { return running_; }

void SessionRunner::drain(Inbox& out) {
  out.clear();
  const std::lock_guard lock(mutex_);
  std::swap(out, inbox_);
}

}  // namespace rlgc::gui
