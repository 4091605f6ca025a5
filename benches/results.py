#!/usr/bin/env python3
"""Writes one section of docs/results.md, the one file that holds measured figures.

Every bench script of the workspace pipes what it measured into

    python3 benches/results.py SECTION "How it was measured (the command)" < table.md

which replaces the text between `<!-- results:SECTION -->` and `<!-- /results:SECTION -->`
(appending the section when it is new) and stamps it with the date, the machine and the Rust
version. Comments, rustdoc and Cargo.toml hold no figures; READMEs link here.
"""
import datetime
import pathlib
import platform
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results.md"
HEAD = """# Measured results

Generated: every section is written by the bench script it names (`benches/results.py`), never by
hand. Figures are from the machine named in each section; re-run the command to refresh it.
"""


def stamp() -> str:
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    except OSError:
        rustc = "rustc unknown"
    try:
        cpu = next(
            line.split(":", 1)[1].strip()
            for line in open("/proc/cpuinfo")
            if line.startswith("model name")
        )
    except (OSError, StopIteration):
        cpu = platform.processor() or platform.machine()
    return f"{datetime.date.today().isoformat()}, {cpu}, {rustc}"


def main() -> None:
    if len(sys.argv) != 3:
        sys.exit("usage: results.py SECTION COMMAND < body")
    section, command = sys.argv[1], sys.argv[2]
    if not re.fullmatch(r"[a-z0-9-]+", section):
        sys.exit("results.py: a section name is lower-case letters, digits and dashes")
    body = sys.stdin.read().strip()
    block = (
        f"<!-- results:{section} -->\n## {section}\n\n"
        f"Command: `{command}`. Measured {stamp()}.\n\n{body}\n<!-- /results:{section} -->"
    )
    text = RESULTS.read_text() if RESULTS.exists() else HEAD
    pattern = re.compile(
        rf"<!-- results:{section} -->.*?<!-- /results:{section} -->", re.DOTALL
    )
    if pattern.search(text):
        text = pattern.sub(lambda _: block, text)
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    RESULTS.write_text(text)
    print(f"results: wrote section {section} of {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
