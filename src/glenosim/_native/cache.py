"""Where the compiled numerical core is cached, and a notice while it compiles.

glenosim's kernels are numba functions compiled on first use and cached on disk (``cache=True``).  The cache
lives in a per-user folder, not beside the installed sources, so that reinstalling or upgrading the package
(``pip install '.[test]'`` replaces the installed files) does not throw it away: numba (0.68 and later) keys each
cached function on the content of its source file, so a reinstall of the same code finds its cache again.

* :func:`cache_folder`: ``$NUMBA_CACHE_DIR`` when the user set it, else a folder named by the package's sources
  (:func:`layout_key`) in the platform's user cache folder: ``$XDG_CACHE_HOME/glenosim/numba/<key>`` (default
  ``~/.cache/glenosim/numba/<key>``) on Linux, ``~/Library/Caches/glenosim/numba/<key>`` on macOS,
  ``%LOCALAPPDATA%\\glenosim\\Cache\\numba\\<key>`` on Windows.  numba checks only a cached function's own source
  file: code it inlined from another module, or the layout of a tuple type defined there, may have changed since
  (stale machine code, a crash), and an index written before a module moved names types that no longer import.
  So each version of the sources has its own folder, and an upgrade compiles once.  Set ``NUMBA_CACHE_DIR`` to
  keep one folder across edits (numba's own, per-file invalidation).
* :func:`configure_cache` sets ``NUMBA_CACHE_DIR`` to it; ``glenosim/__init__.py`` calls it before any glenosim
  module imports numba.  Removing the folder (``glenosim cache --clear``) only costs one recompilation.
* :func:`configure_optimization` has numba compile at LLVM optimization level :data:`OPTIMIZATION_LEVEL` unless
  the user chose one (``NUMBA_OPT``); the level is part of the folder's key, so each level has its own cache.
* :data:`COMPILES` counts the seconds numba spends compiling (not loading from the cache), from numba's
  ``numba:compile`` events, so that a run can report its compile time apart from its own wall time; with
  :meth:`CompileClock.show_notice` it also keeps a one-line notice with the elapsed time on the terminal while a
  compilation of more than a couple of seconds goes on.
"""

import hashlib
import importlib.metadata
import os
import sys
import threading
import time
from pathlib import Path

NOTICE = "compiling the numerical core (first run only, 3-5 minutes)"
OPTIMIZATION_LEVEL = "1"
"""numba's ``NUMBA_OPT`` for glenosim's kernels unless the user set one.  At level 1 the first ``glenosim run``
compiles in four fifths of the time it takes at numba's default level 3 (206 s against 262 s, empty cache, idle
2-core machine, 18 Dec 2026) and the runs are as fast: the paper's motion, same-run pairs, level 1 over level 3
median 0.98-1.01 for FF+FB at 0.01 s on one and two threads, with the stability cone, on the multi-line model
and FF at 1e-3 s."""


def user_cache_root() -> Path:
    """The platform's per-user cache folder for glenosim (not created)."""
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / "glenosim" / "Cache"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "glenosim"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "glenosim"


def layout_key(package: Path | None = None) -> str:
    """12 hex digits naming the sources of ``package`` (default: glenosim's own folder): the relative path and the
    bytes of every source file, numba's version and the optimization level it compiles at (``NUMBA_OPT``)."""
    package = package or Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(importlib.metadata.version("numba").encode())
    digest.update(b"NUMBA_OPT=" + os.environ.get("NUMBA_OPT", "3").encode() + b"\0")
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:12]


def default_cache_folder() -> Path:
    """``user_cache_root()/numba/<layout_key()>``: glenosim's own choice of cache folder."""
    return user_cache_root() / "numba" / layout_key()


def cache_folder() -> Path:
    """The folder of numba's compiled cache: ``$NUMBA_CACHE_DIR`` if set, else :func:`default_cache_folder`."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    return Path(given) if given else default_cache_folder()


def configure_cache() -> None:
    """Point numba's cache at :func:`cache_folder` unless the user chose a folder (``NUMBA_CACHE_DIR``).

    Must run before glenosim's numba functions are defined; if numba was imported earlier (by the user's own
    code) its configuration is updated too, which numba reads when each cached function is defined.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    os.environ["NUMBA_CACHE_DIR"] = str(default_cache_folder())
    config = sys.modules.get("numba.core.config")
    if config is not None and not config.CACHE_DIR:
        config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


def configure_optimization() -> None:
    """Have numba compile at :data:`OPTIMIZATION_LEVEL` unless the user set ``NUMBA_OPT``.

    The level holds for the whole process, the user's own numba functions included, and for the processes it
    starts (sweep workers); if numba was imported before glenosim its configuration is updated too."""
    if "NUMBA_OPT" in os.environ:
        return
    os.environ["NUMBA_OPT"] = OPTIMIZATION_LEVEL
    config = sys.modules.get("numba.core.config")
    if config is not None:
        config.OPT = type(config.OPT)(int(OPTIMIZATION_LEVEL))


