// A subcommand of `probebaked`: its CLI11 command (options bound to the subcommand's own options
// struct) and what runs it once the command line has been parsed. Each subcommand defines its own
// options where it is implemented; main.cpp only lists them.
#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace probebake::commands {

struct Subcommand {
  CLI::App* command = nullptr;
  std::function<int()> run;  // returns the process exit code
};

}  // namespace probebake::commands
