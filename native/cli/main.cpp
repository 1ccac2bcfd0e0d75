// capscatter — command-line front end of libcapscatter (all work goes through the C ABI).
#include <cstdio>
#include <cstring>
#include <string>

#include "capscatter.h"
#include "commands.h"

static void print_usage(FILE* out) {
  std::fprintf(out,
               "capscatter %s — capacity-constrained blue-noise sampling on surfaces\n"
               "\n"
               "usage: capscatter <command> [options]\n"
               "\n"
               "commands:\n"
               "  cells    MESH SITES.ply -o CELLS.ply   restricted power cells of weighted sites\n"
               "  sample   MESH -n N ... -o OUT.ply      capacity-constrained blue-noise samples\n"
               "  metrics  MESH SAMPLES [--json]         quality metrics of a point set\n"
               "\n"
               "Run 'capscatter <command> --help' for the options of a command.\n",
               capscatter_version());
}

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    print_usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (!std::strcmp(argv[1], "--version")) {
    std::printf("capscatter %s (ABI %d)\n", capscatter_version(), capscatter_abi_version());
    return 0;
  }
  const std::string command = argv[1];
  if (command == "cells") return capscatter_cli::cmd_cells(argc - 1, argv + 1);
  if (command == "sample") return capscatter_cli::cmd_sample(argc - 1, argv + 1);
  if (command == "metrics") return capscatter_cli::cmd_metrics(argc - 1, argv + 1);
  std::fprintf(stderr, "capscatter: error: unknown command '%s' (try --help)\n", command.c_str());
  return 2;
}
