#!/usr/bin/env bash
# Every command of the docs runs as written: tests/docs_commands.py runs each ```sh block of
# README.md, docs/*.md and sample_data/README.md on the shipped sample data, in one scratch folder
# per file; blocks marked in the docs are skipped (with the reason), run in a reduced form, or
# expected to fail with a given exit code. Fails when any block fails.
# Args: $1 bin dir, $2 test-data dir, $3 scratch dir.
set -eu
BIN=$(cd "$1" && pwd); S=$3
rm -rf "$S"; mkdir -p "$S"
exec /usr/bin/python3 "$(dirname "$0")/../docs_commands.py" "$BIN" "$S"
