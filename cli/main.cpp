// SPDX-License-Identifier: GPL-3.0-or-later
// rlgc: ring laser gyro lock-in compensation bench tool.
#include <csignal>
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli_error.hpp"
#include "commands.hpp"
#include "rlgc/core/version.hpp"
#include "rlgc/session/session_error.hpp"

namespace {

/// The subcommand that ran (for naming its flags in errors).
const CLI::App& ran(const CLI::App& app) {
  const auto subs = app.get_subcommands();
  return subs.empty() ? app : *subs.front();
}

}  // namespace

int main(int argc, char** argv) {
  // A file-size limit must surface as an error (EFBIG) from write(), not kill the recorder.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"rlgc: lock-in compensation for mechanically dithered ring laser gyros"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(rlgc::kSoftwareVersion));
  rlgc::cli::register_bench(app);
  rlgc::cli::register_devices(app);
  rlgc::cli::register_theory(app);
  rlgc::cli::register_simulate(app);
  rlgc::cli::register_allan(app);
  rlgc::cli::register_paper(app);
  rlgc::cli::register_record(app);
  rlgc::cli::register_replay(app);
  rlgc::cli::register_info(app);
  rlgc::cli::register_turnarounds(app);
  rlgc::cli::register_export(app);
  rlgc::cli::register_import(app);
  rlgc::cli::register_calibrate(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "rlgc: error: {} (see --help)\n", e.what());
    return 2;
  } catch (const rlgc::cli::ExitStatus& e) {
    return e.code;
  } catch (const rlgc::cli::UsageError& e) {
    fmt::print(stderr, "rlgc: error: {}\n", e.what());
    return 2;
  } catch (const rlgc::session::SessionError& e) {
    // Bad settings, files and hardware states are the user's to fix (2); a failure during
    // the session is not (1).
    const std::string message = rlgc::cli::name_flag(ran(app), e.what());
    if (e.kind() == rlgc::session::ErrorKind::io) {
      fmt::print(stderr, "rlgc: failed: {}\n", message);
      return 1;
    }
    fmt::print(stderr, "rlgc: error: {}\n", message);
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "rlgc: failed: {}\n", e.what());
    return 1;
  }
  return 0;
}
