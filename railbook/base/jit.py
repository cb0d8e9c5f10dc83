"""numba's ``njit`` with railbook's defaults: cached compilation, no GIL.

The compiled machine code is cached in the user's cache folder, not next to the sources, so
that an installed railbook writes nothing into ``site-packages`` (``pip uninstall railbook``
leaves nothing behind) and a read-only installation still caches:

- ``$NUMBA_CACHE_DIR``, when the user set it (numba's own setting, honoured as numba does);
- otherwise ``<user cache folder>/railbook/numba`` (``$XDG_CACHE_HOME`` or ``~/.cache`` on
  Linux, ``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows), one subfolder per
  source folder (numba's naming), so two installations never share entries.

Only railbook's own functions are affected: each gets its cache object through numba's
locator classes (:class:`UserCacheLocator`); numba's global configuration, and so the
caching of the user's other numba code, is left as it is. Where no cache folder can be
written, the functions are compiled in every process instead (a few seconds).
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from numba import njit as _njit
from numba.core import caching as _caching
from numba.misc.appdirs import AppDirs

#: the subfolder of railbook's cache folder that holds numba's cache
NUMBA_SUBFOLDER = "numba"


def cache_dir() -> Path:
    """The folder that holds railbook's compiled functions.

    Returns
    -------
    pathlib.Path
        ``$NUMBA_CACHE_DIR`` if set, else ``<user cache folder>/railbook/numba`` [path]

    Examples
    --------
    >>> import os
    >>> from railbook.base.jit import cache_dir
    >>> cache_dir().name if not os.environ.get("NUMBA_CACHE_DIR") else "numba"
    'numba'
    """
    given = os.environ.get("NUMBA_CACHE_DIR", "")
    if given:
        return Path(given)
    return Path(AppDirs(appname="railbook", appauthor=False).user_cache_dir) / NUMBA_SUBFOLDER


class UserCacheLocator(_caching._SourceFileBackedLocatorMixin, _caching._CacheLocator):
    """numba cache locator: railbook's functions cached under :func:`cache_dir`, each entry
    stamped with the sources of every railbook module that compiles (:func:`sources_stamp`)."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(cache_dir() / self.get_suitable_cache_subpath(py_file))

    def get_cache_path(self):
        return self._cache_path

    def get_source_stamp(self):
        return sources_stamp()


@functools.lru_cache(maxsize=1)
def _compiled_modules() -> tuple:
    """railbook's source files that define compiled functions (read once a process)."""
    root = Path(__file__).resolve().parents[1]
    files = sorted(root.rglob("*.py"))
    return tuple(f for f in files if f.name != "jit.py" and "@njit" in f.read_text(encoding="utf-8"))


def sources_stamp() -> bytes:
    """A digest of the sources of every railbook module that defines compiled functions.

    numba stamps a cached function with its own file only, and a compiled function carries the
    code of those it calls: the time loop in railbook/integration.py holds the banded solves of
    railbook/banded.py and the contact solves of railbook/contact.py. With the own file as the
    stamp, a change in a callee's file alone (an edit, a ``git checkout``) left the loop's
    cached code, with the old callee, in use. Stamped with all of them, any change recompiles.
    """
    stats = ((f, f.stat()) for f in _compiled_modules())
    return _digest(tuple((str(f), st.st_mtime_ns, st.st_size) for f, st in stats))


@functools.lru_cache(maxsize=8)
def _digest(stats: tuple) -> bytes:
    h = hashlib.sha256()
    for path, _, _ in stats:  # the contents: a checkout that rewrites a file unchanged keeps the cache
        h.update(Path(path).name.encode())
        h.update(Path(path).read_bytes())
    return h.digest()


class _CacheImpl(_caching.CompileResultCacheImpl):
    # $NUMBA_CACHE_DIR is honoured by cache_dir(); numba's NUMBA_CACHE_LOCATOR_CLASSES, where
    # the installed numba has it, still overrides this list
    _locator_classes = [UserCacheLocator]


class _FunctionCache(_caching.FunctionCache):
    _impl_class = _CacheImpl


def _cached(dispatcher):
    """The dispatcher with its cache under :func:`cache_dir` (uncached if none can be written)."""
    try:
        dispatcher._cache = _FunctionCache(dispatcher.py_func)
    except RuntimeError:  # no cache folder can be created or written: compile every time
        pass
    return dispatcher


def njit(*args, **kwargs):
    """numba.njit, ``nogil=True``, cached under :func:`cache_dir` (``cache=False`` to opt out).

    Used as ``@njit`` or ``@njit(...)`` with numba's keywords.
    """
    cache = kwargs.pop("cache", True)
    kwargs.setdefault("nogil", True)
    if len(args) == 1 and callable(args[0]) and not kwargs.get("signature_or_function"):
        dispatcher = _njit(**kwargs)(args[0])
        return _cached(dispatcher) if cache else dispatcher
    decorator = _njit(*args, **kwargs)
    return (lambda func: _cached(decorator(func))) if cache else decorator
