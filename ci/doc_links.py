#!/usr/bin/env python3
"""Fails on relative links in `cargo doc` output that break on docs.rs.

    python3 ci/doc_links.py [DOC_DIR]   (default: $CARGO_TARGET_DIR/doc or target/doc)

docs.rs serves each crate's documentation on its own, without the repository around it, so a
README included as crate docs (`#![doc = include_str!("../README.md")]`) must not link to
repository files with relative paths (`../README.md`, `docs/errata.md`, `include/quad.h`).
Rustdoc's own relative links are fine: docs.rs rewrites those that go to another crate.

Every `href` and `src` of every page under DOC_DIR is checked. A link with a scheme
(`https:`, `mailto:`), a fragment only (`#x`) or a rooted path is left alone. A relative link
passes when it resolves to a file that exists under DOC_DIR and is rustdoc output: a page or
file of the linking crate's own folder, of the shared static files (`static.files/`, `src/`,
`search.desc/`, `trait.impl/`, `type.impl/`, the top-level `.html`/`.js` files), or an `.html`
page of another crate documented in the same run (a rustdoc link to a re-exported or linked
item). Anything else (a `.md` or `.h` file, a folder, a path outside DOC_DIR, a missing file)
is reported with the page it is on, and the exit status is 1.
"""
import os
import pathlib
import sys
from html.parser import HTMLParser
from urllib.parse import unquote, urlsplit

SHARED_DIRS = {"static.files", "src", "search.desc", "trait.impl", "type.impl", "implementors"}


class Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []

    def handle_starttag(self, tag, attrs):  # noqa: D401 - HTMLParser's interface
        for name, value in attrs:
            if name in ("href", "src") and value:
                self.links.append(value)


def crates(doc: pathlib.Path) -> set[str]:
    """Folders rustdoc wrote a crate into (each has an index.html and is not a shared folder)."""
    return {
        p.name
        for p in doc.iterdir()
        if p.is_dir() and p.name not in SHARED_DIRS and (p / "index.html").is_file()
    }


def check(doc: pathlib.Path) -> list[str]:
    doc = doc.resolve()
    documented = crates(doc)
    problems = []
    for page in sorted(doc.rglob("*.html")):
        rel = page.relative_to(doc)
        top = rel.parts[0] if len(rel.parts) > 1 else None
        if top not in documented:
            # Shared pages (settings, help, source views) are rustdoc's own.
            continue
        parser = Links()
        parser.feed(page.read_text(errors="replace"))
        for link in parser.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("#", "/")) or not parts.path:
                continue
            target = pathlib.Path(os.path.normpath(page.parent / unquote(parts.path)))
            reason = None
            try:
                inside = target.relative_to(doc)
            except ValueError:
                reason = "leaves the documentation folder"
            else:
                head = inside.parts[0] if inside.parts else ""
                if not target.is_file():
                    reason = "is not a file rustdoc wrote"
                elif head == top or head in SHARED_DIRS:
                    pass
                elif len(inside.parts) == 1 and target.suffix in (".html", ".js"):
                    pass
                elif head in documented and target.suffix == ".html":
                    pass
                else:
                    reason = "leaves the crate's documentation"
            if reason:
                problems.append(f"{rel}: `{link}` {reason}")
    return problems


def main() -> None:
    if len(sys.argv) > 1:
        doc = pathlib.Path(sys.argv[1])
    else:
        doc = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", "target")) / "doc"
    if not doc.is_dir():
        sys.exit(f"doc_links.py: no documentation at {doc} (run `cargo doc` first)")
    problems = check(doc)
    for p in problems:
        print(p)
    n = len(crates(doc.resolve()))
    if problems:
        sys.exit(f"doc_links.py: {len(problems)} relative links break on docs.rs ({n} crates)")
    print(f"doc_links.py: no relative link leaves a crate ({n} crates checked)")


if __name__ == "__main__":
    main()
