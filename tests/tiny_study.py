"""The tiny study of tests/commands: a constant-speed subset and a short closed loop."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUBSET = '[scenario]\nname = "subset"\nkind = "constant-speed"\n[run]\ncases = ["unbalanced", "balanced"]\n'
LOOP = ('[scenario]\nname = "loop"\nkind = "closed-loop"\n[run]\nduration = 1.5\nfriction_start = 0.2\n'
        '[controller]\nT_P = 0.1\nT_R = 0.1\n[verdict]\nhold = 0.1\n')


def write_tiny_study(d: Path) -> Path:
    """Write the study and its two scenario files into `d`; return the study file."""
    (d / "subset.toml").write_text(SUBSET)
    (d / "loop.toml").write_text(LOOP)
    study = d / "tiny.toml"
    study.write_text('[study]\nname = "tiny"\nscenarios = ["subset.toml", "loop.toml"]\n')
    return study


def scotch_yoke(command: str, *args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """`python -m scotch_yoke_sim COMMAND ARGS` in `cwd`, as a process with only the checkout on
    its path (PYTHONPATH, PATH /usr/bin:/bin), its output captured."""
    return subprocess.run([sys.executable, "-m", "scotch_yoke_sim", command, *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
