"""The external data sets the offline tools read, and where they are on this machine.

The repository ships only what its licenses allow (data/, test/data/). Every other input of the
training, evaluation and benchmark tools is listed in ``data/external_data.json``: its license,
where it comes from (a public repository at a pinned commit and the paths taken from it), its file
count and a content checksum. :mod:`followme.tools.fetch_data` (``make data``) puts each set in
:func:`data_root` (``$FOLLOWME_DATA``, default ``~/.cache/followme/data``), from a local mirror
(``$FOLLOWME_MIRROR``) or from its source, and checks it.

The checksum of a set is the SHA-256 of its ``sha256sum``-style listing: one line
``<sha256 of the file>  <path relative to the set>`` per file, sorted by path (byte order)::

    (cd SET && find . -type f | sed 's|^\\./||' | LC_ALL=C sort | xargs sha256sum) | sha256sum
"""
import hashlib
import json
import os
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from followme.package_data import share_path

MANIFEST = "data/external_data.json"
DATA_ENV = "FOLLOWME_DATA"
MIRROR_ENV = "FOLLOWME_MIRROR"


@dataclass(frozen=True)
class DataSet:
    """One external data set: where it comes from and what it must hash to."""

    name: str
    license: str
    mirror_path: str                 # relative to $FOLLOWME_MIRROR
    repository: str                  # owner/name on GitHub
    commit: str
    paths: Tuple[Tuple[str, str], ...]   # (path in the repository, path in the set; "" = its root)
    files: int
    sha256: str
    used_by: str
    from_source: bool = True          # False: the mirror's copy was derived (re-encoded, sorted)
    # the source archive's URL; "" = GitHub's for repository@commit
    archive: str = ""

    @property
    def archive_url(self) -> str:
        """The source archive at the pinned commit (its files, not its bytes, are checked)."""
        return self.archive or f"https://github.com/{self.repository}/archive/{self.commit}.tar.gz"


def load_manifest(path: Optional[str] = None) -> Dict[str, DataSet]:
    """The data sets of ``data/external_data.json`` (or ``path``) by name."""
    with open(path or share_path(MANIFEST)) as stream:
        raw = json.load(stream)
    sets = {}
    for name, entry in raw["sets"].items():
        entry = dict(entry)
        entry["paths"] = tuple((src, dst) for src, dst in entry["paths"])
        sets[name] = DataSet(name=name, **entry)
    return sets


def data_root() -> str:
    """Where fetched sets live: ``$FOLLOWME_DATA``, else ``~/.cache/followme/data``."""
    return os.path.abspath(os.path.expanduser(
        os.environ.get(DATA_ENV) or os.path.join("~", ".cache", "followme", "data")))


def data_path(name: str) -> str:
    """The folder of the set ``name`` under :func:`data_root` (whether fetched or not)."""
    return os.path.join(data_root(), name)


def fetched(name: str) -> Optional[str]:
    """The folder of the set ``name`` when ``make data`` put it there (its stamp exists),
    else None."""
    folder = data_path(name)
    return folder if os.path.isfile(os.path.join(folder, ".fetched")) else None


def tree_checksum(folder: str) -> Tuple[int, str]:
    """(file count, checksum) of ``folder`` as the module docstring defines it; dot files at its
    top (the fetch stamp) do not count."""
    listing = []
    for root, dirs, names in os.walk(folder):
        dirs.sort()
        for name in names:
            path = os.path.join(root, name)
            rel = os.path.relpath(path, folder).replace(os.sep, "/")
            if root == folder and name.startswith("."):
                continue
            digest = hashlib.sha256()
            with open(path, "rb") as stream:
                for chunk in iter(lambda: stream.read(1 << 20), b""):
                    digest.update(chunk)
            listing.append((rel.encode(), f"{digest.hexdigest()}  {rel}\n"))
    listing.sort()
    whole = hashlib.sha256("".join(line for _, line in listing).encode())
    return len(listing), whole.hexdigest()
