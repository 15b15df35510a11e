"""Filling the input-deck templates of ``decks/``.

Templates are plain LAMMPS inputs with ``@name@`` placeholders (LAMMPS's own
``${name}`` and ``$(expr)`` stay untouched). :func:`render` refuses a template
with a placeholder left unfilled or a value that the template does not use, so a
typo cannot silently produce a wrong deck.
"""
from __future__ import annotations

import re
from pathlib import Path

__all__ = ["DECKS_DIR", "render", "template_names"]

_HERE = Path(__file__).resolve().parent
# decks/ of the source tree; the wheel ships a copy inside the package
DECKS_DIR = (_HERE.parent / "decks") if (_HERE.parent / "decks").is_dir() else (_HERE / "decks")
_PLACEHOLDER = re.compile(r"@([A-Za-z_][A-Za-z0-9_]*)@")


def template_names() -> list[str]:
    return sorted(p.stem for p in DECKS_DIR.glob("*.lammps"))


def _fmt(value) -> str:
    if isinstance(value, float):
        return repr(value) if abs(value) >= 1e-3 or value == 0.0 else f"{value:.12g}"
    return str(value)


def render(name: str, **values) -> str:
    """The template ``decks/<name>.lammps`` with every ``@key@`` replaced."""
    path = DECKS_DIR / f"{name}.lammps"
    if not path.exists():
        raise FileNotFoundError(f"no deck template {name!r} in {DECKS_DIR} (have: {template_names()})")
    text = path.read_text()
    wanted = set(_PLACEHOLDER.findall(text))
    missing = wanted - set(values)
    unused = set(values) - wanted
    if missing:
        raise KeyError(f"deck template {name!r} needs values for {sorted(missing)}")
    if unused:
        raise KeyError(f"deck template {name!r} has no placeholder for {sorted(unused)}")
    return _PLACEHOLDER.sub(lambda m: _fmt(values[m.group(1)]), text)
