#!/usr/bin/env bash
# cmake --install puts nfp and its data where nfp finds them: installs the
# build tree into a temporary prefix, then runs the installed nfp from an
# unrelated directory and checks that it lists and parses the installed
# presets, scenes and rigs (nfp data) and loads a preset by name (nfp process).
# Usage: install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/nfp_install_test_$$_XXXXXX")"
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
mkdir "$work/elsewhere"
cd "$work/elsewhere"

fail() { echo "install_test: $*" >&2; exit 1; }
out="$("$prefix/bin/nfp" data)"
echo "$out"
grep -qx "data     $prefix/share/nearfield" <<<"$out" || fail "nfp data does not name the installed data directory"
grep -qx "presets  accurate balanced fast" <<<"$out" || fail "installed presets missing"
grep -qx "scenes   lamp room spheres" <<<"$out" || fail "installed scenes missing"
grep -qx "rigs     default" <<<"$out" || fail "installed rigs missing"

# A preset by name: the configuration loads, so the error is the missing capture's.
set +e
err="$("$prefix/bin/nfp" process "$work/no_capture" -c balanced -o "$work/out" 2>&1)"
status=$?
set -e
echo "$err"
[ "$status" -eq 1 ] || fail "nfp process exited $status, expected 1 (the missing capture)"
grep -q "no_capture" <<<"$err" || fail "the error does not name the missing capture"
