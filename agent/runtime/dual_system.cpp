#include "agent/runtime/dual_system.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <limits>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>

#include "agent/fast/fast_system.h"
#include "agent/fast/state.h"
#include "agent/model/fsd_model.h"
#include "agent/slow/slow_system.h"
#include "agent/slow/vlsf_buffer.h"
#include "core/error.h"
#include "core/random.h"
#include "core/text.h"

namespace fsd::agent {

const char* toString(DualMode mode) {
  switch (mode) {
    case DualMode::Lockstep: return "lockstep";
    case DualMode::Virtual: return "virtual";
    case DualMode::Async: return "async";
  }
  return "lockstep";
}

std::optional<DualMode> parseDualMode(const std::string& word) {
  for (DualMode m : {DualMode::Lockstep, DualMode::Virtual, DualMode::Async})
    if (word == toString(m)) return m;
  return std::nullopt;
}

void checkDualSystemConfig(const DualSystemConfig& c) {
  const auto range = [](const char* field, double v, double lo, double hi, bool openLow) {
    if (!std::isfinite(v) || v > hi || (openLow ? v <= lo : v < lo))
      throw Error(std::string("dual-system runtime: ") + field + ": expected a number " +
                  (openLow ? "above " : "from ") + fixed(lo, 0) + " to " + fixed(hi, 0) + ", got " +
                  format("%g", v));
  };
  range("time_scale", c.time_scale, 0, 100, true);
  range("slow_ms", c.slow_ms, 0, 100000, false);
  range("fast_pass_ms", c.fast_pass_ms, 0, 100000, false);
  range("slow_delay_ms", c.slow_delay_ms, 0, 100000, false);
  if (c.sample_steps < 0 || c.sample_steps > 1000)
    throw Error("dual-system runtime: sample_steps: expected an integer from 0 to 1000, got " +
                std::to_string(c.sample_steps));
}

namespace {

using Clock = std::chrono::steady_clock;

double msBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// What the slow system needs of an episode and does to a frame, in every mode.
class SlowRole {
 public:
  SlowRole(const model::FsdModel& model, const std::string& instruction, bool blank)
      : model_(model), text_(model.net.slow.encodeText(model.tokenize(instruction))) {
    const int s = model.config().slow.image_size;
    if (blank) grey_ = cv::Mat(s, s, CV_8UC3, cv::Scalar::all(kBlankFrameLevel));
  }
  bool blank() const { return !grey_.empty(); }
  // One encode of a grey frame: the warm-up of AsyncRun.
  void warmUp() const {
    const int s = model_.config().slow.image_size;
    (void)encode(grey_.empty() ? cv::Mat(s, s, CV_8UC3, cv::Scalar::all(kBlankFrameLevel)) : grey_);
  }
  // The frame is the model's camera's (image_size square); ignored with blank frames.
  nn::Mat<float> encode(const cv::Mat& frame) const {
    const cv::Mat& m = grey_.empty() ? frame : grey_;
    return model_.net.slow.encodeFrame(text_, {m.data, m.cols, m.rows, long(m.step)});
  }

 private:
  const model::FsdModel& model_;
  slow::TextCache<float> text_;
  cv::Mat grey_;
};

// The frames of one waypoint: the model's (for the slow system) and the run dump's.
class Frames {
 public:
  Frames(Environment& env, const model::FsdModel& model, const RunNeeds& needs, bool blank)
      : env_(env), needs_(needs), blank_(blank) {
    model_.width = model_.height = model.config().slow.image_size;
    shared_ = sameFrames(model_, env.config().camera);
    if (!shared_) modelCamera_.emplace(model_);
  }
  // Renders what this waypoint needs; the model's frame first (it is what the slow system
  // waits for). Returns the model's frame (empty with blank frames).
  const cv::Mat& render() {
    run_ = nullptr;
    if (!blank_) {
      if (shared_) {
        run_ = &env_.frame();
        return *run_;
      }
      env_.frame(*modelCamera_, env_.sim().pose(), mine_);
    }
    return mine_;
  }
  // The run dump's frame and depth, after render().
  StepView view(const sim::StepRecord& record) {
    if (needs_.frames && !run_) run_ = &env_.frame();
    if (needs_.depth) depth_ = env_.depth();
    return StepView{record, needs_.frames ? run_ : nullptr, needs_.depth ? &depth_ : nullptr};
  }

