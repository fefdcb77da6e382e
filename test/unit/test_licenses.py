"""Licensing: a root LICENSE and every shipped model / data file named in THIRD_PARTY_NOTICES.md."""
import os
import re

from catkin_pkg.package import parse_package

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHIPPED = ("data", os.path.join("test", "data"))
#: the repository's own files under data/: its docs and manifests
OWN = re.compile(r"(^|/)(README\.md|LICENSE[^/]*|external_data\.json)$")


def shipped_files():
    for top in SHIPPED:
        for root, _dirs, names in os.walk(os.path.join(REPO, top)):
            for name in names:
                rel = os.path.relpath(os.path.join(root, name), REPO).replace(os.sep, "/")
                if not OWN.search(rel):
                    yield rel


def test_the_root_license_is_the_one_package_xml_names():
    assert parse_package(os.path.join(REPO, "package.xml")).licenses == ["MIT"]
    with open(os.path.join(REPO, "LICENSE")) as stream:
        assert stream.readline().strip() == "MIT License"


def test_every_shipped_model_and_data_file_has_a_notice_with_a_license_text():
    with open(os.path.join(REPO, "THIRD_PARTY_NOTICES.md")) as stream:
        rows = [line for line in stream if line.startswith("| `")]
    named = []
    for row in rows:
        cells = row.split("|")
        paths = re.findall(r"`([^`]+)`", cells[1])
        texts = re.findall(r"`([^`]+)`", cells[-2])
        assert texts and all(os.path.isfile(os.path.join(REPO, t)) for t in texts), row
        named += paths
    missing = [rel for rel in shipped_files() if not any(covers(p, rel) for p in named)]
    assert not missing, f"shipped without a line in THIRD_PARTY_NOTICES.md: {missing}"


def covers(path, rel):
    """Whether the notice's ``path`` (a file, ``folder/`` or ``name.*``) covers the file ``rel``."""
    if path.endswith("/"):
        return rel.startswith(path)
    if path.endswith(".*"):
        return rel.startswith(path[:-1])
    return rel == path
