"""Render math as MathML at build time (docutils' LaTeX converter), with no JavaScript.

The pages then need no MathJax download: they show their equations offline, in any
browser with MathML Core (Chromium 109+, Firefox, Safari). A formula the converter
cannot read is a build warning (an error under ``-W``), naming the formula.
"""

from __future__ import annotations

from docutils import nodes
from docutils.utils.math import latex2mathml
from sphinx.util import logging

logger = logging.getLogger(__name__)


def _convert(self, latex: str, block: bool, node) -> str:
    try:
        return latex2mathml.tex2mathml(latex, as_block=block)
    except Exception as exc:  # the converter raises SyntaxError and friends
        logger.warning("cannot convert math %r to MathML: %s", latex, exc, location=node)
        return f"<code>{self.encode(latex)}</code>"


def visit_math(self, node: nodes.Element) -> None:
    self.body.append(f'<span class="math">{_convert(self, node.astext(), False, node)}</span>')
    raise nodes.SkipNode


def visit_displaymath(self, node: nodes.Element) -> None:
    parts = [node.astext()] if node.get("nowrap") else node.astext().split("\n\n")
    self.body.append(self.starttag(node, "div", CLASS="math notranslate nohighlight"))
    if node.get("number"):
        number = self.builder.env.get_domain("math").get_equation_number_for(node["label"])
        self.body.append(f'<span class="eqno">({number})</span>')
    for part in parts:
        if part.strip():
            mathml = _convert(self, part.strip(), True, node)
            self.body.append(f'<div class="math-line">{mathml}</div>')
    self.body.append("</div>\n")
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer(
        "mathml", inline_renderers=(visit_math, None), block_renderers=(visit_displaymath, None)
    )
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
