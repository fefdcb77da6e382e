"""``scripts/fetch_data`` (``make data``): put the external data sets where the tools find them.

    scripts/fetch_data [NAME ...] [--list] [--mirror DIR] [--dest DIR] [--force]

Each set of ``data/external_data.json`` (:mod:`followme.tools.external_data`) is copied from a
local mirror when ``--mirror`` or ``$FOLLOWME_MIRROR`` names one (the mirror holds the set at its
``mirror_path``), else downloaded from its source: the GitHub archive of the pinned commit, of
which only the set's paths are kept. Either way the files are checked against the manifest's file
count and content checksum before the set is moved into place (``--dest``, ``$FOLLOWME_DATA``,
default ``~/.cache/followme/data``), so a partial or altered copy never counts as fetched. A set
already there with its stamp is left alone (``--force`` fetches it again). Exit status: 0 when every
named set is in place, 1 when one could not be fetched (each failure is one line naming the set).
"""
import argparse
import os
import shutil
import sys
import tarfile
import tempfile
import urllib.request
from typing import Optional, Sequence

from followme.tools.external_data import (
    DATA_ENV,
    MIRROR_ENV,
    DataSet,
    data_root,
    load_manifest,
    tree_checksum,
)

STAMP = ".fetched"
DOWNLOAD_TIMEOUT_S = 60.0


class FetchError(RuntimeError):
    """A set could not be fetched or did not match its checksum."""


def verify(data_set: DataSet, folder: str) -> None:
    """Raise FetchError unless ``folder`` holds exactly the set's files (count and checksum)."""
    count, checksum = tree_checksum(folder)
    if count != data_set.files or checksum != data_set.sha256:
        raise FetchError(f"{data_set.name}: {count} files with checksum {checksum[:12]}..., "
                         f"expected {data_set.files} files with {data_set.sha256[:12]}...")


def _from_mirror(data_set: DataSet, mirror: str, staging: str) -> None:
    source = os.path.join(mirror, data_set.mirror_path)
    if not os.path.isdir(source):
        raise FetchError(f"{data_set.name}: the mirror has no {source}")
    shutil.copytree(source, staging)


def _from_source(data_set: DataSet, staging: str) -> None:
    if not data_set.from_source:
        raise FetchError(f"{data_set.name}: the mirror's copy was derived from "
                         f"{data_set.repository} (see its license / README); "
                         f"fetch it from a mirror (--mirror or ${MIRROR_ENV})")
    with tempfile.TemporaryDirectory() as scratch:
        archive = os.path.join(scratch, "source.tar.gz")
        try:
            with urllib.request.urlopen(data_set.archive_url,
                                        timeout=DOWNLOAD_TIMEOUT_S) as response, \
                    open(archive, "wb") as out:
                shutil.copyfileobj(response, out)
        except OSError as exc:
            raise FetchError(f"{data_set.name}: cannot download {data_set.archive_url}: "
                             f"{exc}") from None
        with tarfile.open(archive) as tar:
            members = tar.getmembers()
            top = members[0].name.split("/")[0] if members else ""
            for src, dst in data_set.paths:
                prefix = f"{top}/{src}".rstrip("/")
                for member in members:
                    inside = member.name == prefix or member.name.startswith(prefix + "/")
                    if not member.isfile() or not inside:
                        continue
                    rel = os.path.relpath(member.name, prefix) if member.name != prefix else \
                        os.path.basename(prefix)
                    target = os.path.normpath(os.path.join(staging, dst, rel))
                    if not target.startswith(os.path.abspath(staging) + os.sep):
                        raise FetchError(f"{data_set.name}: archive member {member.name} "
                                         f"leaves the set")
                    os.makedirs(os.path.dirname(target), exist_ok=True)
                    with tar.extractfile(member) as stream, open(target, "wb") as out:
                        shutil.copyfileobj(stream, out)
    if not os.path.isdir(staging):
        raise FetchError(f"{data_set.name}: {data_set.archive_url} has none of "
                         f"{dict(data_set.paths)}")


def fetch(data_set: DataSet, dest: str, mirror: Optional[str] = None, force: bool = False) -> str:
    """Put ``data_set`` in ``dest/<name>`` (from ``mirror`` or its source), checked; returns how."""
    final = os.path.join(dest, data_set.name)
    if not force and os.path.isfile(os.path.join(final, STAMP)):
        return "already there"
    os.makedirs(dest, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=dest, prefix=f".{data_set.name}-") as scratch:
        staging = os.path.join(scratch, data_set.name)
        if mirror:
            _from_mirror(data_set, mirror, staging)
        else:
            _from_source(data_set, staging)
        verify(data_set, staging)
        with open(os.path.join(staging, STAMP), "w") as stamp:
            stamp.write(f"{data_set.sha256}\n")
        for root, _dirs, _files in os.walk(staging):       # a read-only mirror's modes came along
            os.chmod(root, 0o755)
        if os.path.exists(final):
            shutil.rmtree(final)
        os.replace(staging, final)
    return f"from the mirror {mirror}" if mirror else f"from {data_set.archive_url}"


def main(argv: Optional[Sequence[str]] = None) -> int:
    sets = load_manifest()
    parser = argparse.ArgumentParser(prog="fetch_data", description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"sets to fetch (default: all: {', '.join(sets)})")
    parser.add_argument("--list", action="store_true",
                        help="list the sets, their licenses and where they are")
    parser.add_argument("--mirror", default=os.environ.get(MIRROR_ENV),
                        help=f"a local mirror (default ${MIRROR_ENV}); "
                             f"without one, each set's source")
    parser.add_argument("--dest", default=None,
                        help=f"where the sets go (default ${DATA_ENV} or ~/.cache/followme/data)")
    parser.add_argument("--force", action="store_true",
                        help="fetch again even where a set is in place")
    args = parser.parse_args(argv)
    dest = os.path.abspath(args.dest) if args.dest else data_root()
    unknown = [n for n in args.names if n not in sets]
    if unknown:
        parser.error(f"unknown set(s) {', '.join(unknown)}; known: {', '.join(sets)}")
    chosen = [sets[n] for n in (args.names or sets)]
    if args.list:
        for s in chosen:
            there = os.path.isfile(os.path.join(dest, s.name, STAMP))
            print(f"{s.name:28s} {s.files:5d} files  {'fetched' if there else 'absent ':8s} "
                  f"{s.license}; used by {s.used_by}")
        return 0
    failed = 0
    for s in chosen:
        try:
            how = fetch(s, dest, args.mirror, args.force)
            print(f"fetch_data: {s.name}: {how} -> {os.path.join(dest, s.name)}")
        except (FetchError, OSError) as exc:
            failed += 1
            print(f"fetch_data: {exc}" if isinstance(exc, FetchError)
                  else f"fetch_data: {s.name}: {exc}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
