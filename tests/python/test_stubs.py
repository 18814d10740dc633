"""The type stubs shipped with the package match the compiled module."""

import subprocess
import sys


def test_stubs_match_the_extension_module():
    # stubtest imports the module and compares every name and signature with
    # python/adjconf/_core.pyi; a method added without its stub fails here.
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "adjconf._core"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
