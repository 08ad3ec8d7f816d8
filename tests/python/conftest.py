import os
import subprocess

import pytest

RECOIL = os.environ.get("RECOIL", "build/recoil")
SOURCE = os.environ.get("RECOIL_SOURCE", os.getcwd())


def cli(*args, check=True, **kw):
    """Runs the recoil binary; returns the CompletedProcess (text)."""
    p = subprocess.run([RECOIL, *map(str, args)], capture_output=True, text=True, **kw)
    if check and p.returncode != 0:
        raise AssertionError(f"recoil {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
    return p


@pytest.fixture(scope="session")
def source():
    return SOURCE


@pytest.fixture(scope="session")
def measured(tmp_path_factory):
    """Two synthetic measurement files (the CLI's synth, a spring preload the nominal model lacks)."""
    d = tmp_path_factory.mktemp("data")
    files = []
    for i, k in enumerate(["1000", "1400"]):
        f = d / f"shot{i}.csv"
        cli("synth", "--set", f"spring.k={k}", "--effect", "spring_preload:dF_0=15", "--rate", "5000",
            "--duration", "0.3", "--seed", str(i + 1), "-o", f)
        files.append(f)
    return files


def isolated(code, timeout=120, memory_mb=None):
    """Runs `code` in a fresh interpreter (the same one, the same PYTHONPATH), under an address
    space limit of `memory_mb` when given. Returns (returncode or None on timeout, stdout, stderr)."""
    import sys
    import textwrap
    prelude = ""
    if memory_mb:
        prelude = ("import resource\n"
                   f"resource.setrlimit(resource.RLIMIT_AS, ({memory_mb << 20}, {memory_mb << 20}))\n")
    try:
        p = subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)], capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired as e:
        return None, e.stdout or "", e.stderr or ""
    return p.returncode, p.stdout, p.stderr
