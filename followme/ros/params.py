"""Reading a node's private parameters from a declared table: type, range and choices per ``~name``.

The one parameter convention of followme: each node module declares its parameters once, as a
tuple of :class:`Param` (name, default, kind, limits, one line of doc), and reads them all at start
with :func:`read_params`. That table is the single source of defaults; config/*.yaml only
overrides (``test_params_tables`` checks that every key there is declared, and that each
dynamic_reconfigure .cfg agrees with the table's defaults and limits). A wrong type, an
out-of-range value or an unknown choice is a ValueError naming the parameter -- never a silent
clamp -- which :func:`followme.ros.node_start.start_node` turns into one FATAL line and exit 2.
"""
import math
from dataclasses import dataclass
from typing import Any, Dict, Iterable, Optional, Sequence

import rospy

_KIND_NAMES = {float: "a number", int: "an integer", bool: "a boolean (true / false)",
               str: "a string", dict: "a dict", list: "a list"}


@dataclass(frozen=True)
class Param:
    """One declared ``~name``: its default, type and limits, and what it means
    (for README / --help)."""

    name: str
    default: Any
    kind: type = float
    doc: str = ""
    low: Optional[float] = None
    high: Optional[float] = None
    positive: bool = False
    choices: Optional[Sequence[Any]] = None
    #: a str that may be empty (a topic or path that is optional)
    allow_empty: bool = False

    def check(self, value):
        """``value`` as :attr:`kind` within the limits; ValueError naming ``~name`` otherwise."""
        value = _coerce(self.name, value, self.kind)
        if self.kind is str and not value and not self.allow_empty:
            raise ValueError(f"~{self.name} must not be empty")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"~{self.name} must be one of {', '.join(map(repr, self.choices))}, "
                             f"got {value!r}")
        if self.positive and not value > 0:
            raise ValueError(f"~{self.name} must be > 0, got {value!r}")
        if self.low is not None and value < self.low or self.high is not None and value > self.high:
            low = "-inf" if self.low is None else self.low
            high = "inf" if self.high is None else self.high
            raise ValueError(f"~{self.name} must be in [{low}, {high}], got {value!r}")
        return value


def _coerce(name, value, kind):
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(value, bool) and kind is not bool or not isinstance(value, kind):
        raise ValueError(f"~{name} must be {_KIND_NAMES.get(kind, kind.__name__)}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ValueError(f"~{name} must be finite, got {value!r}")
    return value


def read_params(table: Iterable[Param]) -> Dict[str, Any]:
    """Every parameter of ``table`` from the node's private namespace (its default when unset)."""
    return {p.name: p.check(rospy.get_param("~" + p.name, p.default)) for p in table}


def private_param(name, default, kind=float, low=None, high=None, positive=False, choices=None):
    """One ``~name`` checked like a :class:`Param` (for the few values read outside a table)."""
    return Param(name, default, kind, low=low, high=high, positive=positive, choices=choices).check(
        rospy.get_param("~" + name, default))


def param_table_doc(table: Iterable[Param]) -> str:
    """The table as Markdown rows (name | type | default | range | meaning), for README / docs."""
    rows = ["| parameter | type | default | allowed | meaning |", "|---|---|---|---|---|"]
    for p in table:
        allowed = (", ".join(map(str, p.choices)) if p.choices is not None else
                   "> 0" if p.positive else
                   f"[{'-inf' if p.low is None else p.low}, {'inf' if p.high is None else p.high}]"
                   if p.low is not None or p.high is not None else "")
        rows.append(f"| `~{p.name}` | {p.kind.__name__} | `{p.default!r}` | {allowed} | {p.doc} |")
    return "\n".join(rows)
