#!/usr/bin/env bash
# valgrind memcheck over the whole FMI 2.0 API: examples/api_driver.rs loads the
# built FullCar library with dlopen and drives it as a master does (normal runs,
# refused calls, a failed step, FMU states and blobs, several instances and
# threads; a few seconds of simulated time). Fails on any invalid access,
# uninitialised read or leak (definite, indirect or possible); prints the summary.
# tools/valgrind.supp holds the one suppression: the test harness's own set of
# live logger environments (a static hash set, "possibly lost" at exit).
#
#   tools/valgrind.sh            # the release build (what ships)
#   PROFILE=debug tools/valgrind.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! command -v valgrind >/dev/null 2>&1; then
    echo "== valgrind is missing: installing Debian's package"
    if [ "$(id -u)" = 0 ]; then
        apt-get update -qq && apt-get install -y -qq valgrind >/dev/null
    else
        sudo apt-get update -qq && sudo apt-get install -y -qq valgrind >/dev/null
    fi
fi

profile=${PROFILE:-release}
if [ "$profile" = release ]; then
    cargo build --release --quiet --lib --example api_driver
else
    cargo build --quiet --lib --example api_driver
fi
dir=target/$profile
lib=$PWD/$dir/libfullcar.so
driver=$dir/examples/api_driver
log=target/valgrind-$profile.log

echo "== valgrind memcheck: $driver on $lib"
status=0
FULLCAR_LIB=$lib valgrind \
    --tool=memcheck \
    --leak-check=full \
    --show-leak-kinds=definite,indirect,possible \
    --errors-for-leak-kinds=definite,indirect,possible \
    --track-origins=yes \
    --num-callers=40 \
    --error-exitcode=99 \
    --suppressions=tools/valgrind.supp \
    --log-file="$log" \
    "$driver" || status=$?

sed -n 's/^==[0-9]*== //p' "$log" | grep -E \
    'ERROR SUMMARY|in use at exit|total heap usage|definitely lost|indirectly lost|possibly lost|still reachable|suppressed:|All heap blocks were freed' || true
if [ "$status" -ne 0 ]; then
    echo "== valgrind FAILED (exit $status); the first reports (full log: $log):"
    sed -n 's/^==[0-9]*== //p' "$log" | grep -v '^$' | head -80
    exit 1
fi
echo "== valgrind: no invalid access, no leak"
