"""Griffe extension for the API pages: keep the docstrings' units literal.

The docstrings write a quantity's unit in brackets after it, ``i in [0, pi] [rad]``. In
Markdown two bracket groups in a row are a reference link (``[text] [label]``), which the
cross-reference plugin then tries to resolve as an object name. This extension escapes the
second bracket of such a pair (outside code spans) when the docstrings are loaded, so the
text renders as written; the library's docstrings are not changed.
"""

from __future__ import annotations

import re

import griffe

_PAIR = re.compile(r"\]([ \t]?)\[")
_CODE = re.compile(r"(``.*?``|`[^`]*`)", re.S)


def escape_unit_brackets(text: str) -> str:
    """``text`` with every ``] [`` outside code spans written ``] \\[``."""
    parts = _CODE.split(text)
    return "".join(part if i % 2 else _PAIR.sub(r"]\1\\[", part)
                   for i, part in enumerate(parts))


class UnitBrackets(griffe.Extension):
    """Escape ``] [`` in every docstring as it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = escape_unit_brackets(obj.docstring.value)
