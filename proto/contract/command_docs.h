// Shell completions and man pages of both command lines, made from their CLI11 definitions (the
// `CLI::App` each main() builds), so that neither can list an option the program lacks (README,
// "Shell completion and man pages"). Hidden subcommands (group "") are left out.
#pragma once

#include <string>
#include <string_view>

namespace CLI {
class App;
}

namespace probebake::contract {

// A bash completion script for `app.get_name()`: subcommands, then each subcommand's options, file
// names for positionals and option values (`source` it, or install it in
// share/bash-completion/completions/).
std::string BashCompletion(const CLI::App& app);

// A zsh completion function (`#compdef NAME`, installed as share/zsh/site-functions/_NAME).
std::string ZshCompletion(const CLI::App& app);

// A man page (man(7) macros, section 1): NAME, SYNOPSIS, DESCRIPTION, each subcommand with every
// option, EXIT STATUS from the exit-code table (exit_codes.h).
std::string ManPage(const CLI::App& app, std::string_view version);

}  // namespace probebake::contract
