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

// A bash completion script for `app.get_name()`: subcommands, then each subcommand's options, the
// accepted values of a choice (CLI::IsMember), else file names, for positionals and option values
// (`source` it, or install it in share/bash-completion/completions/).
std::string BashCompletion(const CLI::App& app);

// A zsh completion function (`#compdef NAME`, installed as share/zsh/site-functions/_NAME).
std::string ZshCompletion(const CLI::App& app);

// A man page (man(7) macros, section 1): NAME, SYNOPSIS, DESCRIPTION, each subcommand with every
// option, EXIT STATUS from the exit-code table (exit_codes.h).
std::string ManPage(const CLI::App& app, std::string_view version);

// The hidden subcommands `completion bash|zsh` and `man` of both command lines (what the build
// installs: share/bash-completion, share/zsh/site-functions, man1). Make it after every other
// subcommand of `app`; it lives as long as `app` (CLI11 writes the shell's name into it).
class DocCommands {
 public:
  DocCommands(CLI::App& app, std::string_view version);
  DocCommands(const DocCommands&) = delete;
  DocCommands& operator=(const DocCommands&) = delete;

  // After parsing: prints the text asked for on stdout and returns true; false when neither
  // subcommand was given.
  bool Run() const;

 private:
  CLI::App& app_;
  std::string version_;
  std::string shell_;
  CLI::App* completion_ = nullptr;
  CLI::App* man_ = nullptr;
};

}  // namespace probebake::contract
