#pragma once
// Parsing and running a zbar command line, shared by both executables (main.cpp: zbar-full,
// every command; lean_main.cpp: zbar, which runs study and pose itself).

#include "command.hpp"

namespace zbar::cli {

// Parses argv into `app`. Returns -1 when the command should run, else the exit code after
// printing help, the version or the parse error (with the nearest option of a misspelt one).
int parse_command_line(CLI::App& app, int argc, char** argv);

// Refuses a negative value for every unsigned option of every command (`--seed -1`), which
// CLI11 would otherwise wrap to 18446744073709551615 and run with. Called once the commands
// are added.
void refuse_negative_unsigned(CLI::App& app);

// Runs the parsed command, mapping its exceptions to exit codes and messages.
int execute(const Runner& run);

}  // namespace zbar::cli
