// json.cpp — see json.h.
#include "base/json.h"

#include <cmath>
#include <cstdio>

namespace capscatter {

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

void JsonObject::key(const char* name) {
  if (!body_.empty()) body_ += ", ";
  body_ += '"';
  body_ += name;
  body_ += "\": ";
}

JsonObject& JsonObject::integer(const char* name, int64_t value) {
  key(name);
  body_ += std::to_string(value);
  return *this;
}

JsonObject& JsonObject::number(const char* name, double value) {
  key(name);
  body_ += json_number(value);
  return *this;
}

JsonObject& JsonObject::boolean(const char* name, bool value) {
  key(name);
  body_ += value ? "true" : "false";
  return *this;
}

JsonObject& JsonObject::integers(const char* name, const int32_t* values, size_t count) {
  key(name);
  body_ += '[';
  for (size_t k = 0; k < count; ++k) {
    if (k) body_ += ", ";
    body_ += std::to_string(values[k]);
  }
  body_ += ']';
  return *this;
}

JsonObject& JsonObject::object(const char* name, const JsonObject& value) {
  key(name);
  body_ += value.str();
  return *this;
}

}  // namespace capscatter
