// cmd_metrics.cpp — placeholder until the metrics subcommand lands (being written now); fails loudly.
#include <cstdio>
#include "commands.h"
namespace capscatter_cli {
int cmd_metrics(int, char**) {
  std::fprintf(stderr, "capscatter metrics: error: not available in this build yet\n");
  return 2;
}
}  // namespace capscatter_cli
