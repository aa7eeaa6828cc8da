#include "apps/stereomap/cli_docs.h"

#include <cstdio>
#include <sstream>
#include <vector>

namespace stereomap::cli {

namespace {

// What the generators need of one option.
struct OptionInfo {
  std::vector<std::string> names;  // "-o", "--output", ...
  std::string value;               // "DIR", "FILE", "NAME", ... ("" for a flag)
  std::vector<std::string> choices;
  std::string help;
};

// CLI11 writes a value name with its validators' descriptions after colons: "NAME:{a,b,c}".
OptionInfo describe(const CLI::Option& opt) {
  OptionInfo info;
  for (const std::string& s : opt.get_snames()) info.names.push_back("-" + s);
  for (const std::string& l : opt.get_lnames()) info.names.push_back("--" + l);
  info.help = opt.get_description();
  if (opt.get_type_size() == 0) return info;  // a flag
  const std::string type = opt.get_type_name();
  info.value = type.substr(0, type.find(':'));
  const std::size_t open = type.find(":{");
  const std::size_t close = type.find('}', open);
  if (open != std::string::npos && close != std::string::npos) {
    std::stringstream list(type.substr(open + 2, close - open - 2));
    for (std::string c; std::getline(list, c, ',');) info.choices.push_back(c);
  }
  return info;
}

std::vector<OptionInfo> options_of(const CLI::App& sub) {
  std::vector<OptionInfo> out;
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->nonpositional()) out.push_back(describe(*opt));
  }
  return out;
}

std::vector<std::string> positionals_of(const CLI::App& sub) {
  std::vector<std::string> out;
  for (const CLI::Option* opt : sub.get_options()) {
    if (!opt->nonpositional()) out.push_back(opt->get_name());
  }
  return out;
}

// roff: a backslash starts an escape, a line starting with . or ' is a request, and characters
// past ASCII are written as \[uXXXX] (groff reads its input as Latin-1 unless told otherwise).
std::string roff(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0xC0) {
      const int extra = byte >= 0xF0 ? 3 : byte >= 0xE0 ? 2 : 1;
      unsigned code = byte & (0x3Fu >> extra);
      for (int k = 0; k < extra && i + 1 < text.size(); ++k) {
        code = (code << 6) | (static_cast<unsigned char>(text[++i]) & 0x3Fu);
      }
      char hex[16];
      std::snprintf(hex, sizeof hex, "\\[u%04X]", code);
      out += hex;
      continue;
    }
    if (byte >= 0x80) continue;  // a stray continuation byte
    if (c == '\n') {
      out += ' ';
    } else if (c == '\\') {
      out += "\\e";
    } else if (c == '-') {
      out += "\\-";
    } else {
      out += c;
    }
  }
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out = "\\&" + out;
  return out;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// Single quotes for the shell: ' becomes '\''.
