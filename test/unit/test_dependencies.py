"""followme.tools.dependencies: the environment check that `make setup` runs."""
import pytest

from followme.tools import dependencies
from followme.tools.dependencies import Requirement, check_requirements, format_report


@pytest.mark.torch   # every requirement, torch too
def test_all_shipped_python_requirements_are_installed():
    statuses = check_requirements(dependencies.PYTHON_REQUIREMENTS)
    assert [s.problem for s in statuses if not s.ok] == []


def test_numpy_is_below_2():
    (status,) = check_requirements([r for r in dependencies.PYTHON_REQUIREMENTS
                                    if r.module == "numpy"])
    assert status.ok and int(status.version.split(".")[0]) < 2


def test_missing_module_is_named_with_its_package():
    statuses = check_requirements([Requirement("followme_no_such_module", "no-such-pip-package")])
    assert not statuses[0].ok
    report = format_report(statuses)
    assert ("MISSING" in report and "followme_no_such_module" in report
            and "no-such-pip-package" in report)


def test_failed_version_check_is_reported():
    statuses = check_requirements([Requirement("numpy", "numpy", lambda v: False,
                                               "an impossible version")])
    assert not statuses[0].ok
    assert "an impossible version" in statuses[0].problem


@pytest.mark.torch   # every requirement, torch too
def test_main_exit_status(capsys, monkeypatch):
    monkeypatch.setattr(dependencies, "ROS_REQUIREMENTS", ())
    assert dependencies.main([]) == 0
    assert "environment ok" in capsys.readouterr().out
    monkeypatch.setattr(dependencies, "PYTHON_REQUIREMENTS",
                        (Requirement("followme_no_such_module", "x"),))
    assert dependencies.main([]) == 1
    assert "followme_no_such_module" in capsys.readouterr().out
