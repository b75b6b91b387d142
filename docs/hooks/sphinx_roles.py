"""A griffe extension for the API reference: the docstrings' Sphinx roles become links.

The package's docstrings cross-reference in reStructuredText form (:class:`~scribbler_aio.robot.Robot`,
:meth:`close`), which also reads well in ``help()``. Markdown has no such roles, so each one is turned
into an mkdocs-autorefs reference to the object it names, resolved from the docstring's own scope
outwards; a name the reference does not render stays code without a link (never a broken link).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj):`(~?)([\w.]+)(\(\))?`")


class SphinxRoles(griffe.Extension):
    """Rewrite ``:role:`target``` in every docstring into an optional autorefs cross-reference."""

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if obj.docstring is None or ":`" not in obj.docstring.value:
            return
        docstring = obj.docstring

        def link(match: re.Match[str]) -> str:
            short, target, call = match.group(1), match.group(2), match.group(3) or ""
            title = (target.rsplit(".", 1)[-1] if short else target) + call
            identifier = _resolve(obj, target, loader)
            return f'<autoref identifier="{identifier}" optional><code>{title}</code></autoref>'

        docstring.value = ROLE.sub(link, docstring.value)


def _resolve(scope: griffe.Object, target: str, loader: griffe.GriffeLoader) -> str:
    """The canonical path of ``target`` as seen from ``scope``: its members, its parents', then absolute."""
    candidates = []
    here: griffe.Object | None = scope
    while here is not None:
        candidates.append(f"{here.path}.{target}")
        here = here.parent
    candidates.append(target)
    for path in candidates:
        try:
            found = loader.modules_collection[path]
            return str(found.canonical_path if not found.is_alias else found.final_target.path)
        except Exception:  # not there, or an alias to something outside the package
            continue
    return target
