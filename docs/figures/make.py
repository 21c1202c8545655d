"""Regenerate the figures the docs show, from the commands that draw them.

    python docs/figures/make.py

Each figure is `auvform simulate FILE --plot DIR` of a shipped config, copied here under the name
the docs use; nothing is drawn by hand, so a figure can always be made again as the code draws it.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
FULL = ("--plant", "remus100", "--actuation", "full")  # the paper's full-actuation REMUS
FIGURES = {  # docs name: (config, options of `simulate`, figure drawn by `simulate --plot`)
    "example1-trajectory.png": ("configs/paper-example-1.yaml", (), "trajectory.png"),
    "example1-errors.png": ("configs/paper-example-1.yaml", (), "errors.png"),
    "example1-remus-actuators.png": ("configs/paper-example-1.yaml", FULL, "actuators.png"),
}


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        drawn: dict[str, Path] = {}
        for name, (config, options, figure) in FIGURES.items():
            key = " ".join((config, *options))
            if key not in drawn:
                out = Path(tmp) / f"run{len(drawn)}"
                cmd = [sys.executable, "-m", "auvform", "simulate", config, *options]
                cmd += ["--plot", str(out), "-q"]
                subprocess.run(cmd, cwd=ROOT, capture_output=True)  # exit 1: not converged
                drawn[key] = out
            shutil.copyfile(drawn[key] / figure, HERE / name)
            print(f"wrote docs/figures/{name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
