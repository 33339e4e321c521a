// Reading JSON files with the project's error conventions, shared by every *_json.cpp.
//
// Include this only from .cpp files: it pulls in nlohmann/json. Every message is the one line
// of DESIGN.md, "SOURCE: /json/pointer: expected ..., got ...", where SOURCE is "FILE" or, for
// JSON lines, "FILE:LINE"; parse errors give "FILE:LINE:COL: ..." instead.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/extras.h"

namespace fsd::json {

// Insertion-ordered, so that written files list fields in a fixed, readable order and unknown
// fields come back where they were.
using Json = nlohmann::ordered_json;

// Deeper nesting than any of our formats uses (a world file needs 4 levels) is refused: a value
// nested 100,000 levels deep would overflow the stack when it is copied or written back.
inline constexpr std::size_t kMaxJsonDepth = 64;

// Parses text; a syntax error becomes "LABEL:LINE:COL: expected valid JSON, got ...". A key
// that appears twice in one object, or nesting deeper than kMaxJsonDepth, is refused with its
// pointer ("LABEL: /buildings/2: expected each key once, got a second \"height\"").
Json parse(const std::string& text, const std::string& label);
// `-3`, `"abc"`, `an object`, `an array of 2 items`, `null`, `true`: what a message says was found.
std::string describe(const Json& value);
// Appends an escaped reference token to a JSON pointer.
std::string childPointer(const std::string& pointer, const std::string& key);
std::string childPointer(const std::string& pointer, std::size_t index);

// Reads the fields of one JSON object, remembering which it consumed so that `finish` can warn
// about, and keep, the rest.
class ObjectReader {
 public:
  // Fails unless `value` is an object.
  ObjectReader(std::string source, const Json& value, std::string pointer);

  const std::string& source() const { return source_; }
  const std::string& pointer() const { return pointer_; }
  std::string pointerOf(const std::string& key) const { return childPointer(pointer_, key); }
  bool has(const std::string& key) const;

  // The field, marked as consumed; nullptr when absent.
  const Json* get(const std::string& key);
  // The field, marked as consumed; fails naming `expected` when absent.
  const Json& require(const std::string& key, const std::string& expected);

  double number(const std::string& key);                                    // required, finite
  std::optional<double> optionalNumber(const std::string& key);             // finite when present
  double positive(const std::string& key);                                  // required, > 0
  long long integer(const std::string& key, long long min, long long max);  // required
  std::optional<long long> optionalInteger(const std::string& key, long long min, long long max);
  std::string string(const std::string& key);  // required, non-empty
  std::optional<std::string> optionalString(const std::string& key);
  std::vector<double> numbers(const std::string& key, std::size_t count);  // required array
  std::optional<std::vector<double>> optionalNumbers(const std::string& key, std::size_t count);
  std::vector<std::string> strings(const std::string& key);  // optional, default empty

  // A word of a fixed table: parse returns false for an unknown word; `words` lists the table.
  template <typename E>
  std::optional<E> optionalWord(const std::string& key,
                                const std::function<std::optional<E>(const std::string&)>& parse,
                                const std::string& words) {
    const auto w = optionalString(key);
    if (!w) return std::nullopt;
    const auto e = parse(*w);
    if (!e) failAt(key, "one of " + words);
    return e;
  }

  // Throws "SOURCE: POINTER/KEY: expected EXPECTED, got <the value found>".
  [[noreturn]] void failAt(const std::string& key, const std::string& expected) const;
  // Throws the same for the object itself.
  [[noreturn]] void fail(const std::string& expected, const std::string& got) const;

  // Warns once for each field not consumed ("unknown field, kept") and returns them.
  Extras finish() const;

 private:
  std::string source_;
  const Json& value_;
  std::string pointer_;
  std::set<std::string> consumed_;
};

// Throws "SOURCE: POINTER: expected EXPECTED, got DESCRIBE(value)".
[[noreturn]] void failValue(const std::string& source, const std::string& pointer,
                            const std::string& expected, const Json& value);
// Finite number check for a value that may be an array element.
double finiteNumber(const std::string& source, const std::string& pointer, const Json& value,
                    const std::string& expected = "a number");

// A file's text: one top-level field per line, arrays of objects one element per line, every
// value compact; ends in a newline. Long lists (buildings, episodes' paths) stay readable and
// diffable without one number per line.
std::string dumpReadable(const Json& doc);

// Writes kept unknown fields back into an object, after the known ones.
void putExtras(Json& out, const Extras& extras);

}  // namespace fsd::json
