"""What every report page shares: the jinja2 environment, atomic writes, page file names, the stamp."""

from __future__ import annotations

import datetime
import re
from pathlib import Path

from jinja2 import Environment, FileSystemLoader, select_autoescape
from markupsafe import Markup, escape

__all__ = ["ENV", "page_file", "stamp"]

ENV = Environment(loader=FileSystemLoader(Path(__file__).with_name("templates")),
                  autoescape=select_autoescape(["html", "j2"]))


def _wbr(name) -> Markup:
    """An identifier with a line-break opportunity after each underscore (``body_acc_rms``)."""
    return Markup(str(escape(name)).replace("_", "_<wbr>"))


ENV.filters["wbr"] = _wbr


def page_file(name: str) -> str:
    """A design's page file name: its name with anything but letters, digits, ``-``, ``_`` and ``.`` as ``_``.

    >>> page_file("my lqr/2")
    'my_lqr_2.html'
    """
    return re.sub(r"[^A-Za-z0-9._-]", "_", name).lstrip(".") + ".html"


def stamp() -> str:
    return datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
