// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
#include <CLI/CLI.hpp>

namespace rlgc::cli {

// Each registers its subcommand; the callback runs it (and throws UsageError on bad input).
void register_theory(CLI::App& app);
void register_simulate(CLI::App& app);
void register_allan(CLI::App& app);
void register_paper(CLI::App& app);
void register_record(CLI::App& app);
void register_replay(CLI::App& app);
void register_info(CLI::App& app);
void register_turnarounds(CLI::App& app);
void register_export(CLI::App& app);
void register_import(CLI::App& app);
void register_bench(CLI::App& app);
void register_devices(CLI::App& app);
void register_calibrate(CLI::App& app);

}  // namespace rlgc::cli
