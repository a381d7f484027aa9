#include "estimator_options.hpp"

#include <fmt/format.h>

namespace rlgc::cli {

void add_estimator_options(CLI::App& app, EstimatorOptions& o) {
  EstimatorSettings& s = o.settings;
  app.add_option("--estimator", o.name,
                 "turnaround estimator: none | paper (eqs. 7-9) | joint (shared-curvature fit) | "
                 "model (Fresnel prediction, Ω_L and β learned online)")
      ->capture_default_str();
  app.add_option("--skip", s.skip, "joint/model: crossings nearest the turnaround skipped per side")
      ->capture_default_str();
  app.add_option("--fit", s.fit, "joint/model: crossings fitted per side")->capture_default_str();
  app.add_option("--paper-points", s.paper_points, "paper: crossings per side (3 or 4)")
      ->capture_default_str();
  app.add_flag("!--paper-all-crossings", s.paper_zero_crossings_only,
               "paper: fit every quadrature crossing instead of only the zero crossings of sin ψ");
  app.add_option("--forgetting", s.forgetting,
                 "model: RLS forgetting factor (memory ≈ 1/(1-λ) turnarounds)")->capture_default_str();
  app.add_option("--model-warmup", s.model_warmup,
                 "model: turnarounds learned before the model's prediction is applied")
      ->capture_default_str();
  app.add_option("--accuracy", o.accuracy_mil, "alignment accuracy for the alignment times (mil)")
      ->capture_default_str();
}

std::string EstimatorOptions::finish() {
  const auto kind = parse_estimator(name);
  if (!kind) return fmt::format("estimator must be none, paper, joint or model (got '{}')", name);
  settings.kind = *kind;
  if (!(accuracy_mil > 0.0)) return fmt::format("accuracy must be > 0 mil (got {})", accuracy_mil);
  return settings.validate();
}

}  // namespace rlgc::cli
