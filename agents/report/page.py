"""The report as one self-contained HTML file: templates with data, style and script inlined.

The page's markup, style and script are package data files (``templates/report.html``,
``report.css``, ``report.js``); :func:`render_page` fills the template's markers with them, the
palette of :mod:`armbox_gym.render.style` as CSS variables, the scene's SVG and the payload as
JSON. Nothing is fetched when the page opens: it works from ``file://`` and from any server.
"""

from __future__ import annotations

import json
import re
from html import escape
from importlib.resources import files
from typing import Any

from armbox_gym.render import style

__all__ = ["css_palette", "render_page", "template"]

_MARKERS = ("/*@palette*/", "/*@css*/", "/*@js*/", "@data@", "<!--@scene-->", "@title@")


def template(name: str) -> str:
    """A template file of the report (``report.html``, ``report.css``, ``report.js``)."""
    return (files("agents.report") / "templates" / name).read_text(encoding="utf-8")


def css_palette() -> str:
    """The palette of :mod:`armbox_gym.render.style` as CSS: custom properties on ``:root``.

    Plus one class per outcome, ``.o-<outcome>``, whose background and fill are its colour.
    """
    colours = {
        "wall": style.WALL,
        "field": style.FIELD,
        "pole": style.POLE,
        "target": style.TARGET,
        "gate": style.GATE,
        "arm": style.ARM,
        "oa-point": style.OA_POINT,
        "path": style.PATH,
        "text": style.TEXT,
        "muted": style.MUTED_TEXT,
        "frame": style.FRAME,
        "span": style.SPAN,
        "mean-line": style.MEAN_LINE,
        **{f"outcome-{o.value}": c for o, c in style.OUTCOME_COLORS.items()},
    }
    outcomes = "".join(
        f".o-{o.value}{{background:var(--outcome-{o.value});fill:var(--outcome-{o.value})}}"
        for o in style.OUTCOME_COLORS
    )
    return ":root{" + "".join(f"--{k}:{v};" for k, v in colours.items()) + "}" + outcomes


def _json_in_script(payload: Any) -> str:
    """The payload as JSON that is safe inside ``<script type="application/json">``."""
    text = json.dumps(payload, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c")  # no "</script>" or "<!--" can end the element


def render_page(payload: dict[str, Any], scene_svg: str, title: str) -> str:
    """The report's HTML: template, palette, style, script, scene SVG and data in one string.

    Args:
        payload: :func:`~agents.report.payload.report_payload`'s dict.
        scene_svg: :func:`~agents.report.scene_svg.scene_svg`'s markup.
        title: the page title (plain text).
    """
    page = template("report.html")
    missing = [m for m in _MARKERS if m not in page]
    if missing:  # pragma: no cover - a broken template is a packaging bug
        raise RuntimeError(f"report.html lacks the markers {missing}")
    fill = {
        "@title@": escape(title),
        "<!--@scene-->": scene_svg,
        "/*@palette*/": css_palette(),
        "/*@css*/": template("report.css"),
        "/*@js*/": template("report.js"),
        "@data@": _json_in_script(payload),
    }
    # One pass: text put in is never searched for markers again.
    return re.sub("|".join(re.escape(m) for m in _MARKERS), lambda m: fill[m.group(0)], page)
