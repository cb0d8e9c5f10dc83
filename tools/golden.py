"""Execute the notebooks at their default parameters and keep only the golden outputs.

Run: python tools/golden.py [NAME ...]. Outputs are kept for cells tagged
``nbval-check-output`` (the rounded numbers nbval checks); every other output is removed,
so git holds no stray outputs.
"""

import sys
import tempfile
from pathlib import Path

import nbformat
from nbclient import NotebookClient

HERE = Path(__file__).resolve().parent.parent / "notebooks"
KEEP = {"nbval-check-output", "keep_output"}


def strip(nb):
    for cell in nb.cells:
        cell.metadata.pop("execution", None)  # timestamps: noise in git
        if cell.cell_type != "code":
            continue
        if set(cell.metadata.get("tags", [])) & KEEP:
            cell.outputs = [o for o in cell.outputs if o.get("output_type") in ("stream", "execute_result")]
        else:
            cell.outputs = []
            cell.execution_count = None
    nb.metadata.pop("widgets", None)
    return nb


def strip_only(names):
    """Strip outputs and metadata without executing."""
    paths = [HERE / f"{n}.ipynb" for n in names] if names else sorted(HERE.glob("*.ipynb"))
    for p in paths:
        nbformat.write(strip(nbformat.read(p, as_version=4)), p)


def main(names):
    paths = [HERE / f"{n}.ipynb" for n in names] if names else sorted(HERE.glob("*.ipynb"))
    for p in paths:
        nb = nbformat.read(p, as_version=4)
        with tempfile.TemporaryDirectory() as tmp:
            for c in nb.cells:  # write outputs to a scratch folder, not into the repo
                if "parameters" in c.metadata.get("tags", []):
                    c.source = c.source.replace('output_dir = "results"', f'output_dir = "{tmp}"')
            NotebookClient(nb, timeout=1800, kernel_name="python3", resources={"metadata": {"path": str(HERE)}}).execute()
            for c in nb.cells:
                if "parameters" in c.metadata.get("tags", []):
                    c.source = c.source.replace(f'output_dir = "{tmp}"', 'output_dir = "results"')
        nbformat.write(strip(nb), p)
        print("golden outputs kept:", p.name, flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--strip-only"]:
        strip_only(sys.argv[2:])
    else:
        main(sys.argv[1:])
