// SPDX-License-Identifier: GPL-3.0-or-later
// Gyro profiles as TOML: round trip, the effective values, and every way a file can be wrong
// (each one line that says where).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "rlgc/calib/profile_toml.hpp"
#include "rlgc/core/defaults.hpp"

using namespace rlgc;
using namespace rlgc::calib;

namespace {

constexpr const char* kHead = "schema = \"rlgc.gyro-profile\"\nschema_version = 1\n";

GyroProfile full_profile() {
  GyroProfile p;
  p.gyro.serial = "G-1234/A \"quoted\"";
  p.gyro.shape = CavityShape::square;
  p.gyro.perimeter_m = 0.34;
  p.gyro.k_fringes_per_rad = 123456.789012345;
  p.gyro.k_source = KSource::calibration;
  p.gyro.dither_freq_hz = 412.5;
  p.gyro.dither_peak_rate_deg_per_s = 98.1;
  p.readout.decode = DecodeMode::quadrature;
  p.readout.card = "SN0042";
  p.readout.group = 2;
  p.readout.channel_a = 6;
  p.readout.channel_b = 7;
  p.readout.channel_pickoff = 8;
  p.readout.threshold_a_mv = -2.5;
  p.readout.threshold_b_mv = 0.0;
  p.readout.threshold_pickoff_mv = 20.0;
  p.estimator.kind = EstimatorKind::joint;
  p.estimator.skip = 2;
  p.estimator.fit = 12;
  p.estimator.paper_points = 3;
  p.estimator.paper_zero_crossings_only = false;
  p.estimator.forgetting = 0.9999;
  p.estimator.warmup = 50;
  p.lockin.rate_deg_per_s = 0.0481;
  p.lockin.rate_sigma_deg_per_s = 0.0003;
  p.lockin.beta_rad = -0.1;
  p.lockin.beta_sigma_rad = 0.01;
  p.lockin.beta_drift_rad_per_h = 0.42;
  p.lockin.beta_drift_sigma_rad_per_h = 0.05;
  p.calibration.date_utc = "2026-12-15T10:00:00Z";
  p.calibration.software = "rlgc 0.1.0";
  p.calibration.method = "sweep";
  p.calibration.train_fraction = 0.6;
  p.calibration.data_s = 600.0;
  p.calibration.recordings = {"a.rlg", "b c.rlg"};
  p.quality.arw_train_deg_rth = 1.2e-4;
  p.quality.arw_test_deg_rth = 1.3e-4;
  p.quality.arw_test_lo_deg_rth = 1.1e-4;
  p.quality.arw_test_hi_deg_rth = 1.5e-4;
  p.quality.arw_uncompensated_deg_rth = 3.1e-3;
  p.quality.dither_freq_measured_hz = 412.49;
  p.quality.dither_peak_rate_measured_deg_per_s = 98.3;
  return p;
}

std::string error_of(const std::string& text) {
  try {
    (void)parse_profile(text, "p.toml");
  } catch (const ProfileError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(GyroProfile, RoundTripsEveryFieldExactly) {
  const GyroProfile p = full_profile();
  const std::string text = to_toml(p);
  const LoadedProfile back = parse_profile(text, "round.toml");
  EXPECT_EQ(back.profile, p) << text;
  EXPECT_TRUE(back.warnings.empty());
  EXPECT_EQ(back.hash, profile_hash(text));
  EXPECT_EQ(back.hash.size(), 16U);
  // A second trip writes the very same text.
  EXPECT_EQ(to_toml(back.profile), text);
}

TEST(GyroProfile, EffectiveValuesFillTheDefaults) {
  GyroProfile p;
  p.gyro.serial = "X";
  EXPECT_EQ(p.effective_perimeter_m(), defaults::kPerimeter_m);
  EXPECT_NEAR(p.effective_k_fringes_per_rad(), 85155.0, 1.0);
  EXPECT_EQ(p.effective_k_source(), KSource::geometry);
  EXPECT_EQ(p.effective_dither_freq_hz(), defaults::kDitherFreq_hz);
  EXPECT_EQ(p.effective_estimator().kind, EstimatorKind::model);
  p.gyro.perimeter_m = 0.15;
  EXPECT_NEAR(p.effective_k_fringes_per_rad(), 85155.0 * 0.15 / 0.28, 1.0);  // K ∝ L
  p.gyro.k_fringes_per_rad = 50000.0;
  EXPECT_EQ(p.effective_k_fringes_per_rad(), 50000.0);
  const GyroProfile c = complete(p);
  EXPECT_TRUE(c.gyro.shape && c.gyro.k_fringes_per_rad && c.estimator.fit && c.estimator.forgetting && c.readout.decode);
  EXPECT_EQ(c.effective_estimator().fit, EstimatorSettings{}.fit);
}

TEST(GyroProfile, AMinimalFileIsEnough) {
  const LoadedProfile p = parse_profile(std::string(kHead) + "[gyro]\nserial = \"G7\"\nperimeter_m = 0.15\n", "m.toml");
  EXPECT_EQ(p.profile.gyro.serial, "G7");
  EXPECT_EQ(*p.profile.gyro.perimeter_m, 0.15);
  EXPECT_FALSE(p.profile.estimator.kind);
}

TEST(GyroProfile, IntegersAreAcceptedWhereNumbersAreExpected) {
  const LoadedProfile p =
      parse_profile(std::string(kHead) + "[gyro]\nserial = \"G7\"\ndither_freq_hz = 400\n", "int.toml");
  EXPECT_EQ(*p.profile.gyro.dither_freq_hz, 400.0);
}

TEST(GyroProfile, BadTomlSaysWhere) {
  const std::string e = error_of(std::string(kHead) + "[gyro]\nserial = = \"G7\"\n");
  EXPECT_NE(e.find("p.toml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("not valid TOML"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(GyroProfile, WrongTypeSaysWhereAndWhat) {
  const std::string e = error_of(std::string(kHead) + "[gyro]\nserial = \"G7\"\nperimeter_m = \"28 cm\"\n");
  EXPECT_NE(e.find("p.toml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("gyro.perimeter_m must be a number (got a string)"), std::string::npos) << e;
  const std::string k = error_of(std::string(kHead) + "[estimator]\nkind = \"magic\"\n[gyro]\nserial = \"G\"\n");
  EXPECT_NE(k.find("estimator.kind must be none, paper, joint or model (got 'magic')"), std::string::npos) << k;
  const std::string t = error_of(std::string(kHead) + "gyro = 3\n");
  EXPECT_NE(t.find("gyro must be a table"), std::string::npos) << t;
}

TEST(GyroProfile, BadValuesAreRefusedWithTheirKey) {
  const std::string e = error_of(std::string(kHead) + "[gyro]\nserial = \"G7\"\nperimeter_m = -1.0\n");
  EXPECT_NE(e.find("gyro.perimeter_m must be > 0 m"), std::string::npos) << e;
  EXPECT_NE(e.find("p.toml:5:"), std::string::npos) << e;
  const std::string f = error_of(std::string(kHead) + "[gyro]\nserial = \"G7\"\n[estimator]\nfit = 1\n");
  EXPECT_NE(f.find("estimator: fit must be >= 5"), std::string::npos) << f;
  EXPECT_NE(f.find("p.toml:5:"), std::string::npos) << f;  // the [estimator] table
}

TEST(GyroProfile, UnknownKeysAreWarningsWithTheirPlace) {
  const LoadedProfile p = parse_profile(
      std::string(kHead) + "colour = \"blue\"\n[gyro]\nserial = \"G7\"\nmass_kg = 1.5\n[mounting]\nx = 1\n", "u.toml");
  ASSERT_EQ(p.warnings.size(), 3U);
  EXPECT_NE(p.warnings[0].find("u.toml:3:"), std::string::npos) << p.warnings[0];
  EXPECT_NE(p.warnings[0].find("unknown key 'colour' (ignored)"), std::string::npos) << p.warnings[0];
  bool mass = false;
  for (const auto& w : p.warnings) mass = mass || w.find("unknown key 'gyro.mass_kg'") != std::string::npos;
  EXPECT_TRUE(mass);
}

TEST(GyroProfile, ANewerSchemaIsRefused) {
  const std::string e = error_of("schema = \"rlgc.gyro-profile\"\nschema_version = 2\n[gyro]\nserial = \"G\"\n");
  EXPECT_NE(e.find("schema version 2"), std::string::npos) << e;
  EXPECT_NE(e.find("use a newer rlgc"), std::string::npos) << e;
  EXPECT_NE(e.find("p.toml:2:"), std::string::npos) << e;
}

TEST(GyroProfile, NotAProfileAndNoSerialAreRefused) {
  EXPECT_NE(error_of("[gyro]\nserial = \"G\"\n").find("not an rlgc gyro profile"), std::string::npos);
  EXPECT_NE(error_of("schema = \"other\"\nschema_version = 1\n").find("not an rlgc gyro profile"), std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) + "[gyro]\nperimeter_m = 0.28\n").find("gyro.serial is missing"),
            std::string::npos);
  EXPECT_NE(error_of(kHead).find("no [gyro] table"), std::string::npos);
}

TEST(GyroProfile, FilesAndDirectories) {
  const auto dir = std::filesystem::temp_directory_path() / "rlgc_test_profiles";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  GyroProfile p = full_profile();
  p.gyro.serial = "G1";
  std::ofstream(dir / profile_file_name("G1", "20261201")) << to_toml(p);
  p.gyro.serial = "G2";
  std::ofstream(dir / profile_file_name("G2", "20261202")) << to_toml(p);
  std::ofstream(dir / "notes.txt") << "not a profile";
  const auto all = load_profile_dir(dir);
  ASSERT_EQ(all.size(), 2U);
  EXPECT_EQ(all[0].profile.gyro.serial, "G1");
  EXPECT_EQ(all[1].profile.gyro.serial, "G2");
  EXPECT_EQ(profile_file_name("SN 1/g0", "20261215"), "SN_1_g0-20261215.toml");
  EXPECT_THROW((void)load_profile(dir / "missing.toml"), ProfileError);
  std::ofstream(dir / "bad.toml") << "[[[";
  EXPECT_THROW((void)load_profile_dir(dir), ProfileError);
  std::filesystem::remove_all(dir);
}
