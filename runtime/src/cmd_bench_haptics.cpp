// Interim registration until this command's owner lands it (see docs/ for the plan).
#include <CLI/CLI.hpp>

#include <iostream>

#include "commands.hpp"

namespace tactus::cli {

void add_bench_haptics_command(CLI::App& bench, int& exit_code) {
  auto* sub = bench.add_subcommand("haptics", "(not built yet)");
  sub->allow_extras();
  sub->callback([&exit_code] {
    std::cerr << "tactus haptics: this command is not built yet\n";
    exit_code = 2;
  });
}

}  // namespace tactus::cli
