"""railbook's numba cache (railbook.base.jit): an entry is stamped with the sources of every
module that compiles, so that a change in a callee's file alone recompiles its callers (numba
stamps a function with its own file only: the time loop of railbook/integration.py carries
the solves of railbook/banded.py and railbook/contact.py in its machine code)."""

import shutil
import subprocess
import sys
from pathlib import Path

import railbook
from railbook.base import jit

ROOT = Path(railbook.__file__).resolve().parents[1]


def test_the_stamp_covers_every_compiling_module():
    names = {f.name for f in jit._compiled_modules()}
    assert {"banded.py", "contact.py", "integration.py", "trajectory.py"} <= names
    assert jit.UserCacheLocator.get_source_stamp(None) == jit.sources_stamp()


def test_the_stamp_follows_the_contents(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")

    def stamp():
        return jit._digest(tuple((str(f), f.stat().st_mtime_ns, f.stat().st_size) for f in (a, b)))

    first = stamp()
    b.write_text("y = 3\n")  # another file than the function's own
    changed = stamp()
    b.write_text("y = 2\n")  # rewritten as it was (a checkout): its mtime moved, not its contents
    assert changed != first and stamp() == first


RUN = (
    "import railbook as rb; "
    "ds = rb.simulate(speed=200.0, profile='smooth', x_start=-10.0, x_end=10.0, run_in=0); "
    "print(repr(float(ds.contact_force.max())))"
)


def test_a_callee_changed_alone_recompiles_the_loop(tmp_path):
    """A copy of railbook runs a passage (compiled and cached), then its contact law alone is
    changed (railbook/contact.py: the loop's file untouched): the next process must run the
    new law, not the loop's cached machine code with the old one inlined (it did, before the
    stamp covered every compiling module)."""
    shutil.copytree(ROOT / "railbook", tmp_path / "railbook", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "data", tmp_path / "data")
    env = {"PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "numba"), "PATH": ""}

    def force():
        out = subprocess.run(
            [sys.executable, "-c", RUN], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
        )
        return float(out.stdout.split()[-1])

    before = force()
    contact = tmp_path / "railbook" / "contact.py"
    text = contact.read_text()
    old = "return kh * d / (1.0 + kh * c)"
    assert text.count(old) == 1
    contact.write_text(text.replace(old, "return 0.5 * kh * d / (1.0 + kh * c)"))  # a softer law
    after = force()
    # the static start is computed outside the loop with the law as it was: the loop's new
    # law leaves the wheel out of equilibrium, a cached old one does not (the same force)
    assert abs(after - before) > 1e-3 * before, (before, after)
