#include "bench/bench.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "core/json_reader.h"
#include "core/table.h"
#include "core/text.h"
#include "worlds/world_json.h"

namespace fsd::bench {

BenchParam param(const std::string& key, double value) {
  return {key, value};
}
BenchParam param(const std::string& key, long long value) {
  return {key, value};
}
BenchParam param(const std::string& key, int value) {
  return {key, static_cast<long long>(value)};
}
BenchParam param(const std::string& key, const std::string& value) {
  return {key, value};
}
BenchParam param(const std::string& key, const char* value) {
  return {key, std::string(value)};
}
BenchParam param(const std::string& key, std::vector<long long> value) {
  return {key, std::move(value)};
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<double> timeRepeats(int repeats, const std::function<void()>& work) {
  std::vector<double> ms;
  ms.reserve(static_cast<std::size_t>(std::max(repeats, 0)));
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    work();
    const auto t1 = std::chrono::steady_clock::now();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return ms;
}

namespace {
double threadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}
}  // namespace

std::vector<double> timeRepeatsCpu(int repeats, const std::function<void()>& work,
                                   std::vector<double>& cpuMs) {
  cpuMs.clear();
  return timeRepeats(repeats, [&] {
    const double c0 = threadCpuMs();
    work();
    cpuMs.push_back(threadCpuMs() - c0);
  });
}

worlds::Pose flightPose(const worlds::Bounds& b, int i, int frames) {
  const double cx = 0.5 * (b.min.x + b.max.x), cy = 0.5 * (b.min.y + b.max.y);
  const double r = 0.3 * std::min(b.max.x - b.min.x, b.max.y - b.min.y);
  const double a = 2 * worlds::kPi * i / frames;
  const double sway = 0.35 * std::sin(3 * a);
  return {{cx + r * std::cos(a), cy + r * std::sin(a), 25.0 + 10.0 * std::sin(2 * a)},
          a + worlds::kPi / 2 + sway};
}

namespace {
std::string examplesDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FSDVLN_EXAMPLES")) return env;
  for (const char* dir : {"worlds/examples", "../worlds/examples", "../../worlds/examples"}) {
    if (fs::exists(fs::path(dir) / "demo.json")) return dir;
  }
  return FSDVLN_SOURCE_DIR "/worlds/examples";
}
}  // namespace

std::string repositoryFile(const std::string& rel) {
  return (std::filesystem::path(examplesDir()) / ".." / ".." / rel).lexically_normal().string();
}

std::vector<BenchWorld> exampleBenchWorlds(const std::vector<std::string>& files, bool quick,
                                           const std::string& suite) {
  namespace fs = std::filesystem;
  std::vector<BenchWorld> out;
  if (!files.empty()) {
    for (const std::string& f : files) {
      out.push_back({fs::path(f).stem().string(), worlds::loadWorld(f)});
    }
    return out;
  }
  const fs::path dir = examplesDir();
  std::vector<std::string> names = {"demo"};
  for (worlds::Style style : worlds::kAllStyles) names.emplace_back(worlds::toString(style));
  for (const std::string& name : names) {
    const fs::path file = dir / (name + ".json");
    if (fs::exists(file)) out.push_back({name, worlds::loadWorld(file.string())});
    if (quick && !out.empty()) break;
  }
  if (out.empty()) {
    throw Error("bench " + suite + ": no worlds: expected " + (dir / "demo.json").string() +
                " (set FSDVLN_EXAMPLES or pass --world FILE)");
  }
  return out;
}

namespace {
bool nativeBuild() {
#ifdef FSDVLN_NATIVE_BUILD
  return true;
#else
  return false;
#endif
}
std::string compilerName() {
#if defined(__clang__)
  return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("g++ ") + __VERSION__;
#else
  return "unknown";
#endif
}
json::Json paramValue(const BenchParam& p) {
  return std::visit([](const auto& v) { return json::Json(v); }, p.value);
}
}  // namespace

std::string benchJson(const std::vector<BenchResult>& results) {
  json::Json doc;
  doc["schema"] = "fsdvln.bench/1";
  doc["build"] = {{"native", nativeBuild()}, {"compiler", compilerName()}};
  json::Json list = json::Json::array();
  for (const BenchResult& r : results) {
    json::Json o;
    o["name"] = r.name;
    o["value"] = r.value;
    o["unit"] = r.unit;
    o["repeats"] = r.repeats;
    json::Json params = json::Json::object();
    for (const BenchParam& p : r.params) params[p.key] = paramValue(p);
    o["params"] = params;
    list.push_back(o);
  }
  doc["results"] = list;
  return doc.dump(2) + "\n";
}

std::string benchTable(const std::vector<BenchResult>& results) {
  using Align = Table::Align;
  Table table({{"name", Align::Left, 4, 0},
               {"median", Align::Right, 12, 1},
               {"unit", Align::Left, 9, 2},
               {"repeats", Align::Right, 7, 1},
               {"params", Align::Left, 0, 2}});
  for (const BenchResult& r : results) {
    std::string params;
    for (const BenchParam& p : r.params) {
      if (!params.empty()) params += " ";
      params += p.key + "=" + paramValue(p).dump();
    }
    table.addRow({r.name, format("%.4g", r.value), r.unit, std::to_string(r.repeats), params});
  }
  return table.text() + "build: " + (nativeBuild() ? "native" : "portable") + ", " +
         compilerName() + "\n";
}

}  // namespace fsd::bench
