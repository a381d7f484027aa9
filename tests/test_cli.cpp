// The rlgc command as a user meets it: exit codes, one-line errors naming the flag, JSON.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status = -1;
  std::string output;  // stdout and stderr together
};

Result run(const std::string& args) {
  const std::string cmd = std::string(RLGC_BINARY) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

int lines(const std::string& s) {
  int n = 0;
  for (const char c : s) n += c == '\n';
  return n;
}

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("rlgc_test_cli_" + name);
}

}  // namespace

class BadSimulateInput : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(BadSimulateInput, OneLineErrorNamingTheFlag) {
  const auto& [args, flag] = GetParam();
  const Result r = run("simulate --duration 0.01 " + args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find(flag), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadSimulateInput,
    ::testing::Values(std::pair{std::string("--length -0.28"), std::string("--length")},
                      std::pair{std::string("--length 0"), std::string("--length")},
                      std::pair{std::string("--clock 0"), std::string("--clock")},
                      std::pair{std::string("--clock -1e6"), std::string("--clock")},
                      std::pair{std::string("--duration 0"), std::string("--duration")},
                      std::pair{std::string("--duration -5"), std::string("--duration")},
                      std::pair{std::string("--shape hexagon"), std::string("--shape")},
                      std::pair{std::string("--dither-amp 0.01"), std::string("--dither-amp")},
                      std::pair{std::string("--channels triple"), std::string("--channels")},
                      std::pair{std::string("--length abc"), std::string("--length")},
                      std::pair{std::string("--json /nonexistent-dir/out.json"), std::string("--json")},
                      std::pair{std::string("--no-such-flag 1"), std::string("--no-such-flag")}));

TEST(Cli, SimulateWritesTheSummaryJson) {
  const auto path = temp_file("simulate.json");
  std::filesystem::remove(path);
  const Result r = run("simulate --length 0.28 --lockin 0.05 --clock 100e6 --duration 1 --seed 1 --json " +
                       path.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"events", "turnarounds", "duration_s", "k_fringes_per_rad", "rw_theory_deg_rth",
                          "rw_true_deg_rth", "turnaround_error_rms_rad", "fresnel_rms_rel"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["duration_s"].get<double>(), 1.0);
  EXPECT_NEAR(j["turnarounds"].get<double>(), 799.0, 1.0);
  EXPECT_NEAR(j["k_fringes_per_rad"].get<double>(), 85155.0, 1.0);
  EXPECT_NEAR(j["rw_true_deg_rth"].get<double>() / j["rw_theory_deg_rth"].get<double>(), 1.0, 0.15);
  EXPECT_GT(j["events"].get<double>(), 3.5e5);
  std::filesystem::remove(path);
}

TEST(Cli, TheoryPrintsTheEquations) {
  const Result r = run("theory --length 0.28 --lockin 0.05");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("eq. 6"), std::string::npos);
  EXPECT_NE(r.output.find("0.0031"), std::string::npos);  // deg/rt-h
  const Result bad = run("theory --length -1");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(lines(bad.output), 1);
  EXPECT_NE(bad.output.find("--length"), std::string::npos);
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "theory ", "simulate "}) {
    const Result r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
  const Result sim = run("simulate --help");
  for (const char* flag : {"--length", "--shape", "--lockin", "--beta", "--dither-freq", "--dither-amp",
                           "--dither-noise", "--input-rate", "--clock", "--jitter", "--channels",
                           "--duration", "--seed", "--json"}) {
    EXPECT_NE(sim.output.find(flag), std::string::npos) << flag;
  }
  EXPECT_NE(sim.output.find("(Hz)"), std::string::npos);  // units in the help
}
