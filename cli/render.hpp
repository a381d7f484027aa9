// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Session results for a person: a few aligned lines per gyro, "n/a (why)" where a figure
// could not be measured.
#include <string>

#include "rlgc/session/session_observer.hpp"
#include "rlgc/session/session_summary.hpp"

namespace rlgc::cli {

/// "0.003114" (fmt spec) or "n/a (reason)".
std::string figure(const session::Figure& f, const char* spec = "{:.6f}");

/// The estimator, truth, Allan, lock-in and alignment lines of one compensator.
void print_compensation(const session::CompensationFigures& c);
/// The virtual gyro's own lines (random walk against eq. 6, turnaround errors).
void print_simulator(const session::SimulatorFigures& s);
/// Set-up notes (profiles chosen, overrides), once each, on stderr.
void print_notes(const session::SessionStart& start);
/// The notes a session added while it ran (after the first `noted`, which print_notes showed).
void print_run_notes(const session::SessionSummary& summary, std::size_t noted);
/// "recording     PATH (N bytes, …)".
void print_recording(const session::RecordingFigures& r, std::uint64_t events);

}  // namespace rlgc::cli
