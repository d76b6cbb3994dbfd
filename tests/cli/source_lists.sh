#!/usr/bin/env bash
# Source lists are explicit (no file(GLOB) in any CMakeLists.txt), so a new file must be added to
# its folder's list by hand: this test fails when a source, test, benchmark or CLI script of the
# repository is in no list, and when a CMakeLists.txt globs.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir (unused: the repository is read in place).
set -u
cd "$(dirname "$0")/../.." || exit 1
bad=0
fail() { echo "FAIL: $*" >&2; bad=1; }

# listed NAME LISTFILE: NAME is a whole word of LISTFILE outside its comments.
listed() { sed 's/#.*//' "$2" | grep -qw -- "$1"; }

while IFS= read -r f; do
  fail "$f uses file(GLOB): list the files"
done < <(git ls-files '*CMakeLists.txt' | xargs grep -l 'file *( *GLOB' 2> /dev/null)

check_folder() {  # check_folder GLOB LISTFILE: every tracked file of GLOB is named in LISTFILE
  local pattern=$1 list=$2 f n=0
  while IFS= read -r f; do
    n=$((n + 1))
    listed "$(basename "$f")" "$list" || fail "$f is not in $list"
  done < <(git ls-files ":(glob)$pattern")
  [ $n -gt 0 ] || fail "no files match $pattern (the test's own list of folders is stale)"
}
check_folder 'src/gx/*.cpp' src/CMakeLists.txt
check_folder 'analysis/gx/ana/*.cpp' analysis/CMakeLists.txt
check_folder 'sim/gx/sim/*.cpp' sim/CMakeLists.txt
check_folder 'compare/gx/cmp/*.cpp' compare/CMakeLists.txt
check_folder 'segmentation/gx/seg/*.cpp' segmentation/CMakeLists.txt
check_folder 'study/gx/study/*.cpp' study/CMakeLists.txt
check_folder 'apps/*.cpp' apps/CMakeLists.txt
for d in io analysis sim segmentation compare study; do check_folder "tests/$d/*.cpp" tests/CMakeLists.txt; done

# Benchmarks and CLI scripts are listed by name without the extension.
while IFS= read -r f; do
  listed "$(basename "$f" .cpp)" bench/CMakeLists.txt || fail "$f is not in bench/CMakeLists.txt"
done < <(git ls-files ':(glob)bench/*.cpp')
while IFS= read -r f; do
  listed "$(basename "$f" .sh)" tests/CMakeLists.txt || fail "$f is not in tests/CMakeLists.txt (GX_CLI_TESTS)"
done < <(git ls-files ':(glob)tests/cli/*.sh')

[ $bad -eq 0 ] || exit 1
echo "source_lists: every source, test, benchmark and CLI script is listed; no CMakeLists.txt globs"
