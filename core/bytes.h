// Values as exact bytes, for results that travel between the ranks of one job (core/cluster.h:
// an episode generated on one rank and flown on another, a flight's measurements gathered at rank
// 0): numbers bit for bit (a double's 8 bytes, never its text), strings length-prefixed. The
// same binary on both ends reads what it wrote, so there is no version and no byte-order rule:
// never a file format.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace fsd {

class ByteWriter {
 public:
  // Any number, a bool or an enum, as its bytes.
  template <class T>
  ByteWriter& put(T value) {
    static_assert(std::is_arithmetic_v<T> || std::is_enum_v<T>, "put: a number, bool or enum");
    out_.append(reinterpret_cast<const char*>(&value), sizeof value);
    return *this;
  }
  ByteWriter& put(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_ += s;
    return *this;
  }
  ByteWriter& put(const char* s) { return put(std::string(s)); }

  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

// Reads what a ByteWriter wrote, in the same order; reading past the end is a bug (the two ends
// disagree), a std::logic_error.
class ByteReader {
 public:
  explicit ByteReader(const std::string& in) : in_(in) {}

  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T> || std::is_enum_v<T>, "get: a number, bool or enum");
    T value;
    need(sizeof value);
    std::memcpy(&value, in_.data() + at_, sizeof value);
    at_ += sizeof value;
    return value;
  }
  std::string getString() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s = in_.substr(at_, n);
    at_ += n;
    return s;
  }
  bool done() const { return at_ == in_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > in_.size() - at_) throw std::logic_error("ByteReader: read past the end");
  }
  const std::string& in_;
  std::size_t at_ = 0;
};

}  // namespace fsd