 private:
  Environment& env_;
  RunNeeds needs_;
  bool blank_;
  worlds::CameraConfig model_;
  bool shared_ = false;
  std::optional<worlds::Camera> modelCamera_;
  cv::Mat mine_;
  const cv::Mat* run_ = nullptr;
  sim::DepthImage depth_;
};

struct ChunkAction {
  sim::Action action;
  std::uint64_t version = 0;   // the VL_sf version behind it
  std::int64_t vlsf_step = 0;  // the step of that VL_sf's frame
  double commit = 0;           // when it was committed (simulated s, or wall ms in async)
  double slow_ms = 0, fast_ms = 0;
  bool first = false;  // the chunk's first action: where a decision was made
};

// ------------------------------------------------------------------ lockstep and virtual

RunResult runSequential(Environment& env, const model::FsdModel& model,
                        const sim::ResolvedEpisode& episode, const DualSystemConfig& cfg,
                        const RunNeeds& needs,
                        const std::function<void(const StepView&)>& on_step) {
  const bool lockstep = cfg.mode == DualMode::Lockstep;
  const double S = lockstep ? 0 : cfg.slow_ms / 1000, F = lockstep ? 0 : cfg.fast_pass_ms / 1000;
  sim::Simulator& simulator = env.sim();
  SlowRole slowRole(model, episode.episode.instruction, cfg.blank_frames);
  Frames frames(env, model, needs, cfg.blank_frames);
  fast::FastInference fast = model.fastInference(cfg.sample_steps);
  const int K = int(fast.steps().size());
  fast::ProgressTracker tracker;
  tracker.reset(fast::uavPose(episode.episode.start.position, episode.episode.start.yaw_deg));

  // The slow system on the simulated clock: one frame at a time, the newest waiting frame next.
  struct Publication {
    double time;
    std::int64_t step;
    std::uint64_t version;
    nn::Mat<float> tokens;
  };
  std::deque<Publication> published;
  std::uint64_t versions = 0;
  double slowFree = 0;
  struct Pending {
    int step;
    cv::Mat frame;
  };
  std::optional<Pending> pending;
  double slowMs = 0;  // measured encode time since the last decision
  const auto encode = [&](int step, double start, const cv::Mat& frame) {
    const auto t0 = Clock::now();
    nn::Mat<float> tokens = slowRole.encode(frame);
    slowMs += msBetween(t0, Clock::now());
    slowFree = start + S;
    published.push_back({slowFree, step, ++versions, std::move(tokens)});
    // A reader only ever wants the newest publication at or before a time it has not passed.
    while (published.size() > 4) published.pop_front();
  };
  const auto advanceSlow = [&](double until) {
    if (pending && slowFree <= until) {
      encode(pending->step, slowFree, pending->frame);
      pending.reset();
    }
  };
  const auto frameArrives = [&](int step, double at, const cv::Mat& frame) {
    advanceSlow(at);
    if (slowFree <= at)
      encode(step, at, frame);
    else
      pending = Pending{step, frame.clone()};
  };
  const auto newestAt = [&](double t) -> const Publication* {
    advanceSlow(t);
    const Publication* best = nullptr;
    for (const Publication& p : published)
      if (p.time <= t) best = &p;
    return best;
  };

  RunResult result;
  result.decisions_in_records = !lockstep;
  result.steps.push_back(
      simulator.reset(episode.episode.start, episode.goal(), episode.episode.max_steps));
  std::deque<ChunkAction> chunk;
  double fastFree = 0;
  std::uint64_t used = 0;
  for (int t = 0;; ++t) {
    const sim::StepRecord& record = result.steps.back();
    const double arrival = record.sim_time_s;
    frameArrives(t, arrival, frames.render());
    if (on_step) on_step(frames.view(record));
    if (record.done) break;
    if (cfg.cancel && cfg.cancel->load()) throw Error("interrupted");
    if (chunk.empty()) {
      // Just in time: the latest start that finishes the passes (all of them, or all but the
      // last with `fresh`) as the UAV arrives, and never before the fast system is free.
      double tau = std::max(fastFree, arrival - (cfg.fresh ? K - 1 : K) * F);
      if (!newestAt(tau)) {
        advanceSlow(std::numeric_limits<double>::infinity());
        tau = std::max(tau, published.front().time);
      }
      const auto f0 = Clock::now();
      fast.begin(tracker.features(), tracker.actions(), mixSeed(cfg.seed, std::uint64_t(t)));
      std::int64_t usedStep = 0;
      for (int k = 0; k < K; ++k) {
        if (cfg.fresh && k == K - 1) {
          advanceSlow(std::numeric_limits<double>::infinity());
          for (const Publication& p : published)
            if (p.step >= t) {
              tau = std::max(tau, p.time);
              break;
            }
        }
        const Publication* p = newestAt(tau);
        if (p->version != used || !fast.hasContext()) {
          fast.setContext(p->tokens, p->version);
          used = p->version;
        }
        usedStep = p->step;
        fast.pass();
        tau += F;
      }
      const fast::FastInference::Chunk c = fast.finish();
      const double fastMs = msBetween(f0, Clock::now());
      fastFree = tau;
      for (std::size_t h = 0; h < c.actions.size(); ++h) {
        ChunkAction a{c.actions[h], used, usedStep, tau, 0, 0, h == 0};
        if (h == 0) {
          a.slow_ms = slowMs;
          a.fast_ms = fastMs;
        }
        chunk.push_back(a);
      }
    } else {
      chunk.front().slow_ms = slowMs;
    }
    ChunkAction a = chunk.front();
    chunk.pop_front();
    slowMs = 0;
    // Sums of declared times round: a commit within a nanosecond of the arrival is on time.
    const double hover = a.commit - arrival > 1e-9 ? a.commit - arrival : 0.0;
    simulator.addHoverTime(hover);
    sim::StepRecord next = simulator.step(a.action);
    next.vlsf_version = static_cast<long long>(a.version);
    next.vlsf_age_steps = t - a.vlsf_step;
    next.hover_s = hover;
    // lockstep: the measured time of "slow update, then fast system" (timing.jsonl); virtual:
    // the declared schedule's wait.
    const double measured = a.slow_ms + a.fast_ms;
    next.decision_ms = lockstep ? measured : hover * 1000;
    result.timing.push_back({next.step, measured, a.slow_ms,
                             a.first ? std::optional<double>(a.fast_ms) : std::nullopt});
    tracker.update(a.action, fast::uavPose(next.position, next.yaw_deg));
    result.steps.push_back(std::move(next));
  }
  result.reason = simulator.last().reason;
  return result;
}

// ------------------------------------------------------------------------------- async

// The spin windows of AsyncRun::await: the first frame may take a GL context's creation (about
// 50 ms); a later one is due within the render of one frame after the UAV's arrival.
constexpr Clock::duration kFirstSpin = std::chrono::milliseconds(200);
constexpr Clock::duration kSpinLead = std::chrono::microseconds(300);
constexpr Clock::duration kSpinTail = std::chrono::milliseconds(3);

class AsyncRun {
 public:
  AsyncRun(Environment& env, const model::FsdModel& model, const sim::ResolvedEpisode& episode,
           const DualSystemConfig& cfg)
      : env_(env),
        model_(model),
        episode_(episode),
        cfg_(cfg),
        slowRole_(model, episode.episode.instruction, cfg.blank_frames),
        buffer_(model.config().slow.dim, model.config().slow.queries),
        fast_(model.fastInference(cfg.sample_steps)) {}

