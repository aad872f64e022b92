"""Render the packages' reST markup as Markdown when the API reference is built.

The docstrings cross-reference with Sphinx's Python roles (``:class:`Kernels```,
``:meth:`outside```) and open example blocks with ``::``; mkdocstrings reads Markdown, where
both would show as raw text. This griffe extension rewrites each docstring of a loaded package
before mkdocstrings parses it:

- a role becomes an optional autorefs cross-reference, the same element mkdocstrings-python
  writes for annotations: a link when the target is rendered on some page, inline code (with
  the full name as a tooltip) when it is not, so a reference to an undocumented object never
  fails the strict build;
- a paragraph ending in ``::`` and the indented block after it become the paragraph and a
  fenced code block, following reST's rules for the marker.

Relative targets are resolved as Sphinx resolves them: the name as written, then inside the
current module, then inside the current class; with a leading dot, the class first, then the
module, the name as written and last the one object whose path ends with the name; a module
role names its module in full.
"""

from __future__ import annotations

import html
import re
from collections.abc import Callable, Iterator
from functools import partial
from typing import Any

from griffe import AliasResolutionError, CyclicAliasError, Extension, GriffeLoader, Module, Object

# The Python domain's roles, with or without their ``py:`` prefix.
_ROLE = re.compile(r":(?:py:)?(?P<kind>mod|func|data|const|class|meth|attr|exc|obj):`(?P<content>[^`]+)`")
# ``title <target>`` gives a link text of its own.
_TITLED = re.compile(r"(?P<title>.*?)\s*<(?P<target>[^<>]+)>$")
_FENCE = re.compile(r"^\s*(```|~~~)")

# Maps a role's kind and target, as written, to the identifier to link to.
Resolver = Callable[[str, str], str]


class SphinxRoles(Extension):
    """Rewrite Sphinx roles and ``::`` literal blocks in every docstring of a loaded package."""

    def on_package(self, *, pkg: Module, loader: GriffeLoader, **kwargs: Any) -> None:
        """Rewrite the docstrings of ``pkg`` once its whole object tree is loaded."""
        index = _PathIndex(loader, pkg)
        for obj in _objects(pkg):
            if obj.docstring is not None:
                obj.docstring.value = convert(obj.docstring.value, partial(index.resolve, obj=obj))


def convert(text: str, resolve: Resolver) -> str:
    """Turn the roles and literal blocks of one docstring into Markdown.

    Parameters
    ----------
    text : str
        The docstring, dedented as griffe stores it.
    resolve : callable
        Maps a role's kind (``"class"``, ``"meth"``, ...) and target, as written, to the
        identifier to link to.

    Returns
    -------
    str
        The docstring with fenced code blocks and autorefs elements; code (fenced or
        literal) is left exactly as written.
    """
    out: list[str] = []
    lines = text.split("\n")
    i, fence = 0, None
    while i < len(lines):
        line = lines[i]
        if fence is not None:
            out.append(line)
            if line.strip().startswith(fence):
                fence = None
            i += 1
            continue
        if match := _FENCE.match(line):
            fence = match.group(1)
            out.append(line)
            i += 1
            continue
        block_end = _literal_block_end(lines, i)
        if block_end is None:
            out.append(_roles(line, resolve))
            i += 1
            continue
        out.extend(_fenced(lines, i, block_end, resolve))
        i = block_end
    return "\n".join(out)


def _literal_block_end(lines: list[str], i: int) -> int | None:
    """The index after the literal block that line ``i`` opens with ``::``, or None.

    reST asks for a blank line after the marker and a block indented deeper than the
    paragraph; the block runs up to the first non-blank line that is not.
    """
    line = lines[i]
    if not line.rstrip().endswith("::"):
        return None
    indent = _indent(line)
    j = i + 1
    while j < len(lines) and not lines[j].strip():
        j += 1
    if j == i + 1 or j == len(lines) or _indent(lines[j]) <= indent:
        return None
    while j < len(lines) and (not lines[j].strip() or _indent(lines[j]) > indent):
        j += 1
    while not lines[j - 1].strip():
        j -= 1
    return j


