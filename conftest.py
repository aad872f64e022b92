"""Every Python code block of README.md and docs/ runs as a test (sybil), in its page's order.

A block that cannot run on its own is preceded by ``<!-- skip: next -->`` with the reason next
to it; blocks of one page share their names, as a reader's session would.
"""

from sybil import Sybil
from sybil.parsers.markdown import PythonCodeBlockParser, SkipParser

pytest_collect_file = Sybil(
    parsers=[PythonCodeBlockParser(), SkipParser()],
    patterns=["README.md", "docs/*.md"],
).pytest()
