// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/frontend/bench_flags.hpp"

#include <fmt/format.h>

#include "rlgc/frontend/usage_error.hpp"
#include "rlgc/session/source_spec.hpp"

namespace rlgc::frontend {

void BenchFlags::add(CLI::App& app) {
  app.add_option("--source", source, "auto (a connected card, else the virtual gyro) | sim | usb[:SERIAL] | replay:FILE")
      ->capture_default_str();
  app.add_option("--duration", duration_s, "session length in card time (s); 0: until stopped")->capture_default_str();
  gyro.add(app);
  profiles.add(app);
  estimator.add(app);
  sim.add(app);
  map.add(app);
  app.add_option("--output", output,
                 "the recording to write (default: rlgc-bench-<source>-<UTC time>.rlg here; replay: none)");
  app.add_flag("--no-record", no_record, "do not record the session");
  usb.add(app);
  app.add_option("--pace", pace, "auto (virtual gyro in real time, replay as fast as possible) | realtime | max")
      ->capture_default_str();
  app.add_option("--history", history_s,
                 "the span of card time the GUI's live plots keep (0: the whole session); the live ARW and "
                 "the summary always cover the whole session, in bounded memory")
      ->capture_default_str();
}

session::SessionConfig BenchFlags::to_config() const {
  session::SessionConfig c;
  c.source.spec = source;
  const session::SourceSpec spec = session::parse_source_spec(source);
  if (const std::string flag = sim.first_given();
      !flag.empty() && spec.kind != session::SourceSpec::Kind::sim && spec.kind != session::SourceSpec::Kind::automatic) {
    throw UsageError(fmt::format("{} describes the virtual gyro; it applies to --source sim only (a card's or a "
                                 "file's gyro is described by --profile and --length/--shape/--dither-freq)",
                                 flag));
  }
  if (!(duration_s >= 0.0)) throw UsageError(fmt::format("--duration must be >= 0 s (got {})", duration_s));
  if (!(history_s >= 0.0)) throw UsageError(fmt::format("--history must be >= 0 s (got {})", history_s));
  if (pace == "max") {
    c.source.pacing = session::Pacing::max;
  } else if (pace == "realtime") {
    c.source.pacing = session::Pacing::paced;
  } else if (pace != "auto") {
    throw UsageError(fmt::format("--pace must be auto, realtime or max (got '{}')", pace));
  }
  gyro.apply(c);
  sim.apply(c, gyro);
  estimator.apply(c);
  profiles.apply(c);
  usb.apply(c);
  map.apply(c);
  c.duration_s = duration_s;
  c.history_s = history_s;
  // A live source is recorded unless told not to; a file only into a named output.
  const bool file_source = spec.kind == session::SourceSpec::Kind::file;
  c.recording.enabled = !no_record && (!file_source || !output.empty());
  c.recording.path = output;
  c.recording.default_prefix = "rlgc-bench";
  return c;
}

}  // namespace rlgc::frontend
