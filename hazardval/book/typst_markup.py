"""The book's text in Typst markup: LaTeX math, MyST inline markup and Markdown blocks.

The PDF supplement (:mod:`hazardval.book.pdf`) is a generated Typst source. This module
turns the book's own text into it:

- :func:`latex_math` converts the LaTeX subset the book's equations use (Greek letters,
  sub- and superscripts, ``\\frac``, ``\\mathrm``/``\\mathcal``/``\\mathbb``, ``\\sum``,
  ``\\prod``, ``\\operatorname*{arg\\,max}_{...}`` with its subscript under the operator,
  ``\\text``, spacing, sized delimiters) into Typst math; an unknown command raises
  :class:`UnsupportedMath`, so nothing is silently dropped;
- :func:`inline` converts MyST inline markup (``**bold**``, ``*italic*``, ```code```,
  ``$math$``, links and roles) into Typst markup, escaping everything else;
- :func:`blocks` converts Markdown paragraphs, bullet lists and ``$$`` display equations
  (with ``\\tag{N}``: the paper's number) into Typst blocks; code blocks, MyST
  directives, tables in pipe syntax and raw HTML are left out (the PDF shows no code).
"""

from __future__ import annotations

import re

from ..errors import BuildError

__all__ = ["UnsupportedMath", "blocks", "escape", "inline", "latex_math"]


class UnsupportedMath(BuildError, ValueError):
    """A LaTeX command the converter does not know."""


#: LaTeX commands that are one Typst math symbol or name.
_SYMBOLS = {
    **{g: g for g in ("alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
                      "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
                      "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi",
                      "Omega")},
    "varepsilon": "epsilon.alt", "varphi": "phi.alt", "ell": "ell",
    "in": "in", "notin": "in.not", "le": "<=", "leq": "<=", "ge": ">=", "geq": ">=", "neq": "!=", "ne": "!=",
    "approx": "approx", "equiv": "equiv", "sim": "tilde.op", "times": "times", "cdot": "dot.c", "cdots": "dots.c",
    "ldots": "dots", "dots": "dots", "infty": "infinity", "to": "->", "rightarrow": "->", "mid": "|",
    "lvert": "|", "rvert": "|", "vert": "|", "lfloor": "⌊", "rfloor": "⌋", "lceil": "⌈", "rceil": "⌉",
    "pm": "plus.minus", "partial": "diff", "forall": "forall", "exists": "exists", "subset": "subset",
    "subseteq": "subset.eq", "cup": "union", "cap": "sect", "setminus": "without", "prime": "prime",
    "langle": "angle.l", "rangle": "angle.r", "emptyset": "emptyset", "star": "star",
    "exp": "exp", "log": "log", "ln": "ln", "max": "max", "min": "min", "sup": "sup", "inf": "inf",
    "Pr": "Pr", "det": "det", "lim": "lim", "sin": "sin", "cos": "cos",
    "{": "{", "}": "}", "|": "||", "%": "%", "_": "\\_", "#": "\\#", "&": "&",
}
#: Spacing commands and their Typst spaces ("" drops the command).
_SPACES = {",": "thin", ";": "med", ":": "med", " ": "space", "quad": "quad", "qquad": "wide", "!": "",
           "enspace": "space"}
#: Delimiter sizes (Typst scales matched delimiters itself).
_SIZES = ("big", "Big", "bigg", "Bigg", "bigl", "bigr", "Bigl", "Bigr", "left", "right")
#: Big operators whose limits go under and over them in a display equation.
_OPERATORS = {"sum": "sum", "prod": "product", "int": "integral", "bigcup": "union.big", "bigcap": "sect.big"}
#: Font commands and their Typst functions.
_FONTS = {"mathrm": "upright", "mathcal": "cal", "mathbb": "bb", "mathbf": "bold", "boldsymbol": "bold",
          "mathit": "italic", "mathsf": "sans", "operatorname": "upright"}
#: Accents and their Typst functions.
_ACCENTS = {"tilde": "tilde", "hat": "hat", "bar": "overline", "overline": "overline", "vec": "arrow",
            "dot": "dot", "widetilde": "tilde", "widehat": "hat", "underline": "underline"}

_TOKEN = re.compile(r"\\([A-Za-z]+\*?|.)|(\s+)|(.)", re.S)


def _tokens(latex):
    for match in _TOKEN.finditer(latex):
        command, space, char = match.groups()
        if command is not None:
            yield ("cmd", command)
        elif space is not None:
            yield ("space", " ")
        else:
            yield ("char", char)