  RunResult run(const RunNeeds& needs, const std::function<void(const StepView&)>& on_step) {
    Frames frames(env_, model_, needs, cfg_.blank_frames);
    sim::Simulator& simulator = env_.sim();
    RunResult result;
    result.decisions_in_records = true;
    result.steps.push_back(
        simulator.reset(episode_.episode.start, episode_.goal(), episode_.episode.max_steps));
    Joiner joiner{*this, {}, {}};
    joiner.slow = std::thread([this] { guarded([this] { slowLoop(); }); });
    joiner.fast = std::thread([this] { guarded([this] { fastLoop(); }); });
    {
      // The episode's clock starts once both systems are warm (see warmUp).
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || warm_ == 2; });
      start_ = Clock::now();
      started_ = true;
    }
    notifyAll();

    for (int t = 0;; ++t) {
      const sim::StepRecord& record = result.steps.back();
      event(envEvents_, "arrive", t, 0);
      const cv::Mat& frame = frames.render();
      const Clock::time_point frameAt = Clock::now();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        mailbox_ = Mail{t, record.sim_time_s, slowRole_.blank() ? cv::Mat() : frame.clone()};
        event(envEvents_, "frame", t, 0);
      }
      notifyAll();
      if (on_step) on_step(frames.view(record));
      if (record.done) break;
      // The decision for this waypoint.
      ChunkAction a;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        // A watchdog rather than a hang: no decision takes half a minute at any size this
        // runtime is for.
        const auto waitStart = Clock::now();
        while (!stop_ && commits_.empty()) {
          if (cfg_.cancel && cfg_.cancel->load()) break;
          cv_.wait_for(lock, std::chrono::milliseconds(20));
          if (commits_.empty() && Clock::now() - waitStart > std::chrono::seconds(30))
            throw Error("dual-system runtime: waypoint " + std::to_string(t) +
                        ": no action after 30 s (fast system at waypoint " +
                        std::to_string(fastAt_) + ", " + fastPhase_ + "; newest VL_sf of step " +
                        std::to_string(publishedStep_) + ")");
        }
        if (stop_ || (cfg_.cancel && cfg_.cancel->load())) break;
        a = commits_.front();
        commits_.pop_front();
      }
      const Clock::time_point committedAt = start_ + toDuration(a.commit);
      const double decisionMs = std::max(0.0, msBetween(frameAt, committedAt));
      const double hover = decisionMs / 1000;
      simulator.addHoverTime(hover);
      const double before = simulator.simTime();
      sim::StepRecord next = simulator.step(a.action);
      const double flight = next.sim_time_s - before;
      next.vlsf_version = static_cast<long long>(a.version);
      next.vlsf_age_steps = t - a.vlsf_step;
      next.hover_s = hover;
      next.decision_ms = decisionMs;
      result.timing.push_back({next.step, decisionMs,
                               a.first ? std::optional<double>(a.slow_ms) : std::nullopt,
                               a.first ? std::optional<double>(a.fast_ms) : std::nullopt});
      const Clock::time_point depart = std::max(frameAt, committedAt);
      const Clock::time_point arrival =
          depart + std::chrono::duration_cast<Clock::duration>(
                       std::chrono::duration<double>(flight * cfg_.time_scale));
      const bool done = next.done;
      result.steps.push_back(std::move(next));
      {
        std::lock_guard<std::mutex> lock(mutex_);
        arrivals_.push_back(arrival);
        event(envEvents_, "depart", t, a.version);
        if (done) stop_ = true;
      }
      notifyAll();
      if (!done) {
        std::unique_lock<std::mutex> lock(mutex_);
        // Never longer than the flight itself (plus a second), whatever the clock does.
        const Clock::time_point latest =
            Clock::now() + toDuration(flight * cfg_.time_scale * 1000 + 1000);
        while (!stop_ && Clock::now() < arrival && Clock::now() < latest) {
          if (cfg_.cancel && cfg_.cancel->load()) break;
          cv_.wait_until(lock, std::min(arrival, Clock::now() + std::chrono::milliseconds(20)));
        }
      }
    }
    joiner.join();
    if (error_) std::rethrow_exception(error_);
    if (cfg_.cancel && cfg_.cancel->load()) throw Error("interrupted");
    result.reason = simulator.last().reason;
    if (cfg_.events) {
      for (auto* list : {&envEvents_, &slowEvents_, &fastEvents_})
        result.events.insert(result.events.end(), list->begin(), list->end());
      std::stable_sort(result.events.begin(), result.events.end(),
                       [](const RunEvent& x, const RunEvent& y) { return x.t_ms < y.t_ms; });
    }
    return result;
  }

 private:
  struct Mail {
    int step = -1;
    double sim_time = 0;
    cv::Mat frame;
  };

  // Joins both threads on every way out of run(), an exception included.
  struct Joiner {
    AsyncRun& run;
    std::thread slow, fast;
    void join() {
      {
        std::lock_guard<std::mutex> lock(run.mutex_);
        run.stop_ = true;
      }
      run.notifyAll();
      if (slow.joinable()) slow.join();
      if (fast.joinable()) fast.join();
    }
    ~Joiner() { join(); }
  };

  static Clock::duration toDuration(double ms) {
    return std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double, std::milli>(ms));
  }
  double nowMs() const { return msBetween(start_, Clock::now()); }
  void event(std::vector<RunEvent>& list, const char* what, int step, std::uint64_t version) {
    if (cfg_.events)
      list.push_back({nowMs(),
                      &list == &envEvents_    ? "env"
                      : &list == &slowEvents_ ? "slow"
                                              : "fast",
                      what, step, version});
  }

  template <typename Fn>
  void guarded(Fn fn) {
    try {
      fn();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
      stop_ = true;
      notifyAll();
    }
  }

  // A new thread's first encode or sample pays for its memory (a fresh malloc arena,
  // first-touched buffers): about 0.7 ms here, several times a warm call. A running UAV's
  // computer is warm, so each role runs once on a dummy input before the episode's clock starts
  // (the episode runner's thread, reused from episode to episode, is warm in the same way).
  // False on stop.
  bool warmUp(const std::function<void()>& work) {
    work();
    std::unique_lock<std::mutex> lock(mutex_);
    ++warm_;
    lock.unlock();
    notifyAll();
    lock.lock();
    return waitFor(lock, [this] { return started_; });
  }

  void slowLoop() {
    if (!warmUp([&] { slowRole_.warmUp(); })) return;
    for (;;) {
      Mail mail;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        while (!stop_ && mailbox_.step < 0) {
          // The window moves when the UAV departs (its arrival becomes known).
          const std::size_t known = arrivals_.size();
          const auto [from, until] = frameWindow(nextFrame_);
          await(
              lock, [&] { return mailbox_.step >= 0 || arrivals_.size() != known; }, from, until);
        }
        if (stop_) return;
        mail = std::move(mailbox_);
        mailbox_ = Mail{};
        nextFrame_ = mail.step + 1;
      }
      event(slowEvents_, "encode", mail.step, 0);
      const auto t0 = Clock::now();
      if (cfg_.slow_delay_ms > 0)
        std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(cfg_.slow_delay_ms));
      const nn::Mat<float> tokens = slowRole_.encode(mail.frame);
      const double ms = msBetween(t0, Clock::now());
      const std::uint64_t v = buffer_.publish(tokens, mail.step, mail.sim_time);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        publishedStep_ = mail.step;
        lastSlowMs_ = ms;
        event(slowEvents_, "publish", mail.step, v);
      }
      notifyAll();
    }
  }

  // Waits until `ready` or stop; false on stop.
  template <typename Pred>
  bool waitFor(std::unique_lock<std::mutex>& lock, Pred ready) {
    cv_.wait(lock, [&] { return stop_ || ready(); });
    return !stop_;
  }

  // Every change another thread may wait for: the signal count for the spinners, then the
  // condition variable for the sleepers (the mutex released).
  void notifyAll() {
    signal_.fetch_add(1, std::memory_order_release);
    cv_.notify_all();
  }

  // Waits until `ready` or stop like waitFor, but between spinFrom and spinUntil it spins
  // (yielding the core) instead of sleeping: a hand-off expected within a millisecond (the
  // frame of a waypoint the UAV is reaching, the first VL_sf) then costs no wake-up of a
  // sleeping thread, which on a loaded machine is worth more than the encode itself.
  template <typename Pred>
  bool await(std::unique_lock<std::mutex>& lock, Pred ready, Clock::time_point spinFrom,
             Clock::time_point spinUntil) {
    while (!stop_ && !ready()) {
      const Clock::time_point now = Clock::now();
      if (spinFrom == Clock::time_point::max()) {
        cv_.wait(lock);  // no window: wait_until(max) would overflow the clock
      } else if (now < spinFrom) {
        cv_.wait_until(lock, spinFrom);
      } else if (now < spinUntil) {
        const std::uint64_t seen = signal_.load(std::memory_order_acquire);
        lock.unlock();
        while (signal_.load(std::memory_order_acquire) == seen && Clock::now() < spinUntil)
          std::this_thread::yield();
        lock.lock();
      } else {
        cv_.wait(lock);
      }
    }
    return !stop_;
  }

  // When the frame of waypoint `step` is due (under the lock): at the start, or around the
  // UAV's arrival there once it is known; never (block) while the UAV waits for a decision.
  std::pair<Clock::time_point, Clock::time_point> frameWindow(int step) const {
    if (step == 0) return {start_, start_ + kFirstSpin};
    if (int(arrivals_.size()) < step) return {Clock::time_point::max(), Clock::time_point::max()};
    const Clock::time_point a = arrivals_[std::size_t(step - 1)];
    return {a - kSpinLead, a + kSpinTail};
  }

  void fastLoop() {
    const sim::SimulatorConfig& simConfig = env_.sim().config();
    fast::ProgressTracker tracker;
    worlds::Vec3 position = episode_.episode.start.position;
    double yaw = episode_.episode.start.yaw_deg;
    tracker.reset(fast::uavPose(position, yaw));
    const int K = int(fast_.steps().size());
    slow::VlsfSnapshot snap;
    std::uint64_t used = 0;
    std::int64_t usedStep = 0;
    double passMs = 1.0;  // the estimate of one pass (a setContext included), updated as measured
    std::deque<double> recent;
    const auto& sc = model_.config().slow;
    if (!warmUp([&] {
          fast_.setContext(nn::Mat<float>::Zero(sc.dim, sc.queries), 0);
          (void)fast_.sample(tracker.features(), tracker.actions(), 0);
        }))
      return;
    for (int t = 0;;) {
      // Just in time: start when the remaining flight only just covers the passes.
      {
        std::unique_lock<std::mutex> lock(mutex_);
        fastAt_ = t;
        fastPhase_ = "waiting for its start";
        // Step 0 waits for the first VL_sf: a hand-off worth spinning for.
        const Clock::time_point spinUntil = t == 0 ? start_ + kFirstSpin : Clock::time_point();
        if (!await(
                lock, [&] { return buffer_.version() > 0 && int(arrivals_.size()) >= t; },
                Clock::time_point(), spinUntil))
          return;
        if (t > 0) {
          const int passes = cfg_.fresh ? K - 1 : K;
          const Clock::time_point startAt =
              arrivals_[std::size_t(t - 1)] - toDuration(1.5 * passMs * passes + 1.0);
          cv_.wait_until(lock, startAt, [&] { return stop_; });
          if (stop_) return;
        }
      }
      event(fastEvents_, "decide", t, 0);
      const auto d0 = Clock::now();
      double slowMs = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        slowMs = lastSlowMs_;
        fastPhase_ = "in its passes";
      }
      fast_.begin(tracker.features(), tracker.actions(), mixSeed(cfg_.seed, std::uint64_t(t)));
      double fastMs = msBetween(d0, Clock::now());  // compute only: waits are not in it
      for (int k = 0; k < K; ++k) {
        auto p0 = Clock::now();
        if (cfg_.fresh && k == K - 1) {
          std::unique_lock<std::mutex> lock(mutex_);
          event(fastEvents_, "wait", t, 0);
          fastPhase_ = "waiting for the waypoint's VL_sf";
          const auto [from, until] = frameWindow(t);
          if (!await(
                  lock, [&] { return publishedStep_ >= t; }, from, until))
            return;
          p0 = Clock::now();
        }
        if (buffer_.readIfNewer(used, snap)) {
          fast_.setContext(snap.tokens, snap.version);
          if (k > 0) event(fastEvents_, "absorb", t, snap.version);
          used = snap.version;
          usedStep = snap.step;
        }
        fast_.pass();
        const double ms = msBetween(p0, Clock::now());
        fastMs += ms;
        recent.push_back(ms);
        if (recent.size() > 16) recent.pop_front();
        passMs = *std::max_element(recent.begin(), recent.end());
      }
      const auto f0 = Clock::now();
      const fast::FastInference::Chunk c = fast_.finish();
      fastMs += msBetween(f0, Clock::now());
      bool stopped = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const double at = nowMs();
        for (std::size_t h = 0; h < c.actions.size(); ++h) {
          ChunkAction a{c.actions[h], used, usedStep, at, slowMs, fastMs, h == 0};
          commits_.push_back(a);
          if (c.actions[h] == sim::Action::Stop) {
            stopped = true;
            break;
          }
        }
        event(fastEvents_, "commit", t, used);
        fastPhase_ = "committed";
      }
      notifyAll();
      if (stopped) return;  // nothing to decide after a stop
      // Where the chunk takes the UAV when nothing is in its way (a collision ends the episode).
      for (sim::Action a : c.actions) {
        const sim::PlannedMove m = sim::planMove(simConfig, position, yaw, a);
        position = m.position;
        yaw = m.yaw_deg;
        tracker.update(a, fast::uavPose(position, yaw));
      }
      t += int(c.actions.size());
    }
  }

  Environment& env_;
  const model::FsdModel& model_;
  const sim::ResolvedEpisode& episode_;
  DualSystemConfig cfg_;
  SlowRole slowRole_;
  slow::VlsfBuffer buffer_;
  fast::FastInference fast_;  // the fast thread's alone
  Clock::time_point start_;

  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  Mail mailbox_;                             // latest wins
  std::deque<ChunkAction> commits_;          // committed, not yet executed
  std::vector<Clock::time_point> arrivals_;  // [t]: the arrival at waypoint t + 1
  std::int64_t publishedStep_ = -1;
  int nextFrame_ = 0;  // the slow thread's: the step of the frame it expects next
  int warm_ = 0;       // roles warmed up
  bool started_ = false;
  std::atomic<std::uint64_t> signal_{0};  // the step of the newest VL_sf's frame
  double lastSlowMs_ = 0;
  int fastAt_ = 0;  // for the watchdog's message
  const char* fastPhase_ = "starting";
  std::exception_ptr error_;
  std::vector<RunEvent> envEvents_, slowEvents_, fastEvents_;  // each its thread's
};

}  // namespace

std::vector<double> measuredDecisionMs(const RunResult& run, DualMode mode) {
  std::vector<double> out;
  for (const StepTiming& t : run.timing) {
    const sim::StepRecord& r = run.steps[std::size_t(t.step)];
    out.push_back(mode == DualMode::Async ? r.decision_ms.value_or(0) : t.decision_ms.value_or(0));
  }
  return out;
}

RunResult runDualSystem(Environment& env, std::shared_ptr<const model::FsdModel> model,
                        const sim::ResolvedEpisode& episode, const DualSystemConfig& config,
                        const RunNeeds& needs,
                        const std::function<void(const StepView&)>& on_step) {
  if (!model) throw Error("dual-system runtime: no model");
  checkDualSystemConfig(config);
  if (config.mode == DualMode::Async) {
    AsyncRun run(env, *model, episode, config);
    return run.run(needs, on_step);
  }
  return runSequential(env, *model, episode, config, needs, on_step);
}

}  // namespace fsd::agent
