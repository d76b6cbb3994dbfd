#!/usr/bin/env bash
# The repository stands alone: no tracked file names a folder outside the checkout (the sibling shared folder,
# a sibling checkout) or an absolute path of a build machine (/work/..., /home/..., /root/...).
# Exits 77 (SKIPPED) only when the source tree is not a git checkout, where "tracked" has no meaning.
# Args: $1 bin dir, $2 test-data dir (tests/data), $3 scratch dir.
set -u
src=$(cd "$(dirname "$0")/../.." && pwd)
cd "$src" || exit 1
if ! git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  echo "repo_standalone: $src is not a git checkout: SKIPPED"; exit 77
fi
# Patterns are split so that this file does not match itself.
shared='\.\./'"shared"
abs='(^|[^A-Za-z0-9_.~-])/(work|home|root|Users|tmp/bash_jobs)/[A-Za-z0-9_]'
hits=$(git grep --untracked -n -I -E -e "$shared" -e "GX_""SHARED" -e "$abs" -- . ':!tests/data/**' || true)
if [ -n "$hits" ]; then
  echo "repo_standalone: tracked files name paths outside the repository:"
  printf '%s\n' "$hits" | head -20
  exit 1
fi
n=$(git ls-files | wc -l)
echo "repo_standalone: $n tracked files, none names the sibling shared folder or a build machine's absolute path"
