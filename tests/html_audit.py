"""Test helper: list the references to remote resources in a built HTML tree.

The book must make no network request; the browser tests and the offline checks call
:func:`remote_references` on the built HTML.
"""

from __future__ import annotations

import html.parser
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

@dataclass(frozen=True)
class RemoteReference:
    """One reference to a remote resource found in built HTML/CSS/JS.

    Attributes
    ----------
    file : pathlib.Path
        File in which the reference was found.
    kind : str
        What loads it, e.g. ``"script[src]"``, ``"link[stylesheet]"``,
        ``"css url()"``, ``"js cdn"``.
    url : str
        The remote URL (or the matched text).
    """

    file: Path
    kind: str
    url: str


_REMOTE_RE = re.compile(r"^\s*(?:[a-zA-Z][a-zA-Z0-9+.-]*:)?//", re.ASCII)
_LOCAL_SCHEMES = ("data:", "blob:", "file:", "about:", "javascript:", "mailto:", "#")
# <link rel=...> values that do not make the browser fetch anything.
_NONLOADING_RELS = {
    "canonical", "alternate", "author", "license", "help", "next", "prev",
    "index", "search", "me", "bookmark", "nofollow", "noopener", "noreferrer",
    "external", "tag", "first", "last", "up", "contents", "top", "start",
}
_CSS_URL_RE = re.compile(r"""url\(\s*(['"]?)([^'")]+)\1\s*\)""", re.I)
_CSS_IMPORT_RE = re.compile(r"""@import\s+(['"])([^'"]+)\1""", re.I)
# Hosts of CDNs, web fonts and trackers; any mention in JS is suspicious.
_CDN_HOST_RE = re.compile(
    r"(?:cdn\.jsdelivr\.net|unpkg\.com|cdnjs\.cloudflare\.com|fonts\.googleapis\.com|"
    r"fonts\.gstatic\.com|kit\.fontawesome\.com|use\.fontawesome\.com|"
    r"ka-f\.fontawesome\.com|code\.jquery\.com|ajax\.googleapis\.com|polyfill\.io|"
    r"googletagmanager\.com|google-analytics\.com|plausible\.io|esm\.sh|"
    r"cdn\.skypack\.dev|stackpath\.bootstrapcdn\.com|maxcdn\.bootstrapcdn\.com|"
    r"cdn\.mathjax\.org|requirejs\.org|hypothes\.is|utteranc\.es|mybinder\.org)",
    re.I,
)
_JS_LOAD_RE = re.compile(
    r"""(?:\bimport\s*\(\s*|\bimportScripts\s*\(\s*|\bfrom\s*|\.src\s*=\s*)"""
    r"""(['"`])((?:https?:)?//[^'"`]+)\1""",
    re.I,
)


def _is_remote(url: str | None) -> bool:
    if not url:
        return False
    u = url.strip()
    if u.lower().startswith(_LOCAL_SCHEMES):
        return False
    return bool(_REMOTE_RE.match(u))


def _scan_css(text: str, file: Path, kind: str = "css") -> list[RemoteReference]:
    found = []
    for m in _CSS_URL_RE.finditer(text):
        if _is_remote(m.group(2)):
            found.append(RemoteReference(file, f"{kind} url()", m.group(2)))
    for m in _CSS_IMPORT_RE.finditer(text):
        if _is_remote(m.group(2)):
            found.append(RemoteReference(file, f"{kind} @import", m.group(2)))
    return found


def _scan_js(text: str, file: Path, kind: str = "js") -> list[RemoteReference]:
    matches = list(_JS_LOAD_RE.finditer(text))
    found = [RemoteReference(file, f"{kind} load", m.group(2)) for m in matches]
    loads = [m.span(2) for m in matches]
    seen = set()
    for m in _CDN_HOST_RE.finditer(text):
        if any(a <= m.start() < b for a, b in loads):
            continue  # already reported as a load
        snippet = text[max(0, m.start() - 40) : m.end() + 40].replace("\n", " ")
        if snippet not in seen:
            seen.add(snippet)
            found.append(RemoteReference(file, f"{kind} cdn", snippet))
    return found