def _fenced(lines: list[str], start: int, end: int, resolve: Resolver) -> Iterator[str]:
    """The paragraph line ``lines[start]`` without its marker, then the block as a fence."""
    line = lines[start].rstrip()
    pad = " " * _indent(line)
    body = line[:-2]
    # reST: a lone "::" vanishes, " ::" vanishes with its space, "text::" keeps one colon.
    if body.strip():
        text = body.rstrip() if body.endswith((" ", "\t")) else body + ":"
        yield _roles(text, resolve)
        yield ""
    block = lines[start + 1 : end]
    while not block[0].strip():
        del block[0]
    depth = min(_indent(row) for row in block if row.strip())
    # Sphinx highlights a literal block as Python unless told otherwise.
    yield f"{pad}```python"
    yield from (pad + row[depth:] if row.strip() else "" for row in block)
    yield f"{pad}```"


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _roles(text: str, resolve: Resolver) -> str:
    return _ROLE.sub(lambda match: _role_markup(match["kind"], match["content"], resolve), text)


def _role_markup(kind: str, content: str, resolve: Resolver) -> str:
    """The HTML for one role's content (``target``, ``~a.b``, ``!a``, ``title <target>``)."""
    suppress = content.startswith("!")
    content = content.removeprefix("!")
    if titled := _TITLED.match(content):
        title, target = titled["title"], titled["target"]
    else:
        # As Sphinx shows it: no leading dot; after a tilde, the last component only.
        target = content.removeprefix("~")
        title = content.lstrip(".")
        if title.startswith("~"):
            title = title[1:].rsplit(".", 1)[-1]
    code = f"<code>{html.escape(title)}</code>"
    if suppress:
        return code
    identifier = html.escape(resolve(kind, target), quote=True)
    return f'<autoref identifier="{identifier}" optional>{code}</autoref>'


def _objects(obj: Object) -> Iterator[Object]:
    """``obj`` and every object defined under it (aliases point into other trees)."""
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _objects(member)


class _PathIndex:
    """Sphinx's lookup of a role's target, over the objects griffe has loaded."""

    def __init__(self, loader: GriffeLoader, pkg: Module) -> None:
        self._collection = loader.modules_collection
        self._paths = [obj.path for obj in _objects(pkg)]

    def _find(self, path: str) -> str | None:
        try:
            self._collection.get_member(path)
        except (KeyError, AliasResolutionError, CyclicAliasError):
            return None
        return path

    def _find_in_class(self, cls: Object | None, name: str) -> str | None:
        """The path of ``name`` as a member of ``cls``, inherited ones included."""
        if cls is None:
            return None
        head, _, rest = name.partition(".")
        try:
            member = cls.all_members.get(head)
        except (AliasResolutionError, CyclicAliasError):
            return None
        if member is None:
            return None
        # An inherited member is rendered under the class that defines it.
        path = member.target_path if member.is_alias else member.path
        return self._find(f"{path}.{rest}" if rest else path)

    def resolve(self, kind: str, target: str, obj: Object) -> str:
        """The path ``target`` names when a ``kind`` role writes it in ``obj``'s docstring.

        A target found nowhere is returned as written: autorefs may still know it (another
        package), or shows it as code.
        """
        name = target.removeprefix(".")
        if kind == "mod":
            return name
        module = obj.module.path
        cls = next((o for o in _lineage(obj) if o.is_class), None)
        lookups = [
            lambda: self._find(name),
            lambda: self._find(f"{module}.{name}"),
            lambda: self._find_in_class(cls, name),
        ]
        if target.startswith("."):
            lookups.reverse()
        for lookup in lookups:
            if found := lookup():
                return found
        if target.startswith(".") and len(ends := [path for path in self._paths if path.endswith(target)]) == 1:
            return ends[0]
        return name


def _lineage(obj: Object) -> Iterator[Object]:
    """``obj`` and its parents up to its module."""
    while not obj.is_module:
        yield obj
        obj = obj.parent
