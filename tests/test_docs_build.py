"""The docs build: a broken link fails it, and the API reference renders Sphinx roles as links.

Each test builds a tiny MkDocs project in a temporary folder whose mkdocs.yml inherits the
project's (strict mode, link validation, the mkdocstrings handler and its griffe extension),
so a change there is what these tests judge.
"""

import importlib.util
import shutil
from pathlib import Path

import pytest
import yaml
from mkdocs.commands.build import build
from mkdocs.config import load_config
from mkdocs.exceptions import Abort

ROOT = Path(__file__).resolve().parent.parent
ROLES_EXTENSION = ROOT / "docs" / "_griffe_roles.py"


def _build(tmp_path: Path, pages: dict[str, str]) -> Path:
    """Build ``pages`` (with the roles extension where mkdocs.yml expects it); the site folder."""
    docs = tmp_path / "docs"
    docs.mkdir()
    shutil.copy(ROLES_EXTENSION, docs)
    for name, text in pages.items():
        (docs / name).write_text(text, encoding="utf-8")
    config = {"INHERIT": str(ROOT / "mkdocs.yml"), "site_name": "tiny", "nav": list(pages)}
    config_file = tmp_path / "mkdocs.yml"
    config_file.write_text(yaml.safe_dump(config), encoding="utf-8")
    build(load_config(config_file=str(config_file), site_dir=str(tmp_path / "site")))
    return tmp_path / "site"


def test_a_tiny_project_with_sound_links_builds(tmp_path):
    # The control for the failures below: each fails because of its link alone.
    _build(tmp_path, {"index.md": "# Home\n\n[other](other.md#part)\n", "other.md": "# Other\n\n## Part\n"})
    assert (tmp_path / "site" / "other" / "index.html").exists()


@pytest.mark.parametrize(
    ("link", "warning"),
    [
        ("missing.md", "not found among documentation files"),
        ("other.md#nowhere", "does not contain an anchor"),
        ("other/", "unrecognized relative link"),
        ("/other.md", "absolute link"),
    ],
    ids=["not-found", "anchor", "unrecognized", "absolute"],
)
def test_a_broken_link_fails_the_build(tmp_path, caplog, link, warning):
    pages = {"index.md": f"# Home\n\n[other]({link})\n", "other.md": "# Other\n\n## Part\n"}
    with pytest.raises(Abort, match="strict mode"):
        _build(tmp_path, pages)
    assert warning in caplog.text


def _roles_module():
    spec = importlib.util.spec_from_file_location("_griffe_roles", ROLES_EXTENSION)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Example::\n\n    x = 1\n\nAfter.", "Example:\n\n```python\nx = 1\n```\n\nAfter."),
        ("Example ::\n\n    x = 1", "Example\n\n```python\nx = 1\n```"),
        ("Intro.\n\n::\n\n    x = 1\n      y = 2", "Intro.\n\n```python\nx = 1\n  y = 2\n```"),
        # No indented block after it: not a literal block, left as written.
        ("a::\nb", "a::\nb"),
    ],
    ids=["colon-kept", "spaced-marker-dropped", "lone-marker-dropped", "not-a-block"],
)
def test_literal_blocks_follow_rest(text, expected):
    assert _roles_module().convert(text, lambda kind, target: target) == expected


def test_roles_inside_code_stay_as_written():
    text = "See :func:`f`::\n\n    :func:`g`\n\n```\n:func:`h`\n```"
    converted = _roles_module().convert(text, lambda kind, target: target)
    assert converted.count(":func:") == 2
    assert '<autoref identifier="f" optional><code>f</code></autoref>' in converted


PACKAGE = '''"""A package.

See :class:`Thing`, :meth:`Thing.run`, :func:`~tinypkg.helper`, :class:`the thing <Thing>`,
:data:`!LIMIT` and :func:`missing`.
"""

LIMIT = 3
"""A limit."""


def helper():
    """Help :meth:`Thing.run`."""


class Thing:
    """A thing that can :meth:`run` (or :meth:`.run`)."""

    def run(self):
        """Run, then :meth:`stop`."""
'''


def test_roles_render_as_links_or_as_code(tmp_path):
    (tmp_path / "tinypkg").mkdir()
    (tmp_path / "tinypkg" / "__init__.py").write_text(PACKAGE, encoding="utf-8")
    page = (_build(tmp_path, {"index.md": "::: tinypkg\n"}) / "index.html").read_text(encoding="utf-8")

    assert ":class:" not in page and ":meth:" not in page and ":func:" not in page
    for title, target in [("Thing", "Thing"), ("Thing.run", "Thing.run"), ("helper", "helper")]:
        assert f'href="#tinypkg.{target}"><code>{title}</code></a>' in page
    # ":meth:`run`" and ":meth:`.run`" in the class's docstring, found inside the class.
    assert page.count('href="#tinypkg.Thing.run"><code>run</code></a>') == 2
    assert 'href="#tinypkg.Thing"><code>the thing</code></a>' in page
    # Suppressed, and not documented anywhere: code, never a link, and the strict build passes.
    assert "<code>LIMIT</code> and" in page
    assert '<span title="missing"><code>missing</code></span>' in page
    assert '<span title="stop"><code>stop</code></span>' in page


def test_the_project_site_builds_in_strict_mode(tmp_path):
    # The real site, every page and the API reference: a docstring griffe misreads (a continuation
    # line indented as a new parameter) or a broken link fails here, not only at release.
    build(load_config(config_file=str(ROOT / "mkdocs.yml"), site_dir=str(tmp_path / "site")))
    assert (tmp_path / "site" / "api" / "learners" / "index.html").exists()
