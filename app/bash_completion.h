#pragma once
// Bash completion generated from the CLI11 definition itself (`nfbench --bash-completion`, run at
// build time), so the completion offers exactly the subcommands and options the program parses
// and cannot drift from them (docs/install.md "Completion").
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace nf::app {

namespace detail {

struct CompletionTables {
  std::string subs;    ///< lines `[key]="sub1 sub2"`
  std::string opts;    ///< lines `[key]="--a --b"`
  std::string values;  ///< lines `[key]="--a"`: options that take a value (the next word)
};

inline void addCompletionTables(const CLI::App& app, const std::string& key, CompletionTables& t) {
  std::string subs;
  for (const CLI::App* sub : app.get_subcommands({})) subs += (subs.empty() ? "" : " ") + sub->get_name();
  std::string opts;
  std::string values;
  for (const CLI::Option* opt : app.get_options({})) {
    if (opt->get_positional() && opt->get_lnames().empty() && opt->get_snames().empty()) continue;
    for (const std::string& s : opt->get_snames()) {
      opts += (opts.empty() ? "-" : " -") + s;
      if (opt->get_type_size() != 0) values += (values.empty() ? "-" : " -") + s;
    }
    for (const std::string& l : opt->get_lnames()) {
      opts += (opts.empty() ? "--" : " --") + l;
      if (opt->get_type_size() != 0) values += (values.empty() ? "--" : " --") + l;
    }
  }
  t.subs += "  [\"" + key + "\"]=\"" + subs + "\"\n";
  t.opts += "  [\"" + key + "\"]=\"" + opts + "\"\n";
  t.values += "  [\"" + key + "\"]=\"" + values + "\"\n";
  for (const CLI::App* sub : app.get_subcommands({})) addCompletionTables(*sub, key + " " + sub->get_name(), t);
}

}  // namespace detail

/// The bash completion script of `app`, whose name() is the program's name.
inline std::string bashCompletion(const CLI::App& app) {
  const std::string& prog = app.get_name();
  std::string id = prog;
  for (char& c : id) {
    if (c == '-') c = '_';
  }
  detail::CompletionTables t;
  detail::addCompletionTables(app, prog, t);
  // Global arrays (-g): bash-completion sources this file inside a function.
  return "# bash completion for " + prog + ", generated from its command-line definition by `" + prog +
         " --bash-completion`.\n"
         "declare -gA _" +
         id + "_subs=(\n" + t.subs + ")\n" + "declare -gA _" + id + "_opts=(\n" + t.opts + ")\n" + "declare -gA _" +
         id + "_values=(\n" + t.values + ")\n" + "_" + id +
         "() {\n"
         "  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]} key=" +
         prog +
         " i=1 w\n"
         "  # The subcommand path so far; an option's value is skipped, not taken for a subcommand.\n"
         "  while ((i < COMP_CWORD)); do\n"
         "    w=${COMP_WORDS[i]}\n"
         "    if [[ \" ${_" +
         id +
         "_subs[$key]} \" == *\" $w \"* ]]; then\n"
         "      key=\"$key $w\"\n"
         "    elif [[ \" ${_" +
         id +
         "_values[$key]} \" == *\" $w \"* ]]; then\n"
         "      ((i++))\n"
         "    fi\n"
         "    ((i++))\n"
         "  done\n"
         "  if [[ \" ${_" +
         id +
         "_values[$key]} \" == *\" $prev \"* ]]; then\n"
         "    COMPREPLY=()  # a value: -o default completes file names\n"
         "  elif [[ $cur == -* ]]; then\n"
         "    mapfile -t COMPREPLY < <(compgen -W \"${_" +
         id +
         "_opts[$key]}\" -- \"$cur\")\n"
         "  else\n"
         "    mapfile -t COMPREPLY < <(compgen -W \"${_" +
         id +
         "_subs[$key]}\" -- \"$cur\")\n"
         "  fi\n"
         "}\n"
         "complete -o default -F _" +
         id + " " + prog + "\n";
}

}  // namespace nf::app