class _Parser:
    def __init__(self, latex):
        self.tokens = list(_tokens(latex))
        self.at = 0

    def peek(self):
        return self.tokens[self.at] if self.at < len(self.tokens) else (None, None)

    def take(self):
        token = self.peek()
        self.at += 1
        return token

    def skip_spaces(self):
        while self.peek()[0] == "space":
            self.at += 1

    def group(self):
        """The next argument: a braced group or one token, as Typst math."""
        self.skip_spaces()
        kind, value = self.peek()
        if (kind, value) == ("char", "{"):
            self.take()
            return self.sequence(until="}")
        return self.atom()

    def raw_group(self):
        """The next braced argument as its LaTeX text (for \\text and \\mathrm)."""
        self.skip_spaces()
        if self.peek() != ("char", "{"):
            return self.take()[1] or ""
        self.take()
        depth, parts = 1, []
        while True:
            kind, value = self.take()
            if kind is None:
                raise UnsupportedMath("unbalanced braces")
            if (kind, value) == ("char", "{"):
                depth += 1
            elif (kind, value) == ("char", "}"):
                depth -= 1
                if depth == 0:
                    return "".join(parts)
            parts.append(("\\" + value) if kind == "cmd" else value)

    def scripts(self, base):
        """``base`` with the sub- and superscripts that follow it."""
        while True:
            self.skip_spaces()
            kind, value = self.peek()
            if (kind, value) in (("char", "_"), ("char", "^")):
                self.take()
                base = f"{base}{value}({self.group()})"
            elif (kind, value) == ("char", "'"):
                self.take()
                base += "'"
            else:
                return base

    def atom(self):
        kind, value = self.take()
        if kind is None:
            raise UnsupportedMath("a script or command without its argument")
        if kind == "space":
            return ""
        if kind == "char":
            if value == "{":
                return "(" + self.sequence(until="}") + ")"  # a group: keep it together
            if value in "_^":  # a script with no base
                return f'""{value}({self.group()})'
            if value.isalpha():
                return value  # single letters, apart: never one multi-letter name
            if value.isdigit():
                number = value
                while self.peek()[0] == "char" and (self.peek()[1].isdigit() or (
                        self.peek()[1] == "." and self.at + 1 < len(self.tokens)
                        and self.tokens[self.at + 1][1].isdigit())):
                    number += self.take()[1]
                return number
            if value in "*":
                return "*"
            if value in "\"#$@\\":
                return "\\" + value
            if value == "/":
                return "\\/"
            if value == "~":
                return "space"
            return value
        return self.command(value)

    def command(self, name):
        if name in _SPACES:
            return _SPACES[name]
        if name in _SIZES:
            self.skip_spaces()
            kind, value = self.take()  # the delimiter it sizes
            if kind == "cmd":
                return "" if value == "." else _SYMBOLS.get(value, value)
            return "" if value == "." else value
        if name in _SYMBOLS:
            return _SYMBOLS[name]
        if name in _OPERATORS:
            return _OPERATORS[name]
        if name == "operatorname*":
            text = self.raw_group().replace("\\,", " ").replace("\\;", " ")
            return f'op("{text}", limits: #true)'
        if name in ("text", "textrm", "mbox", "textit"):
            text = self.raw_group().replace('"', '\\"')
            return f'"{text}"'
        if name in _FONTS:
            text = self.raw_group()
            if re.fullmatch(r"[A-Za-z]+", text):
                inner = text if len(text) == 1 else f'"{text}"'
            else:
                inner = _Parser(text).sequence()
            return f"{_FONTS[name]}({inner})"
        if name in _ACCENTS:
            return f"{_ACCENTS[name]}({self.group()})"
        if name in ("frac", "dfrac", "tfrac"):
            top = self.group()
            return f"frac({top}, {self.group()})"
        if name == "sqrt":
            return f"sqrt({self.group()})"
        if name == "underset":
            below = self.group()
            return f"limits({self.group()})_({below})"
        if name == "limits":
            return ""
        if name == "tag":
            raise UnsupportedMath("\\tag inside an equation (blocks() takes it out first)")
        raise UnsupportedMath(f"\\{name}")

    def sequence(self, until=None):
        parts = []
        while True:
            kind, value = self.peek()
            if kind is None:
                if until is not None:
                    raise UnsupportedMath("unbalanced braces")
                break
            if until is not None and (kind, value) == ("char", until):
                self.take()
                break
            parts.append(self.scripts(self.atom()))
        return re.sub(r"  +", " ", " ".join(p for p in parts if p.strip())).strip()


def latex_math(latex: str) -> str:
    """Typst math (without the ``$``) for a LaTeX formula.

    Parameters
    ----------
    latex : str
        A formula in the subset the book uses (see the module docstring), without ``\\tag``.

    Returns
    -------
    str

    Raises
    ------
    UnsupportedMath
        On a command outside that subset.
    """
    return _Parser(latex.strip()).sequence()


_ESCAPED = re.compile(r"([\\#$*_`<>@\[\]~/=+\-])")


def escape(text: str) -> str:
    """Plain text as Typst markup (every markup character escaped)."""
    return _ESCAPED.sub(r"\\\1", text)


def _math_or_text(latex):
    try:
        return f"${latex_math(latex)}$"
    except UnsupportedMath:
        return escape(latex)


_INLINE = re.compile(
    r"\$\$(?P<dmath>.+?)\$\$"                 # $$...$$ inline (myst_dmath_double_inline)
    r"|\$(?P<math>[^$]+?)\$"                   # $...$
    r"|``(?P<code2>.+?)``|`(?P<code>[^`]+)`"   # code
    r"|\{(?P<role>[a-z:-]+)\}`(?P<rolebody>[^`]*)`"  # {role}`...`
    r"|\*\*(?P<bold>.+?)\*\*"
    r"|\*(?P<italic>[^*\s][^*]*?)\*"
    r"|\[(?P<linktext>[^\]]+)\]\((?P<url>[^)]+)\)"
    r"|<(?P<html>/?[a-zA-Z][^>]*)>",
    re.S)


