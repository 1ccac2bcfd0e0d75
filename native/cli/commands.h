// commands.h — the CLI subcommands. Each returns the process exit code; errors are printed as
// one line "capscatter <cmd>: error: ..." on stderr with a non-zero code.
#pragma once

namespace capscatter_cli {

int cmd_cells(int argc, char** argv);    // capscatter cells MESH SITES.ply -o CELLS.ply
int cmd_sample(int argc, char** argv);   // capscatter sample MESH -n N ... -o OUT.ply
int cmd_metrics(int argc, char** argv);  // capscatter metrics MESH SAMPLES [--json]

}  // namespace capscatter_cli
