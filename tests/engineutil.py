"""Which engines beyond the PyPI wheel the suite must find.

``make test`` builds or installs the engines named in ``PYHIDEM_ENGINES``
(default: ``wheel openmpi liggghts``) and passes the extra ones to pytest as
``PYHIDEM_REQUIRE_ENGINES=openmpi,liggghts``. A test that needs an engine
named there *fails* when it is missing; without the variable (a plain
``pytest``, or ``make test PYHIDEM_ENGINES=wheel``) it is skipped.
"""

from __future__ import annotations

import os

import pytest

KNOWN = ("openmpi", "liggghts")


def required_engines() -> set[str]:
    """Engines named in ``PYHIDEM_REQUIRE_ENGINES`` (comma or space separated)."""
    raw = os.environ.get("PYHIDEM_REQUIRE_ENGINES", "")
    names = {s.strip() for s in raw.replace(",", " ").split() if s.strip()}
    unknown = names - set(KNOWN)
    if unknown:
        raise ValueError(f"PYHIDEM_REQUIRE_ENGINES: unknown engine(s) {sorted(unknown)}; known: {list(KNOWN)}")
    return names


def need(engine: str, missing: str | None) -> None:
    """Call at the start of a test (or from a fixture): nothing when the engine
    is there (``missing`` None); else fail when it is required, skip when not."""
    if missing is None:
        return
    if engine in required_engines():
        pytest.fail(
            f"{missing} -- but PYHIDEM_REQUIRE_ENGINES requires {engine} "
            f"(`make test` builds it; opt out with make test PYHIDEM_ENGINES=wheel)",
            pytrace=False,
        )
    pytest.skip(missing)
