// A thread of its own for one Env: every call that may touch the Env's GL context runs here,
// so that the context stays on the thread that made it (OSMesa's rule, DESIGN.md) whichever
// Python thread steps the Env, and while it runs the caller has released the GIL.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace fsd::python {

class Worker {
 public:
  Worker() : thread_([this] { loop(); }) {}
  ~Worker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Runs `task` on the worker and waits for it; its exception is rethrown here.
  void run(const std::function<void()>& task) {
    std::unique_lock<std::mutex> lock(mutex_);
    task_ = &task;
    error_ = nullptr;
    wake_.notify_all();
    done_.wait(lock, [this] { return task_ == nullptr; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      wake_.wait(lock, [this] { return quit_ || task_ != nullptr; });
      if (task_ == nullptr) return;  // quit with nothing to do
      try {
        (*task_)();
      } catch (...) {
        error_ = std::current_exception();
      }
      task_ = nullptr;
      done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void()>* task_ = nullptr;
  std::exception_ptr error_;
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace fsd::python
