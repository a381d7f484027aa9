// SPDX-License-Identifier: GPL-3.0-or-later
// The Allan family (ADEV, OADEV, MDEV, HDEV at octave τ) of a phase series read from a file
// of float64 values, timed: the C++ half of bench/allan_vs_numpy.py, which times a plain
// numpy implementation of the same estimators on the same file in the same run.
//   bench_allan FILE [--repeat R] [--jobs J]
// Prints one JSON object: the seconds of each repeat and the curve.
#include <sys/mman.h>
#include <sys/stat.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "rlgc/core/analysis/allan.hpp"
#include "rlgc/core/analysis/allan_stream.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_allan FILE.f64 [--repeat R] [--jobs J]\n");
    return 2;
  }
  const std::string path = argv[1];
  int repeat = 3;
  unsigned jobs = std::max(1U, std::thread::hardware_concurrency());
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--jobs") == 0) jobs = static_cast<unsigned>(std::atoi(argv[i + 1]));
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  struct stat st {};
  if (fd < 0 || ::fstat(fd, &st) != 0 || st.st_size % 8 != 0) {
    std::fprintf(stderr, "bench_allan: cannot read %s as float64 values\n", path.c_str());
    return 1;
  }
  const auto bytes = static_cast<std::size_t>(st.st_size);
  void* map = ::mmap(nullptr, bytes, PROT_READ, MAP_PRIVATE, fd, 0);
  if (map == MAP_FAILED) return 1;
  const std::span<const double> x(static_cast<const double*>(map), bytes / 8);
  // Page the file in once, so that every repeat (and numpy's) reads it from memory.
  double touch = 0.0;
  for (std::size_t i = 0; i < x.size(); i += 512) touch += x[i];

  const std::vector<std::size_t> factors = rlgc::octave_factors(x.size());
  nlohmann::json out{{"samples", x.size()}, {"jobs", jobs}, {"factors", factors}, {"seconds", nlohmann::json::array()}};
  std::vector<rlgc::AllanPoint> curve;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const rlgc::SpanPhaseStore store(x);
    rlgc::StreamingAllan allan(store, factors);
    allan.set_jobs(jobs);
    allan.update();
    curve = allan.curve(1.0);
    out["seconds"].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  for (const char* key : {"adev", "oadev", "mdev", "hdev"}) out[key] = nlohmann::json::array();
  for (const rlgc::AllanPoint& p : curve) {
    out["adev"].push_back(p.adev);
    out["oadev"].push_back(p.oadev);
    out["mdev"].push_back(p.mdev);
    out["hdev"].push_back(p.hdev);
  }
  out["touch"] = touch;
  fmt::print("{}\n", out.dump());
  ::munmap(map, bytes);
  ::close(fd);
  return 0;
}
