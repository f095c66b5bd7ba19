#include "contract/command_docs.h"

#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdio>
#include <vector>

#include "contract/exit_codes.h"

namespace probebake::contract {

namespace {

std::vector<const CLI::App*> Visible(const CLI::App& app) {
  return app.get_subcommands([](const CLI::App* s) { return !s->get_group().empty(); });
}

// An option's names as typed: "--spec", "-h".
std::vector<std::string> Flags(const CLI::Option& o) {
  std::vector<std::string> out;
  for (const std::string& s : o.get_snames()) out.push_back("-" + s);
  for (const std::string& l : o.get_lnames()) out.push_back("--" + l);
  return out;
}

std::vector<const CLI::Option*> Named(const CLI::App& app) {
  return app.get_options([](const CLI::Option* o) { return o->nonpositional(); });
}

std::vector<const CLI::Option*> Positionals(const CLI::App& app) {
  return app.get_options([](const CLI::Option* o) { return o->get_positional(); });
}

// The values a CLI::IsMember check accepts, from the type name CLI11 gives the option
// ("TEXT:{bash,zsh}"); empty for an option without one.
std::vector<std::string> Choices(const CLI::Option& o) {
  const std::string type = o.get_type_name();
  const std::size_t open = type.find(":{"), close = type.rfind('}');
  std::vector<std::string> out;
  if (open == std::string::npos || close == std::string::npos || close < open) return out;
  std::string item;
  for (const char c : type.substr(open + 2, close - open - 2)) {
    if (c == ',') {
      out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  out.push_back(item);
  return out;
}

// Flags expect no items (CLI11: expected(0)); options one or more.
bool TakesValue(const CLI::Option& o) { return o.get_items_expected_max() > 0; }

std::string Join(const std::vector<std::string>& v, std::string_view sep) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : std::string(sep)) + x;
  return s;
}

// Shell function names allow letters, digits and '_'.
std::string Identifier(const std::string& name) {
  std::string s;
  for (char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return s;
}

// `text` inside single quotes.
std::string SingleQuoted(const std::string& text) {
  std::string s = "'";
  for (char c : text) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return s + "'";
}

// The first line of a description.
std::string Summary(const std::string& d) { return d.substr(0, d.find('\n')); }

// Text for a man(7) line: backslashes doubled, a leading '.' or '\'' guarded, '-' as \-.
std::string Roff(const std::string& text) {
  std::string s;
  bool line_start = true;
  for (char c : text) {
    if (line_start && (c == '.' || c == '\'')) s += "\\&";
    if (c == '\\') {
      s += "\\e";
    } else if (c == '-') {
      s += "\\-";
    } else {
      s += c;
    }
    line_start = c == '\n';
  }
  return s;
}

}  // namespace

std::string BashCompletion(const CLI::App& app) {
  const std::string name = app.get_name(), fn = "_" + Identifier(name);
  std::vector<std::string> commands;
  for (const CLI::App* s : Visible(app)) commands.push_back(s->get_name());
  std::vector<std::string> top;
  for (const CLI::Option* o : Named(app))
    for (const std::string& f : Flags(*o)) top.push_back(f);
  std::string s = "# bash completion for " + name + " (generated from its command line: `" + name +
                  " completion bash`)\n";
  s += fn + "() {\n";
  s +=
      "  local cur=\"${COMP_WORDS[COMP_CWORD]}\" prev=\"${COMP_WORDS[COMP_CWORD-1]}\" cmd=\"\" w\n";
  s += "  for w in \"${COMP_WORDS[@]:1:COMP_CWORD-1}\"; do\n";
  s += "    case \"$w\" in " + Join(commands, "|") + ") cmd=\"$w\"; break;; esac\n";
  s += "  done\n";
  s += "  local opts=\"\" values=\"\" choices=\"\"\n";
  s += "  case \"$cmd\" in\n";
  s += "    \"\") opts=" + SingleQuoted(Join(top, " ")) + "\n";
  s += "       if [[ \"$cur\" != -* ]]; then\n";
  s += "         COMPREPLY=($(compgen -W " + SingleQuoted(Join(commands, " ")) +
       " -- \"$cur\")); return 0\n";
  s += "       fi;;\n";
  for (const CLI::App* sub : Visible(app)) {
    std::vector<std::string> opts, values, positional_choices;
    std::string choice_cases;  // an option's value completes one of its choices
    for (const CLI::Option* o : Named(*sub)) {
      const std::vector<std::string> choices = Choices(*o);
      for (const std::string& f : Flags(*o)) {
        opts.push_back(f);
        if (TakesValue(*o)) values.push_back(f);
      }
      if (!choices.empty()) {
        choice_cases += Join(Flags(*o), "|") + ") COMPREPLY=($(compgen -W " +
                        SingleQuoted(Join(choices, " ")) + " -- \"$cur\")); return 0;; ";
      }
    }
    for (const CLI::Option* o : Positionals(*sub)) {
      for (const std::string& c : Choices(*o)) positional_choices.push_back(c);
    }
    s += "    " + sub->get_name() + ") opts=" + SingleQuoted(Join(opts, " ")) +
         "; values=" + SingleQuoted(Join(values, " ")) +
         "; choices=" + SingleQuoted(Join(positional_choices, " "));
    if (!choice_cases.empty()) s += "\n       case \"$prev\" in " + choice_cases + "esac";
    s += ";;\n";
  }
  s += "  esac\n";
  // An option that takes a value completes one of its choices (above) or a file name; so does a
  // positional.
  s += "  if [[ -n \"$prev\" && \" $values \" == *\" $prev \"* ]]; then\n";
  s += "    COMPREPLY=($(compgen -f -- \"$cur\")); return 0\n";
  s += "  fi\n";
  s += "  if [[ \"$cur\" == -* ]]; then\n";
  s += "    COMPREPLY=($(compgen -W \"$opts\" -- \"$cur\"))\n";
  s += "  elif [[ -n \"$choices\" ]]; then\n";
  s += "    COMPREPLY=($(compgen -W \"$choices\" -- \"$cur\"))\n";
  s += "  else\n";
  s += "    COMPREPLY=($(compgen -f -- \"$cur\"))\n";
  s += "  fi\n";
  s += "  return 0\n";
  s += "}\n";
  s += "complete -o filenames -F " + fn + " " + name + "\n";
  return s;
}

std::string ZshCompletion(const CLI::App& app) {
  const std::string name = app.get_name(), fn = "_" + Identifier(name);
  // _arguments specs: '--flag[description]' or '--flag[description]:value:_files'; the
  // description's brackets and colons escaped.
  const auto spec = [](const CLI::Option& o, const std::string& flag) {
    std::string d;
    for (char c : Summary(o.get_description())) {
      if (c == '[' || c == ']' || c == ':' || c == '\\') d += '\\';
      d += c;
    }
    std::string s = flag + "[" + d + "]";
    if (TakesValue(o)) s += ":value:_files";
    return SingleQuoted(s);
  };
  std::string s = "#compdef " + name + "\n";
  s += "# zsh completion for " + name + " (generated from its command line: `" + name +
       " completion zsh`)\n";
  s += fn + "() {\n";
  s += "  local -a commands\n";
  s += "  commands=(\n";
  for (const CLI::App* sub : Visible(app)) {
    std::string d;
    for (char c : Summary(sub->get_description()))
      d += c == ':' ? std::string("\\:") : std::string(1, c);
    s += "    " + SingleQuoted(sub->get_name() + ":" + d) + "\n";
  }
  s += "  )\n";
  s += "  if (( CURRENT == 2 )); then\n";
  s += "    _describe 'command' commands\n";
  s += "    return\n";
  s += "  fi\n";
  s += "  case ${words[2]} in\n";
  for (const CLI::App* sub : Visible(app)) {
    s += "    " + sub->get_name() + ")\n";
    s += "      _arguments -s";
    for (const CLI::Option* o : Named(*sub))
      for (const std::string& f : Flags(*o)) s += " \\\n        " + spec(*o, f);
    if (!Positionals(*sub).empty()) s += " \\\n        '*:file:_files'";
    s += ";;\n";
  }
  s += "  esac\n";
  s += "}\n";
  s += fn + " \"$@\"\n";
  return s;
}

std::string ManPage(const CLI::App& app, std::string_view version) {
  const std::string name = app.get_name();
  std::string upper;
  for (char c : name) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::string s =
      ".TH " + upper + " 1 \"\" \"" + name + " " + std::string(version) + "\" \"User Commands\"\n";
  s += ".SH NAME\n" + Roff(name) + " \\- " + Roff(Summary(app.get_description())) + "\n";
  s += ".SH SYNOPSIS\n";
  for (const CLI::App* sub : Visible(app)) {
    s += ".B " + Roff(name) + " " + Roff(sub->get_name()) + "\n";
    // Required options as "--spec VALUE", optional positionals in brackets.
    std::string args;
    for (const CLI::Option* o : Named(*sub)) {
      if (!o->get_required()) continue;
      args +=
          "\\fB" + Roff(Flags(*o).back()) + "\\fR" + (TakesValue(*o) ? " \\fIVALUE\\fR" : "") + " ";
    }
    for (const CLI::Option* o : Positionals(*sub)) {
      const std::string arg = "\\fI" + Roff(o->get_name(true)) + "\\fR";
      args += (o->get_required() ? arg : "[" + arg + "]") + " ";
    }
    s += args + "[options]\n.br\n";
  }
  s += ".SH DESCRIPTION\n" + Roff(app.get_description()) + "\n";
  const auto options = [&s](const CLI::App& a) {
    for (const CLI::Option* o : a.get_options()) {
      s += ".TP\n";
      if (o->get_positional()) {
        s += ".I " + Roff(o->get_name(true)) + "\n";
      } else {
        s += ".B " + Roff(Join(Flags(*o), ", ")) + (TakesValue(*o) ? " \\fIVALUE\\fR" : "") + "\n";
      }
      s += Roff(o->get_description()) + "\n";
    }
  };
  s += ".SH OPTIONS\n";
  options(app);
  s += ".SH COMMANDS\n";
  for (const CLI::App* sub : Visible(app)) {
    s += ".SS " + Roff(sub->get_name()) + "\n" + Roff(sub->get_description()) + "\n";
    options(*sub);
  }
  s += ".SH EXIT STATUS\n";
  for (const ExitCodeRow& r : ExitCodeTable()) {
    s +=
        ".TP\n.B " + std::to_string(static_cast<int>(r.code)) + "\n" + Roff(std::string(r.meaning));
    if (!r.statuses.empty()) s += " (gRPC " + Roff(std::string(r.statuses)) + ")";
    s += "\n";
  }
  s += ".SH SEE ALSO\n";
  s += name == "probebake" ? ".BR probebaked (1)\n" : ".BR probebake (1)\n";
  return s;
}

DocCommands::DocCommands(CLI::App& app, std::string_view version) : app_(app), version_(version) {
  completion_ =
      app.add_subcommand("completion", "A shell completion script (bash or zsh) on stdout");
  completion_->add_option("shell", shell_, "bash or zsh")
      ->required()
      ->check(CLI::IsMember({"bash", "zsh"}));
  completion_->group("");
  man_ = app.add_subcommand("man", "The man page " + app.get_name() + ".1 on stdout");
  man_->group("");
}

bool DocCommands::Run() const {
  if (*completion_) {
    std::fputs((shell_ == "bash" ? BashCompletion(app_) : ZshCompletion(app_)).c_str(), stdout);
    return true;
  }
  if (*man_) {
    std::fputs(ManPage(app_, version_).c_str(), stdout);
    return true;
  }
  return false;
}

}  // namespace probebake::contract
