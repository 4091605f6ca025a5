"""Shared fixtures: the Rust reference results, computed by Rust at test time.

`rust_reference` builds and runs python/reference (a small Rust program using the crates
directly) once per session; it writes JSON that the tests compare the bindings with. Nothing
the bindings are compared with is typed in.
"""

import json
import os
import pathlib
import subprocess

import pytest

PYTHON_DIR = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def rust_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "reference.json"
    cmd = [
        os.environ.get("CARGO", "cargo"),
        "run",
        "--profile",
        "reference",
        "--locked",
        "--quiet",
        "--manifest-path",
        str(PYTHON_DIR / "Cargo.toml"),
        "-p",
        "quad-sim-python-reference",
        "--",
        str(out),
    ]
    subprocess.run(cmd, check=True)
    with open(out) as f:
        return json.load(f)
