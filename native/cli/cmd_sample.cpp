// cmd_sample.cpp — placeholder until the sample subcommand lands (being written now); fails loudly.
#include <cstdio>
#include "commands.h"
namespace capscatter_cli {
int cmd_sample(int, char**) {
  std::fprintf(stderr, "capscatter sample: error: not available in this build yet\n");
  return 2;
}
}  // namespace capscatter_cli
