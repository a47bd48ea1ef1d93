"""The example notebooks run from top to bottom (shortened under test) and are committed without outputs.

Each notebook reads ``HEXAPOD_PIN_SHORT=1`` to shorten its simulations (about 1.5 s simulated instead of 10-15 s)
and ends with assertions on its numbers, so a failing cell fails the test with the notebook's traceback.

The kernel is this interpreter: a kernel spec written to a temporary folder (first on ``JUPYTER_PATH``) launches
``sys.executable``, so a ``python3`` kernel installed elsewhere (another virtual environment, the user's Jupyter
folder) cannot be picked up by accident. nbclient owns the kernel manager and shuts the kernel down gracefully,
so the kernel's exit handlers stop the meshcat servers the notebooks' 3D views started.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import nbclient
import nbformat
import pytest

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
#: The notebooks the package ships; each must exist (a renamed or deleted notebook fails here, not silently).
EXPECTED = (
    "01_kinematics_and_workspace.ipynb",
    "02_dynamics.ipynb",
    "03_vibration_isolation.ipynb",
    "04_tracking.ipynb",
    "05_design_studies.ipynb",
    "06_payload_identification.ipynb",
    "07_state_estimation.ipynb",
)
#: Longest a single cell may run [s]; the longest short-mode cell (two studies of 1.5 s simulated) takes ~30 s.
CELL_TIMEOUT = 600
KERNEL_NAME = "hexapod_pin_test"


@pytest.fixture(scope="module")
def jupyter_dir(tmp_path_factory) -> Path:
    """A Jupyter data folder with a kernel spec that runs ipykernel on this interpreter."""
    root = tmp_path_factory.mktemp("jupyter")
    spec = root / "kernels" / KERNEL_NAME
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": "hexapod_pin test kernel",
                "language": "python",
            }
        )
    )
    return root


def test_the_shipped_notebooks_are_there():
    assert {p.name for p in NOTEBOOKS} >= set(EXPECTED)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [i for i, c in enumerate(nb.cells) if c.cell_type == "code" and (c.outputs or c.execution_count)]
    assert not dirty, f"{path.name}: cells {dirty} have outputs; clear them before committing"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, jupyter_dir, monkeypatch):
    monkeypatch.setenv("HEXAPOD_PIN_SHORT", "1")
    paths = [str(jupyter_dir), *filter(None, os.environ.get("JUPYTER_PATH", "").split(os.pathsep))]
    monkeypatch.setenv("JUPYTER_PATH", os.pathsep.join(paths))  # our kernel spec first
    nb = nbformat.read(path, as_version=4)
    # A first cell, run but not saved, that proves the kernel is this interpreter in the short mode.
    probe = nbformat.v4.new_code_cell(
        "import os, sys\n"
        f"assert sys.prefix == {sys.prefix!r}, sys.prefix\n"
        "assert os.environ.get('HEXAPOD_PIN_SHORT') == '1'"
    )
    nb.cells.insert(0, probe)
    client = nbclient.NotebookClient(
        nb, timeout=CELL_TIMEOUT, kernel_name=KERNEL_NAME, resources={"metadata": {"path": str(NOTEBOOK_DIR)}}
    )
    start = time.perf_counter()
    client.execute()
    print(f"\n{path.name}: ran in {time.perf_counter() - start:.1f} s")
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
