#include "core/error.h"

#include <algorithm>
#include <iostream>
#include <mutex>

namespace fsd {
namespace {
std::mutex& sinkMutex() {
  static std::mutex m;
  return m;
}
WarningSink& currentSink() {
  static WarningSink sink;
  return sink;
}
}  // namespace

std::size_t& shownCount() {
  static std::size_t n = 0;
  return n;
}
std::size_t& droppedCount() {
  static std::size_t n = 0;
  return n;
}

void warn(const std::string& message) {
  std::lock_guard<std::mutex> lock(sinkMutex());
  if (currentSink()) {
    currentSink()(message);
  } else if (shownCount() < kMaxWarningsShown) {
    ++shownCount();
    std::cerr << "fsdvln: warning: " << printable(message) << '\n';
  } else {
    ++droppedCount();
  }
}

std::size_t warningsDropped() {
  std::lock_guard<std::mutex> lock(sinkMutex());
  return droppedCount();
}

std::string printable(const std::string& text, std::size_t max_bytes) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(std::min(text.size(), max_bytes) + 16);
  const bool cut = text.size() > max_bytes;
  const std::size_t head = cut ? max_bytes * 2 / 3 : text.size();
  const std::size_t tail_from = cut ? text.size() - (max_bytes - head) : text.size();
  auto put = [&](unsigned char ch) {
    if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (ch < 0x20 || ch == 0x7f) {
      out += "\\x";
      out += hex[ch >> 4];
      out += hex[ch & 15];
    } else {
      out += static_cast<char>(ch);
    }
  };
  for (std::size_t i = 0; i < head; ++i) put(static_cast<unsigned char>(text[i]));
  if (cut) {
    out += " [... " + std::to_string(tail_from - head) + " bytes left out ...] ";
    for (std::size_t i = tail_from; i < text.size(); ++i) put(static_cast<unsigned char>(text[i]));
  }
  return out;
}

WarningSink setWarningSink(WarningSink sink) {
  std::lock_guard<std::mutex> lock(sinkMutex());
  WarningSink old = std::move(currentSink());
  currentSink() = std::move(sink);
  return old;
}

}  // namespace fsd
