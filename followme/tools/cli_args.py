"""Argument types shared by the command-line tools (scripts/evaluate_*, benchmark_perception)."""
import argparse
import ast
from typing import Tuple


def key_value(text: str) -> Tuple[str, object]:
    """``key=value`` -> (key, value), the value read as a Python literal when it is one.

    For ``--param`` options that pass backend parameters: ``--param working_width=1920``,
    ``--param input_size=(256,128)``, ``--param device=cpu``.
    """
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"wants key=value, got {text!r}")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value