def _home_short(path: Path) -> str:
    """``path`` with the home folder written as ``~``."""
    try:
        return "~/" + str(path.relative_to(Path.home()))
    except ValueError:
        return str(path)


class CompileClock:
    """Seconds spent in numba compilations (outermost ``numba:compile`` events), and the optional notice.

    :attr:`seconds` grows while a compilation runs (it includes the running one), so a caller can take the
    difference over any interval.  :attr:`count` is the number of functions compiled so far (nested ones too).
    """

    PAUSE_S = 2.0  # s without compiling after which the notice ends (one run compiles in several bursts)
    SHOW_AFTER_S = 2.0  # s of compiling before the notice appears (a few new small functions pass unannounced)

    def __init__(self):
        self._lock = threading.Lock()
        self._depth = 0
        self._started = 0.0
        self._started_cpu = 0.0
        self._done = 0.0
        self._done_cpu = 0.0
        self.count = 0
        self._notice = False
        self._spinner = None
        self._shown = False
        self._burst_done = 0.0
        self._burst_count = 0
        self._last_end = 0.0
        self._burst_start = 0.0
        self._installed = False

    @property
    def seconds(self) -> float:
        """Total compile time so far (s, wall clock)."""
        with self._lock:
            running = time.perf_counter() - self._started if self._depth else 0.0
            return self._done + running

    @property
    def cpu_seconds(self) -> float:
        """CPU time of the compilations finished so far (s; each runs on one thread)."""
        with self._lock:
            return self._done_cpu

    def install(self) -> None:
        """Listen to numba's compile events (once per process)."""
        if self._installed:
            return
        from numba.core import event

        clock = self

        class _Listener(event.Listener):
            def on_start(self, ev):
                clock._start()

            def on_end(self, ev):
                clock._end()

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        self._installed = True

    def uninstall(self) -> None:
        """Stop listening to numba's compile events (a clock made for a test)."""
        if self._installed:
            from numba.core import event

            event.unregister("numba:compile", self._listener)
            self._installed = False
        self._notice = False

    def _start(self):
        with self._lock:
            self.count += 1
            self._depth += 1
            if self._depth > 1:
                return
            now = time.perf_counter()
            self._started = now
            self._started_cpu = time.thread_time()
            if self._notice and self._spinner is None:
                self._burst_start = now
                self._burst_done = self._done
                self._burst_count = self.count - 1
                self._spinner = threading.Thread(target=self._spin, name="glenosim-compile-notice", daemon=True)
                self._spinner.start()

    def _end(self):
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                now = time.perf_counter()
                self._done += now - self._started
                self._done_cpu += time.thread_time() - self._started_cpu
                self._last_end = now

    def show_notice(self, enabled: bool = True) -> None:
        """Print the compile notice on stderr while compilations run, if stderr is a terminal (the command line
        asks; logs and captured output stay free of it, and ``summary.json`` records the compile time anyway)."""
        self.install()
        self._notice = enabled and sys.stderr.isatty()

    def _line(self, final: bool) -> str:
        elapsed = time.perf_counter() - self._burst_start if not final else self._last_end - self._burst_start
        where = _home_short(cache_folder())
        functions = self.count - self._burst_count
        status = (f"done in {elapsed:.0f} s ({functions} functions), cached in {where}" if final
                  else f"{elapsed:.0f} s, {functions} functions")
        return f"{NOTICE}: {status}"

    def _spin(self):
        shown = None
        while True:
            with self._lock:
                idle = self._depth == 0 and time.perf_counter() - self._last_end > self.PAUSE_S
                if idle or self._spinner is not threading.current_thread():
                    break
                now = time.perf_counter()
                compiled = self._done - self._burst_done + (now - self._started if self._depth else 0.0)
                show = compiled >= self.SHOW_AFTER_S
                if show and not self._shown:
                    self._shown = True
            line = self._line(False)
            if show and line != shown:
                print("\r" + line, end="", file=sys.stderr, flush=True)
                shown = line
            time.sleep(0.25)
        with self._lock:
            mine = self._spinner is threading.current_thread()
        if mine:
            self.finish_notice()

    def finish_notice(self) -> None:
        """End a running notice now with its final line (a no-op when none runs)."""
        with self._lock:
            if self._spinner is None:
                return
            self._spinner = None
            if self._depth:  # still compiling: the time so far
                self._last_end = time.perf_counter()
            line = self._line(True)
            shown, self._shown = self._shown, False
        if not shown:
            return
        print("\r" + line, file=sys.stderr, flush=True)


COMPILES = CompileClock()
