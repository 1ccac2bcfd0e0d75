// cli_flags.h — a subcommand's options as one table: names, value, help, and the parser that
// validates and stores the value. The three subcommands parse argv and print --help from it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "density_source.h"

namespace capscatter_cli {

struct Flag {
  std::vector<std::string> names;                 // e.g. {"-o", "--output"}
  std::string value;                              // e.g. "OUT.ply"; empty for a switch
  std::string help;                               // lines separated by '\n'
  std::function<void(const std::string&)> store;  // validates and stores (a switch gets "")
};

// argv[1 .. argc) against the table: options (a flag may be given once), positional arguments
// in order ("--" ends the options). Returns false if -h/--help was given. Throws UsageError for
// an unknown option, a missing or invalid value, a repeated flag.
bool parse_command_line(int argc, char** argv, const std::vector<Flag>& flags,
                        std::vector<std::string>& positional);

// The options of the table, one aligned entry each, for --help.
std::string options_help(const std::vector<Flag>& flags);

// The kinds of flags the subcommands use. Integers and reals must lie in [lo, hi] (reals:
// also finite); the message names the flag and its domain.
Flag text_flag(std::vector<std::string> names, std::string value, std::string help, std::string& out);
Flag switch_flag(std::vector<std::string> names, std::string help, bool& out, bool value_when_given);
Flag int_flag(std::vector<std::string> names, std::string value, std::string help, int64_t lo, int64_t hi,
              int64_t& out);
Flag real_flag(std::vector<std::string> names, std::string value, std::string help, double lo, double hi,
               bool open_interval, double& out);

// Flags with one meaning in every subcommand (density_source.h for --density SPEC).
Flag threads_flag(int& out);
Flag density_flag(DensitySource& out);
Flag lfs_strength_flag(DensitySource& out);

}  // namespace capscatter_cli
