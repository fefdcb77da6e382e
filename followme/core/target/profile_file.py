"""Reading a profile file defensively: what :meth:`TargetModel.load` reads, checked per member.

A profile is an ``.npz`` (numpy zip) written by :meth:`followme.core.target.model.TargetModel.save`.
The file may be anything a user (or a disk) hands over, so before numpy touches it: a regular file
(a FIFO would block ``open`` forever, a directory or device is not a profile) of at most
:data:`MAX_PROFILE_BYTES`; then an NpzFile (a ``.npy`` gives one array), no pickles, every member
unpacking to at most :data:`MAX_PROFILE_BYTES` (a zip bomb would fill the memory), and each member
of the dtype kind and shape it must have. :class:`NotAProfile` and :class:`InvalidField` say what
is wrong; numpy's, zipfile's and zlib's own errors pass through (the caller turns every one of them
into a ProfileError).
"""
import os
import stat
from typing import Dict, Sequence

import numpy as np

#: The largest profile file, and the largest unpacked member, read (a 2048-d profile: about 20 kB).
MAX_PROFILE_BYTES = 16 * 2 ** 20
#: numpy dtype kinds of each member (any other member: a number); mu and sigma are vectors.
FIELD_KINDS = {"format_version": "iu", "dim": "iu", "n_calibration": "iu", "n_threshold": "iu",
               "extractor_name": "U", "mu": "f", "sigma": "f", "metric": "U", "views": "f"}
VECTOR_FIELDS = ("mu", "sigma", "views")
NUMBER_KINDS = "iuf"


class NotAProfile(ValueError):
    """The file is not a followme profile (its message reads after "profile '<path>' ")."""


class InvalidField(ValueError):
    """A member of the profile has the wrong dtype kind, shape or value."""


def read_profile_file(path: str, keys: Sequence[str],
                      optional: Sequence[str] = ()) -> Dict[str, object]:
    """The members ``keys`` of the profile at ``path``: mu / sigma as float64 vectors, the
    others as Python scalars (see the module docstring for what is refused); of ``optional``,
    those present."""
    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):
        raise NotAProfile("is not a regular file")
    if info.st_size > MAX_PROFILE_BYTES:
        raise NotAProfile(f"is {info.st_size} bytes; a profile is at most {MAX_PROFILE_BYTES}")
    loaded = np.load(path, allow_pickle=False)
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise NotAProfile(f"holds one {type(loaded).__name__}, not the arrays of a profile (.npz): "
                          "not a followme profile")
    with loaded as data:
        missing = [key for key in keys if key not in data.files]
        if missing:
            raise NotAProfile(f"lacks {', '.join(missing)}")
        for member in data.zip.infolist():
            if member.file_size > MAX_PROFILE_BYTES:
                raise NotAProfile(f"has a member {member.filename!r} that unpacks to "
                                  f"{member.file_size} bytes: corrupt or not a followme profile")
        return {key: _field(key, data[key])
                for key in list(keys) + [k for k in optional if k in data.files]}


def _field(key: str, value: np.ndarray):
    """One member checked for its dtype kind and shape: a float vector, or a Python scalar."""
    kinds = FIELD_KINDS.get(key, NUMBER_KINDS)
    if not isinstance(value, np.ndarray) or value.dtype.kind not in kinds:
        raise InvalidField(f"{key} must be of dtype kind {kinds!r}, "
                           f"got {getattr(value, 'dtype', type(value))}")
    if key in VECTOR_FIELDS:
        if value.ndim != 1:
            raise InvalidField(f"{key} must be a vector, got shape {value.shape}")
        return value.astype(np.float64)
    if value.ndim != 0:
        raise InvalidField(f"{key} must be a scalar, got shape {value.shape}")
    item = value.item()
    if key in ("n_calibration", "n_threshold") and item < 0:
        raise InvalidField(f"{key} must be >= 0, got {item}")
    return item
