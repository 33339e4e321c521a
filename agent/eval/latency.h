// `fsdvln table latency`: the paper's Tables 2 and 3 for one model on one episode set, lockstep
// beside async (without and with fresh) beside virtual — each mode an evaluation of its own
// (evaluation.h) in DIR/runs/MODE, then the tables from their timing.jsonl and episodes.jsonl.
// The virtual run declares the latencies the async run measured (median slow ms per frame,
// median fast ms per pass), so it is the async schedule on the simulated clock at a real UAV's
// pace. Formats: docs/formats.md ("Latency tables").
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace fsd::agent::eval {

struct LatencyConfig {
  std::string data;   // the episode file
  std::string model;  // the fsd model
  long long limit = 200;
  std::uint64_t seed = 0;
  double time_scale = 0.01;  // the async runs'
  // Lockstep and virtual episodes in parallel; the async runs always fly one episode at a time
  // (each has three threads of its own, and its latencies are the figure).
  int threads = 2;
  std::string out;
  bool force = false;
};

struct LatencyReport {
  std::string markdown;  // what latency.md holds
  std::string summary;   // one line for people
};

// Writes DIR/latency.md, DIR/table2.csv, DIR/table3.csv and DIR/runs/{lockstep, async,
// async_fresh, virtual}/. `progress` gets a line per phase.
LatencyReport latencyTables(const LatencyConfig& config,
                            const std::function<void(const std::string&)>& progress = {});

}  // namespace fsd::agent::eval
