#!/usr/bin/env bash
# ctest cli.man_page_and_completions: `stereomap man` and `stereomap completion bash|zsh` cover
# every command and option `--help` lists, the man page formats without a warning, and the bash
# completion completes commands, options, choices and folders (apps/stereomap/cli_docs.h).
#   cli_docs.sh STEREOMAP
set -euo pipefail
bin=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "cli_docs: $*" >&2; exit 1; }

"$bin" man >"$work/stereomap.1"
"$bin" completion bash >"$work/stereomap.bash"
"$bin" completion zsh >"$work/_stereomap"
if "$bin" completion fish 2>"$work/err"; then fail "completion fish did not fail"; fi
grep -qx "stereomap completion: give one shell, bash or zsh (not 'fish')" "$work/err" ||
  fail "completion fish said: $(cat "$work/err")"

# The commands, from the top-level help's list.
mapfile -t commands < <("$bin" --help | sed -n '/^Subcommands:/,/^$/p' | awk '/^  [a-z]/ {print $1}')
((${#commands[@]} >= 10)) || fail "found only ${#commands[@]} commands in --help"
for c in "${commands[@]}"; do
  grep -q "^\.SH \"STEREOMAP $c\"$" "$work/stereomap.1" || fail "the man page has no section for $c"
  grep -q "^    $c)$" "$work/stereomap.bash" || fail "the bash completion has no case for $c"
  grep -q "^    '$c:" "$work/_stereomap" || fail "the zsh completion does not list $c"
  # Every long option of the command's help, in both.
  # The options themselves: the first word of an option line ("  -o,--output DIR  ...").
  for opt in $("$bin" "$c" --help | grep -oE '^  +(-[a-zA-Z0-9],)?--[a-z][a-z0-9-]*' |
               grep -oE -- '--[a-z][a-z0-9-]*$' | sort -u); do
    [[ $opt == --help ]] && continue
    grep -qF -- "\\fB$(sed 's/-/\\-/g' <<<"$opt")\\fR" "$work/stereomap.1" ||
      fail "the man page lacks $c $opt"
    grep -A1 "^    $c)$" "$work/stereomap.bash" | grep -q -- " $opt[ ']" ||
      fail "the bash completion lacks $c $opt"
  done
done

# The man page formats cleanly (groff's warnings on: a broken request or escape is one).
groff -man -Tutf8 -ww -z "$work/stereomap.1" 2>"$work/groff.err"
[[ ! -s $work/groff.err ]] || fail "groff warns: $(head -3 "$work/groff.err")"

# bash: what TAB offers.
cd "$work" && mkdir outdir && touch file.txt
complete_words() {  # complete_words WORD... : COMPREPLY for the last word, space-separated
  bash -c 'source ./stereomap.bash; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _stereomap
           printf "%s\n" "${COMPREPLY[@]}" | sort | tr "\n" " "' completion "$@"
}
got=$(complete_words stereomap re)
[[ $got == "rectify " ]] || fail "stereomap re<TAB> gave '$got'"
got=$(complete_words stereomap ru)
[[ $got == "run " ]] || fail "stereomap ru<TAB> gave '$got'"
got=$(complete_words stereomap run --mat)
[[ $got == "--matcher " ]] || fail "stereomap run --mat<TAB> gave '$got'"
got=$(complete_words stereomap run --matcher '')
for m in sgm bt opencv-sgbm; do
  [[ " $got" == *" $m "* ]] || fail "stereomap run --matcher <TAB> gave '$got' (no $m)"
done
got=$(complete_words stereomap run --output '')
[[ $got == "outdir " ]] || fail "stereomap run --output <TAB> gave '$got', not the folder alone"
got=$(complete_words stereomap help ru)
[[ $got == "run " ]] || fail "stereomap help ru<TAB> gave '$got'"

# zsh: the script parses.
zsh -n "$work/_stereomap" || fail "zsh cannot parse the completion"
echo "cli_docs: ${#commands[@]} commands, man page, bash and zsh completions checked"
