"""test/summarize_results.py: make test's closing line, and a skip that nobody expected fails it."""
import importlib.util
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("summarize_results",
                                              os.path.join(HERE, "..", "summarize_results.py"))
summarize = importlib.util.module_from_spec(spec)
spec.loader.exec_module(summarize)

JUNIT = """<?xml version="1.0"?><testsuites><testsuite name="pytest" errors="0" failures="0">
<testcase classname="test_a" name="test_runs"/>
<testcase classname="test_a" name="test_needs_a_mirror"><skipped
    message="no $FOLLOWME_MIRROR"/></testcase>
<testcase classname="test_b" name="test_needs_xvfb"><skipped
    message="Xvfb not installed"/></testcase>
</testsuite></testsuites>"""


@pytest.fixture
def files(tmp_path):
    (tmp_path / "unit.xml").write_text(JUNIT)
    (tmp_path / "skips.txt").write_text(
        "# comment\nunit.xml: test_a.test_needs_a_mirror | unset FOLLOWME_MIRROR | "
        "needs a mirror\n")
    return tmp_path


def run(files, capsys, *extra):
    code = summarize.main(["--unit", str(files / "unit.xml"), *extra])
    return code, capsys.readouterr().out


def test_without_an_allow_list_skips_are_only_counted(files, capsys):
    code, out = run(files, capsys)
    assert code == 0 and out.strip().endswith("1 passed, 0 failed, 2 skipped")


def test_a_skip_not_on_the_allow_list_fails(files, capsys, monkeypatch):
    monkeypatch.delenv("FOLLOWME_MIRROR", raising=False)
    code, out = run(files, capsys, "--expected-skips", str(files / "skips.txt"))
    assert code == 1
    assert "FAILED: unit.xml: test_b.test_needs_xvfb: unexpected skip (Xvfb not installed)" in out
    assert out.strip().endswith("1 passed, 1 failed, 1 skipped")


def test_an_allowed_skip_fails_where_its_condition_does_not_hold(files, capsys, monkeypatch):
    monkeypatch.setenv("FOLLOWME_MIRROR", "/somewhere")            # CI: the mirror test must run
    code, out = run(files, capsys, "--expected-skips", str(files / "skips.txt"))
    assert code == 1 and "test_a.test_needs_a_mirror: unexpected skip" in out


def test_a_malformed_allow_list_names_its_line(tmp_path):
    (tmp_path / "skips.txt").write_text("unit.xml: x | sometimes | why\n")
    with pytest.raises(ValueError, match="skips.txt:1: condition must be"):
        summarize.read_expected_skips(str(tmp_path / "skips.txt"))
    (tmp_path / "skips.txt").write_text("unit.xml: x | always\n")
    with pytest.raises(ValueError, match="skips.txt:1: want 'PATTERN"):
        summarize.read_expected_skips(str(tmp_path / "skips.txt"))


def test_the_shipped_allow_list_reads():
    assert summarize.read_expected_skips(os.path.join(HERE, "..", "expected_skips.txt"), environ={})
