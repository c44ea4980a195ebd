"""The Jinja2 environment of the HTML pages: templates, CSS and script under ``templates/``.

Autoescape is on for every template and every value printed passes through
:func:`harness.report.sanitize.clean` first (the environment's ``finalize``), so student text
is escaped and free of control characters wherever a template puts it; the only values not
escaped are the package's own CSS files (:func:`asset`), which are markup by design. Undefined
names raise (``StrictUndefined``) rather than print as nothing.
"""

from __future__ import annotations

from functools import cache
from typing import Any

from jinja2 import Environment, PackageLoader, StrictUndefined
from markupsafe import Markup

from harness.report.sanitize import clean


def _finalize(value: object) -> object:
    if isinstance(value, Markup):
        return value
    return clean(value)  # None prints as nothing, as it always did


@cache
def environment() -> Environment:
    env = Environment(
        loader=PackageLoader("harness.report", "templates"),
        autoescape=True,
        undefined=StrictUndefined,
        finalize=_finalize,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.globals["asset"] = asset
    return env


def asset_text(name: str) -> str:
    """A packaged file under ``templates/`` as text (a stylesheet, the sort script)."""
    env = environment()
    return env.loader.get_source(env, name)[0]  # type: ignore[union-attr]


def asset(name: str) -> Markup:
    """A packaged stylesheet for a page's <style> element: the package's own text, not escaped."""
    return Markup(asset_text(name))


def render(template: str, **view: Any) -> str:
    """A page from its template and plain view data (strings, numbers, dataclasses of them)."""
    from harness import __version__

    return environment().get_template(template).render(version=__version__, **view)
