// input_file.cpp — see input_file.h.
#include "input_file.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <stdexcept>

namespace capscatter_cli {

std::string file_label(const std::string& role, const std::string& path) { return role + " '" + path + "'"; }

std::string read_input_file(const std::string& path, const std::string& role) {
  const std::string label = file_label(role, path);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot open " + label);
  std::string bytes;
  try {
    char chunk[1 << 16];
    size_t got;
    while ((got = std::fread(chunk, 1, sizeof chunk, f)) > 0) bytes.append(chunk, got);
  } catch (const std::bad_alloc&) {
    std::fclose(f);
    throw std::runtime_error(label + ": out of memory while reading it");
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw std::runtime_error("cannot read " + label + " (a directory, or an I/O error)");
  return bytes;
}

size_t reservable(int64_t declared, size_t bytes, size_t min_record) {
  if (declared <= 0) return 0;
  const size_t fit = bytes / (min_record ? min_record : 1);
  return static_cast<uint64_t>(declared) < fit ? static_cast<size_t>(declared) : fit;
}

bool TextScanner::next_line() {
  while (p_ < end_) {
    const char* b = p_;
    while (p_ < end_ && *p_ != '\n') ++p_;
    const char* e = p_;
    if (p_ < end_) ++p_;  // past '\n'
    ++line_;
    for (const char* c = b; c < e; ++c)
      if (*c == '#') {
        e = c;
        break;
      }
    const char* q = b;
    while (q < e && (*q == ' ' || *q == '\t' || *q == '\r' || *q == '\f' || *q == '\v')) ++q;
    if (q == e) continue;
    line_begin_ = q;
    line_end_ = e;
    return true;
  }
  line_begin_ = line_end_ = nullptr;
  return false;
}

bool TextScanner::next_token(std::string& token) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
  while (line_begin_ < line_end_ && blank(*line_begin_)) ++line_begin_;
  if (line_begin_ >= line_end_) return false;
  const char* b = line_begin_;
  while (line_begin_ < line_end_ && !blank(*line_begin_)) ++line_begin_;
  token.assign(b, line_begin_);
  return true;
}

bool parse_real(const std::string& token, double& value) {
  if (token.empty()) return false;
  char* end = nullptr;
  value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size();
}

bool parse_index(const std::string& token, int64_t& value) {
  if (token.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(token.c_str(), &end, 10);
  if (end != token.c_str() + token.size() || errno == ERANGE) return false;
  value = v;
  return true;
}

}  // namespace capscatter_cli
