"""rinohtype's mapping of :class:`hazardval.book.pdf.paper_equation` (imported by the rinoh builder only).

rinohtype maps each docutils node to a flowable through subclasses of its
``DocutilsBodyNode`` named after the node; this module adds the one for the book's
display equations, which carry the paper's equation number (or none) instead of
rinohtype's own running number.
"""

from __future__ import annotations

from rinoh.flowable import LabeledFlowable
from rinoh.frontend.rst import DocutilsBodyNode
from rinoh.math import DisplayEquation, Equation
from rinoh.paragraph import Paragraph
from rinoh.text import Tab


class PaperDisplayEquation(DisplayEquation):
    """A display equation labelled ``(N)`` with the paper's number, or unlabelled."""

    def __init__(self, latex_equation, number=None, id=None, style=None, parent=None, source=None):
        paragraph = Paragraph(Tab() + Equation(latex_equation, inline=False))
        label = Paragraph(f"({number})" if number else "")
        LabeledFlowable.__init__(self, label, paragraph, id=id, style=style, parent=parent)


class Paper_Equation(DocutilsBodyNode):
    """The rinohtype flowable of a ``paper_equation`` node."""

    style = "math"

    @property
    def _ids(self):
        return list(self.get("ids"))

    def build_flowable(self):
        return PaperDisplayEquation(self.get("latex"), number=self.get("number"))
