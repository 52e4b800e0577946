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
echo "catkin_test_results: $(tail -n 1 "$workspace/test_results.txt")"
# Count test cases ourselves (catkin_test_results counts gtest cases and rostests twice) for one
# plain closing line.
read -r passed failed < <(/usr/bin/python3 - "$workspace/build/test_results" <<'PY'
import pathlib, sys, xml.etree.ElementTree as ET
passed = failed = 0
for path in pathlib.Path(sys.argv[1]).rglob("*.xml"):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        failed += 1
        continue
    # rostest writes a wrapper file (rostest-*.xml) beside the test node's own cases (rosunit-*.xml):
    # count the wrapper only when it failed (a test node that crashed writes no cases of its own).
    wrapper = path.name.startswith("rostest-")
    for case in root.iter("testcase"):
        bad = case.find("failure") is not None or case.find("error") is not None
        failed += bad
        passed += not bad and not wrapper
print(passed, failed)
PY
)
echo "tests: $passed passed, $failed failed"
if [ "$passed" -eq 0 ]; then echo "test.sh: no test ran" >&2; exit 1; fi
exit $(( status != 0 || failed != 0 ))
