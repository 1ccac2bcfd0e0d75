// input_file.h — reading an input file whole, and scanning its text without trusting it.
//
// Every reader of the CLI (meshes, sites, warm-start and sample files) takes its bytes from
// read_input_file: one allocation of the file's size, so what a reader allocates afterwards is
// bounded by what the file holds (declared counts only reserve what the remaining bytes can
// hold). Failures name the file by its role ("mesh 'a.off'").
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace capscatter_cli {

// "<role> '<path>'", the prefix of every message about that file.
std::string file_label(const std::string& role, const std::string& path);

// The file's bytes. Throws std::runtime_error "cannot open <label>" / "<label>: out of memory".
std::string read_input_file(const std::string& path, const std::string& role);

// At most `declared`, and at most what `bytes` can hold at `min_record` bytes per record: the
// size to reserve for a declared count (the vector then grows as records really arrive).
size_t reservable(int64_t declared, size_t bytes, size_t min_record);

// Lines of a text, with '#' comments removed; tokens are runs of non-blank characters.
class TextScanner {
 public:
  TextScanner(const char* begin, const char* end) : p_(begin), end_(end) {}
  // Next line that holds a token (comments and blank lines skipped); false at the end.
  bool next_line();
  // Next token of the current line; false when the line has no more.
  bool next_token(std::string& token);
  int64_t line_number() const { return line_; }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }
  const char* position() const { return p_; }

 private:
  const char* p_;
  const char* end_;
  const char* line_begin_ = nullptr;
  const char* line_end_ = nullptr;
  int64_t line_ = 0;
};

// Strict number parsing of a whole token (strtod / strtoll; NaN and inf pass as numbers, for the
// library's validation to name them). False if the token is not entirely a number.
bool parse_real(const std::string& token, double& value);
bool parse_index(const std::string& token, int64_t& value);

}  // namespace capscatter_cli