std::string quoted(const std::string& text) {
  std::string out = "'";
  for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string man_page(const CLI::App& app) {
  std::ostringstream m;
  m << ".TH STEREOMAP 1 \"\" \"stereomap " STEREOMAP_VERSION "\" \"User Commands\"\n"
    << ".SH NAME\nstereomap \\- 2D maps of a robot's surroundings from a stereo camera\n"
    << ".SH SYNOPSIS\n.B stereomap\n.I COMMAND\n[\\fIOPTIONS\\fR]\n.br\n"
    << ".B stereomap help\n[\\fICOMMAND\\fR]\n"
    << ".SH DESCRIPTION\n" << roff(app.get_description()) << ".\n.PP\n"
    << "Each frame, a rectified stereo pair and the robot's odometry pose become a disparity "
       "image, planes and cells of a 2D map. The commands:\n";
  for (const CLI::App* sub : app.get_subcommands({})) {
    m << ".TP\n.B " << sub->get_name() << "\n" << roff(sub->get_description()) << "\n";
  }
  for (const CLI::App* sub : app.get_subcommands({})) {
    m << ".SH \"STEREOMAP " << sub->get_name() << "\"\n" << roff(sub->get_description()) << "\n";
    const std::vector<std::string> positionals = positionals_of(*sub);
    m << ".PP\n.B stereomap " << sub->get_name() << "\n";
    for (const std::string& p : positionals) m << ".I " << roff(p) << "\n";
    m << "[\\fIOPTIONS\\fR]\n";
    for (const OptionInfo& o : options_of(*sub)) {
      m << ".TP\n";
      std::string names;
      for (const std::string& n : o.names) names += (names.empty() ? "" : ", ") + ("\\fB" + roff(n) + "\\fR");
      m << names;
      if (!o.value.empty()) m << " \\fI" << roff(o.value) << "\\fR";
      m << "\n" << roff(o.help);
      if (!o.choices.empty()) m << " (one of: " << roff(join(o.choices, ", ")) << ")";
      m << "\n";
    }
  }
  m << ".SH EXIT STATUS\n.TP\n.B 0\nsuccess\n.TP\n.B 2\na bad option or bad input: one line on "
       "standard error names the file or option and the problem\n.TP\n.B 130\ninterrupted "
       "(SIGINT or SIGTERM): what was finished is written\n"
    << ".SH SEE ALSO\nThe project's documentation: README.md and docs/ (configuration.md, "
       "formats.md, viewer.md, ros.md, fleet.md).\n";
  return m.str();
}

std::string bash_completion(const CLI::App& app) {
  std::vector<std::string> commands;
  for (const CLI::App* sub : app.get_subcommands({})) commands.push_back(sub->get_name());
  std::ostringstream b;
  b << "# bash completion for stereomap, generated by `stereomap completion bash`.\n"
    << "_stereomap() {\n"
    << "  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]}\n"
    << "  local opts=\"\"\n"
    << "  if ((COMP_CWORD == 1)); then\n"
    << "    COMPREPLY=($(compgen -W " << quoted(join(commands, " ") + " help --help --version")
    << " -- \"$cur\"))\n"
    << "    return\n"
    << "  fi\n"
    << "  case ${COMP_WORDS[1]} in\n"
    << "    help)\n"
    << "      COMPREPLY=($(compgen -W " << quoted(join(commands, " ")) << " -- \"$cur\"))\n"
    << "      return ;;\n";
  for (const CLI::App* sub : app.get_subcommands({})) {
    std::vector<std::string> names;
    std::ostringstream values;
    for (const OptionInfo& o : options_of(*sub)) {
      names.insert(names.end(), o.names.begin(), o.names.end());
      if (o.value.empty()) continue;
      std::string reply;
      if (!o.choices.empty()) {
        reply = "compgen -W " + quoted(join(o.choices, " ")) + " -- \"$cur\"";
      } else if (o.value == "DIR") {
        reply = "compgen -d -- \"$cur\"";
      } else if (o.value == "FILE" || o.value == "PATH") {
        reply = "compgen -f -- \"$cur\"";
      } else {
        reply = "";  // a number or a name: nothing to offer
      }
      values << "        " << join(o.names, "|") << ") COMPREPLY=(" << (reply.empty() ? "" : "$(" + reply + ")")
             << "); return ;;\n";
    }
    b << "    " << sub->get_name() << ")\n"
      << "      opts=" << quoted(join(names, " ")) << "\n"
      << "      case $prev in\n" << values.str() << "      esac ;;\n";
  }
  b << "  esac\n"
    << "  if [[ $cur == -* ]]; then\n"
    << "    COMPREPLY=($(compgen -W \"$opts\" -- \"$cur\"))\n"
    << "  else\n"
    << "    COMPREPLY=($(compgen -f -- \"$cur\"))\n"
    << "  fi\n"
    << "}\n"
    << "complete -o filenames -F _stereomap stereomap\n";
  return b.str();
}

std::string zsh_completion(const CLI::App& app) {
  std::ostringstream z;
  z << "#compdef stereomap\n# zsh completion for stereomap, generated by `stereomap completion "
       "zsh`.\n\n_stereomap() {\n  local -a commands\n  commands=(\n";
  for (const CLI::App* sub : app.get_subcommands({})) {
    z << "    " << quoted(sub->get_name() + ":" + sub->get_description()) << "\n";
  }
  z << "  )\n  if ((CURRENT == 2)); then\n    _describe -t commands 'stereomap command' commands\n"
       "    return\n  fi\n  local cmd=${words[2]}\n  shift 1 words\n  ((CURRENT--))\n"
       "  case $cmd in\n";
  for (const CLI::App* sub : app.get_subcommands({})) {
    z << "    " << sub->get_name() << ")\n      _arguments -s";
    for (const OptionInfo& o : options_of(*sub)) {
      // The help in brackets: zsh's _arguments reads ] and : in it as syntax.
      std::string help = o.help;
      for (char& c : help) {
        if (c == ']' || c == '[' || c == ':' || c == '\'' || c == '\n') c = ' ';
      }
      std::string action;
      if (!o.value.empty()) {
        action = !o.choices.empty()  ? ":" + o.value + ":(" + join(o.choices, " ") + ")"
                 : o.value == "DIR"  ? ":" + o.value + ":_files -/"
                 : o.value == "FILE" || o.value == "PATH" ? ":" + o.value + ":_files"
                                                            : ":" + o.value + ": ";
      }
      const std::string spec = o.names.size() > 1
                                   ? "(" + join(o.names, " ") + ")'{" + join(o.names, ",") + "}'"
                                   : o.names.front();
      z << " \\\n        " << "'" << spec << "[" << help << "]" << action << "'";
    }
    z << " \\\n        '*:file:_files' ;;\n";
  }
  z << "  esac\n}\n\n_stereomap \"$@\"\n";
  return z.str();
}

}  // namespace stereomap::cli
