#pragma once
// Flags that choose and tune the turnaround estimator, shared by every compensating command.
#include <string>

#include <CLI/CLI.hpp>

#include "rlgc/core/compensator/estimator.hpp"

namespace rlgc::cli {

struct EstimatorOptions {
  std::string name = "model";
  EstimatorSettings settings;
  double accuracy_mil = 1.0;  ///< alignment accuracy for the alignment-time figures

  /// Parses the name into settings; returns the first problem, naming its flag.
  [[nodiscard]] std::string finish();
};

void add_estimator_options(CLI::App& app, EstimatorOptions& options);

}  // namespace rlgc::cli