def inline(text: str) -> str:
    """MyST inline markup as Typst markup.

    Bold, italic, inline code (as monospaced text), ``$math$`` (Typst math, or the LaTeX
    as text when it is outside the supported subset), links (their text), roles (their
    title: ``{download}`x <y>``` gives ``x``) and raw HTML tags (dropped).
    """
    out, at = [], 0
    for match in _INLINE.finditer(text):
        out.append(escape(text[at:match.start()]))
        at = match.end()
        group = match.groupdict()
        if group["dmath"] is not None or group["math"] is not None:
            out.append(_math_or_text(group["dmath"] or group["math"]))
        elif group["code2"] is not None or group["code"] is not None:
            code = group["code2"] or group["code"]
            out.append(f'#raw("{_quoted(code)}")')
        elif group["role"] is not None:
            body = group["rolebody"]
            title = re.match(r"^(.*?)\s*<[^>]*>$", body)
            shown = title.group(1) if title and title.group(1) else re.sub(r"^<|>$", "", body)
            out.append(f'#raw("{_quoted(shown)}")' if group["role"] == "download" else escape(shown))
        elif group["bold"] is not None:
            out.append(f"#strong[{inline(group['bold'])}]")
        elif group["italic"] is not None:
            out.append(f"#emph[{inline(group['italic'])}]")
        elif group["linktext"] is not None:
            out.append(inline(group["linktext"]))
    out.append(escape(text[at:]))
    return "".join(out)


def _quoted(text):
    return text.replace("\\", "\\\\").replace('"', '\\"')


_TAG = re.compile(r"\\tag\{([^}]*)\}")


def display_equation(latex: str) -> str:
    """A display equation as a Typst block, numbered ``(N)`` when it holds ``\\tag{N}``."""
    tag = _TAG.search(latex)
    body = latex_math(_TAG.sub("", latex))
    number = f"({tag.group(1)})" if tag else ""
    return (f"#grid(columns: (1fr, auto), align: (center + horizon, right + horizon), column-gutter: 1em,\n"
            f"  math.equation(block: true, numbering: none, $ {body} $), [{escape(number)}])\n")


def blocks(markdown: str, *, heading_offset: int = 0, skip_first_heading: bool = False) -> list[str]:
    """Markdown blocks as Typst blocks, parsed by markdown-it (MyST's parser, with its plugins).

    Parameters
    ----------
    markdown : str
        Paragraphs, headings, bullet and numbered lists and ``$$`` display equations (MyST).
    heading_offset : int
        Added to each heading's level (``#`` is level 1).
    skip_first_heading : bool
        Leave out the first heading (a chapter title given elsewhere).

    Returns
    -------
    list of str
        One Typst block each; code fences, directives, pipe tables, labels
        (``(name)=``) and raw HTML are left out.
    """
    from markdown_it import MarkdownIt
    from mdit_py_plugins.colon_fence import colon_fence_plugin
    from mdit_py_plugins.dollarmath import dollarmath_plugin
    from mdit_py_plugins.myst_blocks import myst_block_plugin

    parser = MarkdownIt("commonmark").enable("table")
    tokens = parser.use(dollarmath_plugin).use(colon_fence_plugin).use(myst_block_plugin).parse(markdown)
    out, skipped, at = [], not skip_first_heading, 0
    while at < len(tokens):
        token = tokens[at]
        if token.type == "heading_open" and token.level == 0:
            if skipped:
                out.append("=" * max(1, int(token.tag[1:]) + heading_offset) + " " + inline(tokens[at + 1].content)
                           + "\n")
            skipped = True
        elif token.type == "paragraph_open":
            out.append(inline(tokens[at + 1].content.replace("\n", " ")) + "\n")
        elif token.type in ("bullet_list_open", "ordered_list_open"):
            items, at = _list_items(tokens, at)
            marker = "-" if token.type == "bullet_list_open" else "+"
            out.append("".join(f"{marker} {inline(item)}\n" for item in items))
        elif token.type in ("math_block", "math_block_label"):
            latex = token.content.strip()
            try:
                out.append(display_equation(latex))
            except UnsupportedMath:
                out.append(f"#align(center, raw({_json(latex)}))\n")
        at += 1
    return out


def _list_items(tokens, start):
    """The items of the list opening at ``tokens[start]`` (a nested list runs on after its item's
    text), and the index of the list's closing token."""
    items, depth = [], 0
    for at in range(start + 1, len(tokens)):
        depth += tokens[at].nesting
        if depth < 0:
            return items, at
        if tokens[at].type == "inline" and depth >= 2:
            text = tokens[at].content.replace("\n", " ")
            if depth == 2:
                items.append(text)
            elif items:
                items[-1] += " " + text
    return items, len(tokens)


def _json(text):
    import json

    return json.dumps(text, ensure_ascii=False)