class _HTMLScanner(html.parser.HTMLParser):
    _SRC_TAGS = {
        "script": "src", "img": "src", "iframe": "src", "frame": "src",
        "source": "src", "video": "src", "audio": "src", "track": "src",
        "embed": "src", "input": "src", "object": "data",
    }

    def __init__(self, file: Path) -> None:
        super().__init__(convert_charrefs=True)
        self.file = file
        self.found: list[RemoteReference] = []
        self._in: str | None = None

    def _add(self, kind: str, url: str) -> None:
        self.found.append(RemoteReference(self.file, kind, url))

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k.lower(): (v or "") for k, v in attrs}
        attr = self._SRC_TAGS.get(tag)
        if attr and _is_remote(a.get(attr)):
            self._add(f"{tag}[{attr}]", a[attr])
        if tag == "video" and _is_remote(a.get("poster")):
            self._add("video[poster]", a["poster"])
        for key in ("srcset", "imagesrcset"):
            for part in a.get(key, "").split(","):
                url = part.strip().split(" ")[0] if part.strip() else ""
                if _is_remote(url):
                    self._add(f"{tag}[{key}]", url)
        if tag == "link" and _is_remote(a.get("href")):
            rels = set(a.get("rel", "").lower().split())
            if not rels or rels - _NONLOADING_RELS:
                self._add(f"link[{a.get('rel', '')}]", a["href"])
        if "style" in a:
            self.found.extend(_scan_css(a["style"], self.file, "style attr"))
        if tag in ("script", "style"):
            self._in = tag

    def handle_endtag(self, tag: str) -> None:
        if tag == self._in:
            self._in = None

    def handle_data(self, data: str) -> None:
        if self._in == "style":
            self.found.extend(_scan_css(data, self.file, "<style>"))
        elif self._in == "script":
            self.found.extend(_scan_js(data, self.file, "<script>"))


#: URL fragments that :func:`remote_references` skips by default: default
#: paths inside MathJax's bundled speech-rule-engine that MathJax overrides
#: with its local ``sre/`` folder, or that only Internet Explorer uses.
KNOWN_HARMLESS: tuple[str, ...] = (
    "cdn.jsdelivr.net/npm/speech-rule-engine@",
    "cdn.jsdelivr.net/npm/sre-mathmaps-ie@",
    "cdn.jsdelivr.net/npm/wicked-good-xpath@",
)


def remote_references(
    html_dir: str | os.PathLike, ignore: Iterable[str] = KNOWN_HARMLESS
) -> list[RemoteReference]:
    """List references to remote resources in a built HTML tree.

    Scans every ``.html``, ``.css``, ``.js`` and ``.mjs`` file for resources
    a browser would fetch from another host: ``<script src>``, loading
    ``<link href>`` (stylesheets, fonts, icons, preloads), ``<img>``,
    ``<iframe>``, media ``src``/``srcset``, CSS ``url()``/``@import``, and in
    JavaScript dynamic ``import()``/``importScripts``/``.src =`` with remote
    URLs or any mention of well-known CDN / web-font / analytics hosts.
    Plain hyperlinks (``<a href>``) are not reported.

    Parameters
    ----------
    html_dir : path-like
        The built HTML directory (e.g. returned by :func:`hazardval.book.build.run_build`).
    ignore : iterable of str, default KNOWN_HARMLESS
        Substrings; references whose URL contains one of them are dropped.
        Pass ``()`` to see everything.

    Returns
    -------
    list of RemoteReference
        Empty when the build is fully offline.
    """
    root = Path(html_dir)
    found: list[RemoteReference] = []
    for path in sorted(root.rglob("*")):
        suffix = path.suffix.lower()
        if not path.is_file() or suffix not in {".html", ".htm", ".css", ".js", ".mjs"}:
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        rel = path.relative_to(root)
        if suffix in {".html", ".htm"}:
            scanner = _HTMLScanner(rel)
            scanner.feed(text)
            scanner.close()
            found.extend(scanner.found)
        elif suffix == ".css":
            found.extend(_scan_css(text, rel))
        else:
            found.extend(_scan_js(text, rel))
    ignore = tuple(ignore)
    return [r for r in found if not any(s in r.url for s in ignore)]
