#!/usr/bin/env bash
# Every `docs/...` path named in the repository's files (documentation, code, comments, scripts)
# exists: a renamed or never-written page must not be pointed at. One line per missing path,
# with a file that names it; exit 1 when any is missing.
#   tests/docs_paths.sh SOURCE_DIR
set -uo pipefail
cd "${1:?usage: tests/docs_paths.sh SOURCE_DIR}" || exit 2
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files() { git ls-files --cached --others --exclude-standard; }
else
  files() { find . -type f -not -path './build*' -not -path '*/node_modules/*' | sed 's|^\./||'; }
fi
missing=0
while IFS= read -r path; do
  if [[ ! -e "$path" ]]; then
    where=$(files | grep -v '^fuzz/corpus/\|^tests/data/' | xargs grep -lF -- "$path" 2>/dev/null | head -n 1)
    echo "docs path missing: $path (named in $where)"
    missing=1
  fi
done < <(files | grep -v '^fuzz/corpus/\|^tests/data/' | xargs grep -ohE 'docs/[A-Za-z0-9_./-]*[A-Za-z0-9_]' 2>/dev/null | sort -u)
exit "$missing"
