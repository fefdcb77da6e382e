"""followme.tools.fetch_data: external data sets from a mirror or a source archive, checked."""
import dataclasses
import io
import os
import tarfile

import pytest

from followme.tools import external_data, fetch_data
from followme.tools.external_data import DataSet, load_manifest, tree_checksum
from followme.tools.fetch_data import FetchError, fetch


def make_set(tmp_path, files):
    """A mirror holding one set at sets/demo, and the DataSet that describes it."""
    root = tmp_path / "mirror" / "sets" / "demo"
    for rel, content in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(content)
    count, checksum = tree_checksum(str(root))
    return DataSet(name="demo", license="test", mirror_path="sets/demo", repository="someone/demo",
                   commit="0" * 40, paths=(("data/demo", ""),), files=count, sha256=checksum,
                   used_by="this test")


FILES = {"a.txt": b"alpha\n", "sub/b.bin": bytes(range(256)), "sub/deeper/c.csv": b"1,2,3\n"}


def test_the_checksum_is_sha256sum_of_the_sorted_listing(tmp_path):
    data_set = make_set(tmp_path, FILES)
    import hashlib
    listing = "".join(f"{hashlib.sha256(FILES[rel]).hexdigest()}  {rel}\n" for rel in sorted(FILES))
    assert data_set.sha256 == hashlib.sha256(listing.encode()).hexdigest()
    assert data_set.files == 3


def test_a_set_comes_from_the_mirror_once_and_is_stamped(tmp_path):
    data_set = make_set(tmp_path, FILES)
    dest = tmp_path / "data"
    how = fetch(data_set, str(dest), mirror=str(tmp_path / "mirror"))
    assert how.startswith("from the mirror")
    assert (dest / "demo" / "sub" / "deeper" / "c.csv").read_bytes() == b"1,2,3\n"
    assert (dest / "demo" / ".fetched").is_file()
    # the stamp does not count
    assert tree_checksum(str(dest / "demo")) == (data_set.files, data_set.sha256)
    assert fetch(data_set, str(dest), mirror=str(tmp_path / "mirror")) == "already there"
    assert sorted(os.listdir(dest)) == ["demo"]   # no staging left behind


def test_an_altered_mirror_is_refused_and_nothing_is_put_in_place(tmp_path):
    data_set = make_set(tmp_path, FILES)
    (tmp_path / "mirror" / "sets" / "demo" / "a.txt").write_bytes(b"alpha, changed\n")
    dest = tmp_path / "data"
    with pytest.raises(FetchError, match="demo: 3 files with checksum .* expected 3 files"):
        fetch(data_set, str(dest), mirror=str(tmp_path / "mirror"))
    assert os.listdir(dest) == []
    with pytest.raises(FetchError, match="the mirror has no"):
        fetch(data_set, str(dest), mirror=str(tmp_path / "elsewhere"))


def test_a_set_comes_from_its_source_archive_with_only_its_paths(tmp_path):
    data_set = make_set(tmp_path, FILES)
    archive = tmp_path / "source.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        def add(name, content):
            info = tarfile.TarInfo(name)
            info.size = len(content)
            tar.addfile(info, io.BytesIO(content))
        for rel, content in FILES.items():
            add(f"demo-{'0' * 40}/data/demo/{rel}", content)
        add(f"demo-{'0' * 40}/README.md", b"not part of the set\n")
    data_set = dataclasses.replace(data_set, archive=archive.as_uri())
    dest = tmp_path / "data"
    assert fetch(data_set, str(dest)) == f"from {archive.as_uri()}"
    assert tree_checksum(str(dest / "demo")) == (3, data_set.sha256)
    derived = dataclasses.replace(data_set, name="derived", from_source=False)
    with pytest.raises(FetchError, match="derived: the mirror's copy was derived"):
        fetch(derived, str(dest))
    unreachable = dataclasses.replace(data_set, name="gone",
                                      archive=(tmp_path / "no.tar.gz").as_uri())
    with pytest.raises(FetchError, match="gone: cannot download"):
        fetch(unreachable, str(dest))


def test_the_cli_fetches_named_sets_and_fails_on_a_bad_one(tmp_path, monkeypatch, capsys):
    data_set = make_set(tmp_path, FILES)
    bad = dataclasses.replace(data_set, name="bad", sha256="0" * 64)
    monkeypatch.setattr(fetch_data, "load_manifest", lambda: {"demo": data_set, "bad": bad})
    dest = str(tmp_path / "data")
    mirror = str(tmp_path / "mirror")
    assert fetch_data.main(["demo", "--mirror", mirror, "--dest", dest]) == 0
    assert fetch_data.main(["demo", "bad", "--mirror", mirror, "--dest", dest]) == 1
    err = capsys.readouterr().err
    assert "fetch_data: bad: 3 files" in err
    fetch_data.main(["--list", "--dest", dest])
    out = capsys.readouterr().out
    assert "demo" in out and "fetched" in out and "absent" in out


def test_the_shipped_manifest_names_a_source_license_and_checksum_for_every_set():
    sets = load_manifest()
    assert {"mot17-mini", "leg_tracker", "viper", "prid2011_single_shot"} <= set(sets)
    for data_set in sets.values():
        assert data_set.license and data_set.used_by and data_set.files > 0
        assert len(data_set.sha256) == 64 and data_set.paths
        assert data_set.archive_url.startswith("https://github.com/" + data_set.repository)


@pytest.mark.skipif(not os.environ.get(external_data.MIRROR_ENV),
                    reason="no $FOLLOWME_MIRROR on this machine")
def test_the_mirror_holds_every_set_of_the_manifest_unchanged():
    """CI has the workplace's mirror: each set there hashes to what the manifest says."""
    mirror = os.environ[external_data.MIRROR_ENV]
    for data_set in load_manifest().values():
        folder = os.path.join(mirror, data_set.mirror_path)
        assert tree_checksum(folder) == (data_set.files, data_set.sha256), data_set.name
