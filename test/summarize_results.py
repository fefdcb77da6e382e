#!/usr/bin/env python3
"""Add up the JUnit XML results of ``make test``; print 'N passed, M failed'; exit 1 on failure.

Used by ``make test``: pytest's file (``--unit``), rostest's folder (``--rostest-dir``) and any
other step's file (``--junit``, e.g. the install-space check). A rostest file without a result
file (it did not build or launch), or a named result file that is missing, counts as one
failure, so a broken step cannot pass silently. A skipped test counts as a failure unless
``--expected-skips`` (test/expected_skips.txt) allows it: a skip hides a missing dependency.
"""
import argparse
import fnmatch
import glob
import os
import sys
import xml.etree.ElementTree as ET


def read_expected_skips(path, environ=None):
    """The allowed skips of ``path``: [(pattern, reason)] for the entries whose condition holds.

    One entry a line, ``PATTERN | CONDITION | REASON``: PATTERN an fnmatch pattern on the case's
    ``<result file>: <class>.<name>``; CONDITION ``always`` or ``unset VAR`` (expected only while
    the environment variable VAR is empty: CI sets it, so there the test must run). ``#`` starts a
    comment line."""
    environ = os.environ if environ is None else environ
    allowed = []
    with open(path) as stream:
        for number, line in enumerate(stream, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = [p.strip() for p in line.split("|")]
            if len(parts) != 3 or not all(parts):
                raise ValueError(f"{path}:{number}: want 'PATTERN | CONDITION | REASON', "
                                 f"got {line!r}")
            pattern, condition, reason = parts
            if condition == "always":
                allowed.append((pattern, reason))
            elif condition.startswith("unset ") and len(condition.split()) == 2:
                if not environ.get(condition.split()[1]):
                    allowed.append((pattern, reason))
            else:
                raise ValueError(f"{path}:{number}: condition must be 'always' or 'unset VAR', "
                                 f"got {condition!r}")
    return allowed


def skip_message(case):
    for child in case:
        if child.tag == "skipped":
            return " ".join((child.get("message") or child.text or "").split())
    return ""


def failure_message(case, limit=400):
    """The first lines of a failed test case's message: CI shows only the log's tail."""
    for child in case:
        if child.tag in ("failure", "error"):
            text = " ".join((child.get("message") or child.text or "").split())
            text = text.split(' File "')[0]  # rosunit appends the traceback to the message
            return text[:limit] + ("..." if len(text) > limit else "")
    return ""


def count_cases(path, allowed_skips=None):
    """Return (passed, failed, skipped, failed test names) of one JUnit XML file; with
    ``allowed_skips`` ([(pattern, reason)], see :func:`read_expected_skips`) a skip that matches
    none of them is a failure."""
    root = ET.parse(path).getroot()
    passed = failed = skipped = 0
    names = []
    for case in root.iter("testcase"):
        outcome = {child.tag for child in case}
        name = f"{os.path.basename(path)}: {case.get('classname', '')}.{case.get('name', '')}"
        if outcome & {"failure", "error"}:
            failed += 1
            names.append(f"{name}: {failure_message(case)}")
        elif "skipped" in outcome:
            if allowed_skips is not None and not any(fnmatch.fnmatchcase(name, p)
                                                     for p, _ in allowed_skips):
                failed += 1
                names.append(f"{name}: unexpected skip ({skip_message(case)}): fix it, "
                             "or allow it with a reason in test/expected_skips.txt")
            else:
                skipped += 1
        else:
            passed += 1
    # rosunit writes <testsuite errors=1> without a testcase when a test node crashed early.
    suite_errors = sum(int(s.get("errors", 0) or 0) + int(s.get("failures", 0) or 0)
                       for s in ([root] if root.tag == "testsuite" else root.iter("testsuite")))
    if suite_errors > failed:
        names.append(f"{os.path.basename(path)} "
                     f"({suite_errors - failed} errors without a test case)")
        failed = suite_errors
    return passed, failed, skipped, names


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--unit", help="pytest's --junitxml file")
    parser.add_argument("--rostest-dir", help="catkin's test_results/<package> directory")
    parser.add_argument("--rostest-files", nargs="*", default=[],
                        help="the .test files that must each have produced a result")
    parser.add_argument("--junit", action="append", default=[],
                        help="another step's JUnit XML file that must exist (repeatable)")
    parser.add_argument("--expected-skips",
                        help="the allowed skips (test/expected_skips.txt); others fail")
    args = parser.parse_args(argv)
    allowed = read_expected_skips(args.expected_skips) if args.expected_skips else None

    passed = failed = skipped = 0
    failures = []
    files = []
    for what, path in (([("unit tests", args.unit)] if args.unit else [])
                       + [("step", p) for p in args.junit]):
        if os.path.isfile(path):
            files.append(path)
        else:
            failed += 1
            failures.append(f"{what}: no result file {path}")
    results = (sorted(glob.glob(os.path.join(args.rostest_dir or "", "*.xml")))
               if args.rostest_dir else [])
    files += results
    for test_file in args.rostest_files:
        stem = os.path.splitext(os.path.basename(test_file))[0]
        if not any((f"rostest-test_rostest_{stem}.xml") == os.path.basename(r)
                   or os.path.basename(r).endswith(f"_{stem}.xml") for r in results):
            failed += 1
            failures.append(f"rostest {test_file}: no result (did it build and launch?)")
    for path in files:
        try:
            p, f, s, names = count_cases(path, allowed)
        except ET.ParseError as exc:
            failed += 1
            failures.append(f"{path}: unreadable result ({exc})")
            continue
        passed, failed, skipped = passed + p, failed + f, skipped + s
        failures += names
    for name in failures:
        print(f"FAILED: {name}")
    line = f"{passed} passed, {failed} failed"
    if skipped:
        line += f", {skipped} skipped"
    print(line)
    return 1 if failed or passed == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
