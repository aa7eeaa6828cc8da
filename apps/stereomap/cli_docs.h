#pragma once
// The man page and the shell completions, generated from the command line's own declarations
// (every command's CLI11 options, value names and choices), so that they cannot drift from it.
//   stereomap man                  the man page (roff), installed as share/man/man1/stereomap.1
//   stereomap completion bash|zsh  the completion script for that shell
// docs/packaging.md says where the build puts them.

#include <string>

#include <CLI/CLI.hpp>

namespace stereomap::cli {

/// `app`'s man page: NAME, SYNOPSIS, DESCRIPTION, one section per command with its options, EXIT
/// STATUS, FILES, SEE ALSO.
std::string man_page(const CLI::App& app);

/// A bash completion script (`complete -F _stereomap stereomap`): commands, each command's
/// options, the choices of options that have them, and folders or files for DIR, FILE and PATH
/// values.
std::string bash_completion(const CLI::App& app);

/// The same for zsh (`#compdef stereomap`, _arguments per command).
std::string zsh_completion(const CLI::App& app);

}  // namespace stereomap::cli
