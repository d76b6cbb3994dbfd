#!/usr/bin/env bash
# Outputs pointed at special files are written through, never replaced by a regular file:
# --json /dev/stdout (as root the old code turned /dev/stdout into a file), --csv into a FIFO,
# --json through a symlink (the link stays, its target gets the data); a dangling symlink and
# HDF5 into a FIFO are refused with exit 2 and nothing written.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -u
BIN=$(cd "$1" && pwd); DATA=$(cd "$2" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"; cd "$S" || exit 1
fail() { echo "FAIL: $*" >&2; exit 1; }
in="$DATA/orientorder/ico13_open.xyz"
stdout_kind=$(stat -c %F /dev/stdout)
"$BIN/analyze" "$in" --json /dev/stdout -q > via_stdout.json || fail "--json /dev/stdout: exit $?"
[ "$(stat -c %F /dev/stdout)" = "$stdout_kind" ] || fail "/dev/stdout changed from $stdout_kind to $(stat -c %F /dev/stdout)"
/usr/bin/python3 -c "import json; assert json.load(open('via_stdout.json'))['summary']['N'] == 13" || fail "JSON via /dev/stdout"
mkfifo pipe.csv
cat pipe.csv > from_pipe.csv & reader=$!
"$BIN/analyze" "$in" --csv pipe.csv -q || fail "--csv FIFO: exit $?"
wait $reader
[ -p pipe.csv ] || fail "the FIFO was replaced"
[ "$(head -c 10 from_pipe.csv)" = "id,x,y,z,r" ] || fail "FIFO content: $(head -c 40 from_pipe.csv)"
[ "$(wc -l < from_pipe.csv)" -eq 14 ] || fail "FIFO rows"
echo '{}' > target.json; ln -s target.json link.json
"$BIN/analyze" "$in" --json link.json -q || fail "--json symlink: exit $?"
[ -L link.json ] || fail "the symlink was replaced"
grep -q '"N": 13' target.json || fail "the symlink's target did not get the JSON"
ln -s missing.json dangling.json
"$BIN/analyze" "$in" --json dangling.json -q 2> err.txt; rc=$?
[ $rc -eq 2 ] && [ -L dangling.json ] && [ ! -e missing.json ] || fail "dangling symlink: exit $rc, $(cat err.txt)"
mkfifo pipe.h5
"$BIN/gx-convert" "$in" -o pipe.h5 2> err.txt; rc=$?
[ $rc -eq 2 ] && [ -p pipe.h5 ] || fail "HDF5 into a FIFO: exit $rc, $(cat err.txt)"
grep -q "needs a regular file" err.txt || fail "HDF5 into a FIFO: $(cat err.txt)"
[ -z "$(ls | grep tmp)" ] || fail "temporaries left: $(ls)"
echo "outputs_special_files: /dev/stdout, a FIFO and a symlink written through; dangling link and HDF5 FIFO refused"
