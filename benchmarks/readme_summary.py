"""The README's "Measured" section, written from the files in ``docs/benchmarks/``.

Every benchmark writes its own result file (:mod:`doc_table`); this script
reads the title, date, scope and outcome of each and writes one line per
file between the README's markers ``<!-- summary: ... -->`` and
``<!-- summary end -->``, so that no figure in the README is copied by hand.
:meth:`doc_table.Doc.finish` calls it after writing a result file, and
``tests/test_readme.py`` checks that the README is up to date.

Run::

    python benchmarks/readme_summary.py           # rewrite the section
    python benchmarks/readme_summary.py --check   # exit 1 if it is out of date
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs" / "benchmarks"
START = "<!-- summary: written by benchmarks/readme_summary.py from docs/benchmarks/ -->"
END = "<!-- summary end -->"

__all__ = ["summary_lines", "updated", "main"]


def _field(text, name):
    m = re.search(rf"^\| {re.escape(name)} \| (.*) \|$", text, flags=re.MULTILINE)
    return m.group(1).strip() if m else None


def summary_lines(folder=DOCS):
    """One Markdown list item per result file, sorted by file name."""
    lines = []
    for path in sorted(Path(folder).glob("*.md")):
        text = path.read_text()
        title = text.splitlines()[0].lstrip("# ").strip() if text else path.stem
        outcome = _field(text, "outcome") or "no outcome recorded"
        outcome = re.sub(r"^exit status \d+: ", "", outcome)
        date = _field(text, "date") or "undated"
        scope = _field(text, "scope") or ""
        partial = " (partial run)" if scope.startswith("partial") else ""
        lines.append(f"- [{title}](docs/benchmarks/{path.name}): {outcome}; "
                     f"{date}{partial}.")
    return lines


def updated(readme_text, folder=DOCS):
    """The README text with its summary section rewritten."""
    start, end = readme_text.find(START), readme_text.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"README has no summary markers ({START} ... {END})")
    body = [START,
            "What each benchmark measured at its last run (the outcome line of its "
            "result file):",
            "",
            *summary_lines(folder),
            "",
            "The full tables, each written by the benchmark script that measured it, "
            "are in [docs/benchmarks.md](docs/benchmarks.md).",
            ""]
    return readme_text[:start] + "\n".join(body) + readme_text[end:]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true",
                    help="write nothing; exit 1 if the README is out of date")
    args = ap.parse_args(argv)
    text = README.read_text()
    new = updated(text)
    if args.check:
        if new != text:
            print("README.md's Measured section is out of date: run "
                  "python benchmarks/readme_summary.py", file=sys.stderr)
            return 1
        return 0
    if new != text:
        tmp = README.with_name(README.name + ".part")
        tmp.write_text(new)
        tmp.replace(README)
        print(f"wrote {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
