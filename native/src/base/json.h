// json.h — a flat JSON object written field by field, in the order of the calls.
//
// Output: {"key": value, ...} with ", " and ": " as separators; integers in decimal, numbers
// with 10 significant digits (%.10g: statistics for people and tests, not data to round-trip),
// non-finite numbers as null. Keys are written as given (no escaping: callers pass identifiers).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace capscatter {

// A number as JsonObject writes it: %.10g, or null when not finite.
std::string json_number(double x);

class JsonObject {
 public:
  JsonObject& integer(const char* key, int64_t value);
  JsonObject& number(const char* key, double value);
  JsonObject& boolean(const char* key, bool value);
  JsonObject& integers(const char* key, const int32_t* values, size_t count);
  JsonObject& object(const char* key, const JsonObject& value);
  std::string str() const { return "{" + body_ + "}"; }

 private:
  void key(const char* name);
  std::string body_;
};

}  // namespace capscatter
