#!/usr/bin/env bash
# The README's test command: installs dependencies, builds, runs every test (gtest and rostest).
set -euo pipefail
here="$(dirname "${BASH_SOURCE[0]}")"
bash "$here/install_deps.sh"
bash "$here/build.sh"
source "$here/env.sh"
cd "$workspace"
set +u; source devel/setup.bash; set -u
rm -rf build/test_results
status=0
catkin_make run_tests -j"${EQD_JOBS:-$(nproc)}" > "$workspace/test.log" 2>&1 || status=$?
# Show each test binary's own summary lines, then the overall verdict.
grep -E "^\[  (PASSED|FAILED) |^\[==========\]|FAILURE|Ran [0-9]+ test|^OK|^FAILED" "$workspace/test.log" || true
if [ $status -ne 0 ]; then tail -n 80 "$workspace/test.log"; fi
catkin_test_results --verbose build/test_results > "$workspace/test_results.txt" 2>&1 || status=$?
grep -E "^Summary|failures|errors" "$workspace/test_results.txt" | tail -n 20 || true
summary=$(tail -n 1 "$workspace/test_results.txt")
echo "$summary"
# A closing line any CI reader understands.
tests=$(echo "$summary" | sed -n 's/Summary: \([0-9]*\) tests.*/\1/p')
failed=$(echo "$summary" | sed -n 's/.* \([0-9]*\) errors, \([0-9]*\) failures.*/\2/p')
errors=$(echo "$summary" | sed -n 's/.* \([0-9]*\) errors, \([0-9]*\) failures.*/\1/p')
tests=${tests:-0}; failed=${failed:-0}; errors=${errors:-0}
bad=$((failed + errors))
echo "tests: $((tests - bad)) passed, $bad failed"
if [ "$tests" -eq 0 ]; then echo "test.sh: no test ran" >&2; exit 1; fi
exit $(( status != 0 || bad != 0 ))
