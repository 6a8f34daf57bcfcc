"""Compiled engine: the chunked closed-loop step as C code, compiled once and cached on disk.

:func:`compiled_chunk` turns a :class:`sim.engine.ClosedLoop` into a ``casadi.Function`` that
advances the loop by ``n_periods`` control periods in compiled code:

1. CasADi generates the C code of the loop's period function ``F(s, w, p) -> (s_next, y)``
   (:attr:`sim.engine.ClosedLoop.period_function`: plant RK4 steps under zero-order hold, the
   sensor, the actuator and the sampled controller; the same function the SX engine
   evaluates, treated as opaque);
2. a fixed driver (:data:`DRIVER_VERSION`) iterates it over the periods of one chunk in a plain
   C loop (as a serial map does: code size independent of the chunk length, no copies of the
   outputs between nesting levels as in ``mapaccum``'s tower of unrolled loops), writes every
   output row straight into the caller's buffer and checks every row against the divergence
   bounds as it is written;
3. the system C compiler (``$CC``, else ``cc``/``gcc``/``clang`` found with
   :func:`shutil.which`) builds a shared library into the cache folder (:func:`cache_dir`),
   named by the SHA-256 of the generated source, the compiler and its flags; the library is
   compiled into a temporary file and renamed into place atomically (two processes may race:
   both produce the same file); :func:`casadi.external` loads it.

The same library exports a whole-run entry ``<name>_run`` (:class:`CompiledRun`, called through
ctypes; what :func:`sim.engine.simulate` uses): one call runs every plant step of one run,
reads the reference, disturbance and noise rows in place, checks every output row and writes
the record signal-major (signal ``j`` of row ``r`` at ``Y[j, r]``, in blocks of 64 rows or a period), so
each signal of the trajectory is one contiguous vector and no Python runs between chunks.

The design numbers and inertias are a run-time input ``p`` of the period function, so one
build serves every parameter value of a loop structure, and a second loop object of the same
structure (same generated source) hits the cache.  No compiler: :func:`resolve_engine` emits a
one-line :class:`CompilerNotice` (once per process) and the SX engine is used.

Chunk function (:func:`compiled_chunk`)
---------------------------------------
``C(s0[ns], W[nw x K M], p[np], lim[n_out]) -> (s_end[ns], Y[n_out x K M], status[2])`` for
``K = n_periods`` periods of ``M = loop.steps_per_period`` plant steps: ``W`` and ``Y`` hold
one column per plant step (the rows of ``w`` and ``y`` of the period function; NumPy: C-order
``(K M, nw)`` and ``(K M, n_out)`` arrays), ``lim`` the bound of each output row
(``|y| <= lim``; use ``numpy.finfo(float).max`` for "finite only"; non-finite values always
fail).  ``status = [i, j]``: the first offending plant step ``i`` of the chunk and output row
``j`` (``[-1, -1]`` when none); the loop stops after the period containing it (later columns
of ``Y`` and ``s_end`` are then unspecified).  Results are those of the SX engine to rounding
(the generated code performs the same operations in the same order; ``-ffp-contract=off``
keeps the compiler from fusing multiply-adds).

Cache layout: ``<cache_dir>/chunks/hover_chunk_<key>.so`` with its ``.c`` source beside it.
Delete the folder to clear it.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = [
    "ENGINES",
    "DRIVER_VERSION",
    "DEFAULT_FLAGS",
    "CompilerNotice",
    "CompileError",
    "BuildInfo",
    "find_compiler",
    "cache_dir",
    "resolve_engine",
    "chunk_source",
    "compiled_chunk",
    "CompiledRun",
    "compiled_run",
]

#: Values of the ``engine`` keyword: ``'sx'`` (CasADi's virtual machine), ``'compiled'`` (this
#: module), ``'auto'`` (compiled when a C compiler exists, else SX).
ENGINES = ("sx", "compiled", "auto")

#: Version of the C driver template; part of the cache key.
DRIVER_VERSION = 5

#: Compiler flags: optimised, position-independent shared library, no fused multiply-add (so
#: that results match the SX engine's to rounding on every target).
DEFAULT_FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off")

_SYMBOL = "@HOVER_CHUNK@"


class CompilerNotice(RuntimeWarning):
    """No usable C compiler: the SX engine is used instead (one line, once per process)."""


class CompileError(RuntimeError):
    """The C compiler failed on the generated code (message: its first error line)."""


@dataclass(frozen=True)
class BuildInfo:
    """How a compiled chunk function was obtained.

    Attributes
    ----------
    key : str
        SHA-256 (hex) of the generated source, the driver version, the compiler (path and
        version text) and the flags: the cache key.
    path : pathlib.Path
        The shared library.
    name : str
        Name of the loaded function (``hover_chunk_<key[:16]>``).
    cache_hit : bool
        True when the library was already built (on disk, or loaded in this process).
    seconds : float
        Wall-clock time of this call: code generation, hashing and, on a miss, compiling.
    compile_seconds : float
        Time spent in the C compiler (0 on a hit).
    n_periods : int
        Control periods per call ``K``.
    steps : int
        Plant steps per call ``K M``.
    compiler : tuple of str
        The compiler command.
    flags : tuple of str
        The compiler flags.
    """

    key: str
    path: Path
    name: str
    cache_hit: bool
    seconds: float
    compile_seconds: float
    n_periods: int
    steps: int
    compiler: tuple[str, ...]
    flags: tuple[str, ...]


# --------------------------------------------------------------------------------------------
# compiler, cache folder, engine choice
# --------------------------------------------------------------------------------------------

def find_compiler() -> tuple[str, ...] | None:
    """The C compiler command, or None.

    ``$CC`` when set (split like a shell word list, e.g. ``'ccache gcc'``; its program must be
    found by :func:`shutil.which`, else there is no compiler: a ``$CC`` that names nothing is
    not silently replaced), otherwise the first of ``cc``, ``gcc``, ``clang`` on ``PATH``.

    Returns
    -------
    tuple of str or None
        The command (program resolved to a full path, then its arguments).
    """
    cc = os.environ.get("CC", "").strip()
    if cc:
        try:
            words = shlex.split(cc)
        except ValueError:
            return None
        exe = shutil.which(words[0]) if words else None
        return (exe, *words[1:]) if exe else None
    for name in ("cc", "gcc", "clang"):
        exe = shutil.which(name)
        if exe:
            return (exe,)
    return None


def cache_dir() -> Path:
    """Folder of the compiled libraries (created on first build).

    ``$HOVER_CACHE_DIR`` when set; else ``$XDG_CACHE_HOME/hover-adaptive`` (an absolute
    ``XDG_CACHE_HOME``); else ``~/.cache/hover-adaptive``.
    """
    own = os.environ.get("HOVER_CACHE_DIR", "").strip()
    if own:
        return Path(own).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return base / "hover-adaptive"


_notice_lock = threading.Lock()
_noticed: set[str] = set()


def _notice(kind: str, text: str) -> None:
    """Emit ``text`` as one :class:`CompilerNotice` line, once per process and kind."""
    with _notice_lock:
        if kind in _noticed:
            return
        _noticed.add(kind)
    # warn_explicit with a pseudo file name: the warning prints as one line (no source line)
    warnings.warn_explicit(text, CompilerNotice, "hover-adaptive", 0, module="sim.engine.compiled")


def resolve_engine(engine: str = "auto") -> str:
    """``'sx'`` or ``'compiled'`` for an ``engine`` keyword value.

    ``'auto'`` and ``'compiled'`` give ``'compiled'`` when :func:`find_compiler` finds a
    compiler; otherwise ``'sx'`` and a one-line :class:`CompilerNotice` (once per process).

    Raises
    ------
    ValueError
        ``engine: expected one of 'sx', 'compiled', 'auto', got ...``.
    """
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ValueError(f"engine: expected one of {', '.join(map(repr, ENGINES))}, got "
                         f"{engine!r}")
    if engine == "sx":
        return "sx"
    if find_compiler() is None:
        cc = os.environ.get("CC", "").strip()
        where = f"$CC = {cc!r} not found" if cc else "no cc, gcc or clang on PATH"
        _notice("compiler", f"hover-adaptive: no C compiler ({where}); simulating with the "
                            f"SX engine (slower; install gcc or set CC for the compiled one)")
        return "sx"
    return "compiled"


# --------------------------------------------------------------------------------------------
# code generation
# --------------------------------------------------------------------------------------------

_DRIVER = r"""
/* ---- hover-adaptive chunk driver (sim/engine/compiled.py, driver version @VERSION@) ---------------
   @NAME@(s0, W, p, lim) -> (s_end, Y, status): @K@ periods of @M@ plant steps of the period
   function @F@ (generated above), every output row checked against |y| <= lim as written. */
#include <string.h>
#include <float.h>
#include <math.h>
#if defined(_WIN32) || defined(__WIN32__) || defined(__CYGWIN__)
  #define HOVER_EXPORT __declspec(dllexport)
#elif defined(__GNUC__) || defined(__clang__)
  #define HOVER_EXPORT __attribute__ ((visibility ("default")))
#else
  #define HOVER_EXPORT
#endif
#define HV_NS @NS@
#define HV_NW @NW@
#define HV_NP @NP@
#define HV_NOUT @NOUT@
#define HV_M @M@
#define HV_K @K@
static const casadi_int hv_sp_s[3] = {HV_NS, 1, 1};
static const casadi_int hv_sp_w[3] = {HV_NW, HV_K * HV_M, 1};
static const casadi_int hv_sp_p[3] = {HV_NP, 1, 1};
static const casadi_int hv_sp_lim[3] = {HV_NOUT, 1, 1};
static const casadi_int hv_sp_y[3] = {HV_NOUT, HV_K * HV_M, 1};
static const casadi_int hv_sp_status[3] = {2, 1, 1};

HOVER_EXPORT casadi_int @NAME@_n_in(void) { return 4; }
HOVER_EXPORT casadi_int @NAME@_n_out(void) { return 3; }
HOVER_EXPORT const char* @NAME@_name_in(casadi_int i) {
  switch (i) { case 0: return "s0"; case 1: return "w"; case 2: return "p";
               case 3: return "lim"; default: return 0; }
}
HOVER_EXPORT const char* @NAME@_name_out(casadi_int i) {
  switch (i) { case 0: return "s_end"; case 1: return "y"; case 2: return "status";
               default: return 0; }
}
HOVER_EXPORT const casadi_int* @NAME@_sparsity_in(casadi_int i) {
  switch (i) { case 0: return hv_sp_s; case 1: return hv_sp_w; case 2: return hv_sp_p;
               case 3: return hv_sp_lim; default: return 0; }
}
HOVER_EXPORT const casadi_int* @NAME@_sparsity_out(casadi_int i) {
  switch (i) { case 0: return hv_sp_s; case 1: return hv_sp_y; case 2: return hv_sp_status;
               default: return 0; }
}
HOVER_EXPORT int @NAME@_work(casadi_int *sz_arg, casadi_int* sz_res, casadi_int *sz_iw,
                            casadi_int *sz_w) {
  casadi_int a = 0, r = 0, iw = 0, w = 0;
  @F@_work(&a, &r, &iw, &w);
  if (a < 3) a = 3;
  if (r < 2) r = 2;
  if (sz_arg) *sz_arg = 4 + a;
  if (sz_res) *sz_res = 3 + r;
  if (sz_iw) *sz_iw = iw;
  if (sz_w) *sz_w = w + 2 * HV_NS + HV_NOUT * (HV_M + 1);
  return 0;
}
HOVER_EXPORT int @NAME@_checkout(void) { return 0; }
HOVER_EXPORT void @NAME@_release(int mem) { (void) mem; }
HOVER_EXPORT void @NAME@_incref(void) {}
HOVER_EXPORT void @NAME@_decref(void) {}

HOVER_EXPORT int @NAME@(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                       casadi_real* w, int mem) {
  const casadi_real *s0 = arg[0], *W = arg[1], *p = arg[2], *lim = arg[3];
  casadi_real *s_end = res[0], *Y = res[1], *status = res[2];
  const casadi_real **farg = arg + 4;
  casadi_real **fres = res + 3;
  casadi_real *sa = w, *sb = w + HV_NS, *ybuf = w + 2 * HV_NS;
  casadi_real *fin = w + 2 * HV_NS + HV_NOUT * HV_M, *fw = fin + HV_NOUT, *tmp, *yk;
  const casadi_real *L = lim ? lim : fin;
  casadi_int k, i, j, bad_i = -1, bad_j = -1;
  int ok;
  (void) mem;
  if (!lim) for (j = 0; j < HV_NOUT; ++j) fin[j] = DBL_MAX;  /* lim omitted: finite only */
  if (s0) memcpy(sa, s0, HV_NS * sizeof(casadi_real));
  else memset(sa, 0, HV_NS * sizeof(casadi_real));
  for (k = 0; k < HV_K && bad_i < 0; ++k) {
    yk = Y ? Y + k * (HV_NOUT * HV_M) : ybuf;
    farg[0] = sa;
    farg[1] = W ? W + k * (HV_NW * HV_M) : 0;
    farg[2] = p;
    fres[0] = sb;
    fres[1] = yk;
    if (@F@(farg, fres, iw, fw, 0)) return 1;
    ok = 1;
    for (i = 0; i < HV_M * HV_NOUT; i += HV_NOUT)
      for (j = 0; j < HV_NOUT; ++j) ok &= (fabs(yk[i + j]) <= L[j]);  /* NaN: false */
    if (!ok) {                                  /* locate the first offending row, column */
      for (i = 0; i < HV_M && bad_i < 0; ++i)
        for (j = 0; j < HV_NOUT; ++j)
          if (!(fabs(yk[i * HV_NOUT + j]) <= L[j])) { bad_i = k * HV_M + i; bad_j = j; break; }
    }
    tmp = sa; sa = sb; sb = tmp;
  }
  if (s_end) memcpy(s_end, sa, HV_NS * sizeof(casadi_real));
  if (status) { status[0] = (casadi_real) bad_i; status[1] = (casadi_real) bad_j; }
  return 0;
}

/* ---- whole-run entry (ctypes; sim.engine.compiled.CompiledRun) ----------------------------
   @NAME@_run: rows 0..n_rows-1 of one run in one call.  The period inputs of plant step i are
   [R[i]; D[i]; V[i]] (C-order (n_rows, width) arrays; NULL = zeros; steps beyond the horizon
   repeat row n_rows-1), the output row i is checked against |y| <= lim and recorded
   signal-major: signal j of kept row r at Y[j*ldy + r] (rows kept: every-th and the last).
   Stops after the first offending row: status = [row, column, value] (row -1: none).
   Returns 0, 1 (the period function failed) or 2 (no memory). */
#include <stdlib.h>
#define HV_B (HV_M > 64 ? HV_M : 64)   /* rows per block of the signal-major record */
static void hv_flush(const casadi_real* blk, long long nb, casadi_real* Y, long long ldy,
                     long long rec0) {
  long long j, q;
  for (j = 0; j < HV_NOUT; ++j) {
    casadi_real* dst = Y + j * ldy + rec0;
    for (q = 0; q < nb; ++q) dst[q] = blk[q * HV_NOUT + j];
  }
}
HOVER_EXPORT int @NAME@_run(const casadi_real* s0, const casadi_real* R, const casadi_real* D,
                           const casadi_real* V, long long nr, long long nd,
                           const casadi_real* p, const casadi_real* lim, long long n_rows,
                           long long every, casadi_real* Y, long long ldy, casadi_real* s_end,
                           casadi_real* status) {
  casadi_int a = 0, r = 0, niw = 0, nw = 0;
  long long nv = HV_NW - nr - nd, last = n_rows - 1, n_per, k, i, j, row, bad_i = -1;
  long long bad_j = -1, nb = 0, rec0 = 0, rec;
  int direct;
  casadi_real bad_v = 0, *sa, *sb, *tmp, *wb, *yb, *w, *yk, *wc, *blk;
  const casadi_real **farg;
  casadi_real **fres;
  casadi_int *iw;
  void *mem;
  int rc = 0;
  @F@_work(&a, &r, &niw, &nw);
  if (a < 3) a = 3;
  if (r < 2) r = 2;
  mem = malloc(a * sizeof(void*) + r * sizeof(void*) + (niw + 1) * sizeof(casadi_int)
               + (nw + 2 * HV_NS + HV_NW * HV_M + HV_NOUT * HV_M + HV_NOUT * HV_B)
                 * sizeof(casadi_real));
  if (!mem) return 2;
  w = (casadi_real*) mem;
  sa = w + nw; sb = sa + HV_NS; wb = sb + HV_NS; yb = wb + HV_NW * HV_M;
  blk = yb + HV_NOUT * HV_M;
  farg = (const casadi_real**) (blk + HV_NOUT * HV_B);
  fres = (casadi_real**) (farg + a);
  iw = (casadi_int*) (fres + r);
  if (s0) memcpy(sa, s0, HV_NS * sizeof(casadi_real));
  else memset(sa, 0, HV_NS * sizeof(casadi_real));
  n_per = n_rows > 0 ? last / HV_M + 1 : 0;
  for (k = 0; k < n_per && bad_i < 0; ++k) {
    for (i = 0; i < HV_M; ++i) {
      row = k * HV_M + i;
      if (row > last) row = last;
      wc = wb + i * HV_NW;
      for (j = 0; j < nr; ++j) wc[j] = R ? R[row * nr + j] : 0.0;
      for (j = 0; j < nd; ++j) wc[nr + j] = D ? D[row * nd + j] : 0.0;
      for (j = 0; j < nv; ++j) wc[nr + nd + j] = V ? V[row * nv + j] : 0.0;
    }
    /* every row kept and a whole period fits: the period function writes into the block */
    direct = every == 1 && Y && nb + HV_M <= HV_B && (k + 1) * HV_M - 1 <= last;
    farg[0] = sa; farg[1] = wb; farg[2] = p;
    fres[0] = sb; fres[1] = direct ? blk + nb * HV_NOUT : yb;
    if (@F@(farg, fres, iw, w, 0)) { rc = 1; break; }
    for (i = 0; i < HV_M; ++i) {
      row = k * HV_M + i;
      if (row > last) break;
      yk = (direct ? blk + nb * HV_NOUT : yb + i * HV_NOUT);
      for (j = 0; j < HV_NOUT; ++j)
        if (!(fabs(yk[j]) <= lim[j])) { bad_i = row; bad_j = j; bad_v = yk[j]; break; }
      if (every == 1) rec = row;
      else if (row % every == 0) rec = row / every;
      else if (row == last) rec = last / every + 1;
      else rec = -1;
      if (rec >= 0 && Y) {            /* kept rows have consecutive record indices */
        if (nb == 0) rec0 = rec;
        if (!direct) memcpy(blk + nb * HV_NOUT, yk, HV_NOUT * sizeof(casadi_real));
        ++nb;
      }
      if (bad_i >= 0) break;
    }
    if (nb + HV_M > HV_B) { hv_flush(blk, nb, Y, ldy, rec0); nb = 0; }  /* room for a period */
    tmp = sa; sa = sb; sb = tmp;
  }
  if (nb > 0) hv_flush(blk, nb, Y, ldy, rec0);
  if (s_end) memcpy(s_end, sa, HV_NS * sizeof(casadi_real));
  if (status) { status[0] = (casadi_real) bad_i; status[1] = (casadi_real) bad_j;
                status[2] = bad_v; }
  free(mem);
  return rc;
}
"""


def _sizes(loop) -> dict:
    F = loop.period_function
    return {"NS": F.numel_in(0), "NW": F.size1_in(1), "NP": F.numel_in(2),
            "NOUT": F.size1_out(1), "M": loop.steps_per_period}


def chunk_source(loop, n_periods: int, *, name: str = _SYMBOL) -> str:
    """The C source of the compiled chunk function of ``loop`` (see the module docstring).

    Parameters
    ----------
    loop : sim.engine.ClosedLoop
    n_periods : int
        Control periods per call ``K`` (>= 1).
    name : str
        Name of the exported function (default: a placeholder that :func:`compiled_chunk`
        replaces with ``hover_chunk_<key>``).

    Returns
    -------
    str
        CasADi's code of the period function (every symbol of it ``static``) followed by the
        driver.
    """
    import casadi as ca

    from sim._checks import integer

    n_periods = integer("n_periods", n_periods)
    F = loop.period_function
    cg = ca.CodeGenerator("hover_period", {"with_header": False, "verbose": False})
    cg.add(F)
    body = cg.dump()
    sizes = _sizes(loop)
    driver = _DRIVER
    for key, val in {**sizes, "K": n_periods, "F": F.name(), "NAME": name,
                     "VERSION": DRIVER_VERSION}.items():
        driver = driver.replace(f"@{key}@", str(val))
    return ("/* generated by hover-adaptive sim/engine/compiled.py: do not edit */\n"
            "#define CASADI_SYMBOL_EXPORT static\n" + body + driver)


# --------------------------------------------------------------------------------------------
# compile, cache, load
# --------------------------------------------------------------------------------------------

@lru_cache(maxsize=8)
def _compiler_identity(cc: tuple[str, ...]) -> str:
    """First line of ``cc --version`` (part of the cache key: an upgraded compiler rebuilds)."""
    try:
        out = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return ""
    lines = (out.stdout or out.stderr).strip().splitlines()
    return lines[0] if lines else ""


_loaded: dict[str, object] = {}
_load_lock = threading.Lock()


def _compile(cc, flags, src: str, so: Path) -> float:
    """Compile ``src`` into ``so`` through a temporary file renamed into place; seconds."""
    try:
        so.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=so.parent))
    except OSError as exc:
        raise CompileError(f"cache: cannot write in {so.parent} ({exc.strerror or exc}); set "
                           f"HOVER_CACHE_DIR to a writable folder") from exc
    try:
        c_file = tmp / (so.stem + ".c")
        c_file.write_text(src, encoding="utf-8")
        out = tmp / so.name
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([*cc, *flags, "-o", str(out), str(c_file), "-lm"],
                                  capture_output=True, text=True)
        except OSError as exc:
            raise CompileError(f"compiler: cannot run {cc[0]!r}: {exc}") from exc
        seconds = time.perf_counter() - t0
        if proc.returncode != 0 or not out.exists():
            lines = [ln for ln in (proc.stderr or proc.stdout).splitlines() if ln.strip()]
            first = next((ln for ln in lines if "error" in ln.lower()), lines[0] if lines
                         else f"exit status {proc.returncode}")
            raise CompileError(f"compiler: {' '.join(cc)} failed on the generated chunk code: "
                               f"{first.strip()}")
        os.replace(c_file, so.with_suffix(".c"))
        os.replace(out, so)               # atomic: a racing process renames the same bytes
        return seconds
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def compiled_chunk(loop, n_periods: int, *, directory: str | os.PathLike | None = None,
                   compiler: tuple[str, ...] | None = None,
                   flags: tuple[str, ...] = DEFAULT_FLAGS):
    """The compiled chunk function of ``loop`` over ``n_periods`` periods, built or cached.

    Parameters
    ----------
    loop : sim.engine.ClosedLoop
    n_periods : int
        Control periods per call ``K``.
    directory : path, optional
        Cache folder (default :func:`cache_dir`); the library goes to its ``chunks/``.
    compiler : tuple of str, optional
        Compiler command (default :func:`find_compiler`).
    flags : tuple of str
        Compiler flags (default :data:`DEFAULT_FLAGS`).

    Returns
    -------
    (casadi.Function, BuildInfo)
        ``C(s0, W, p, lim) -> (s_end, Y, status)`` (module docstring) and how it was obtained.

    Raises
    ------
    CompileError
        No compiler, or the compiler failed (the first error line).
    """
    import casadi as ca

    t0 = time.perf_counter()
    cc = tuple(compiler) if compiler else find_compiler()
    if not cc:
        raise CompileError("compiler: no C compiler found ($CC, cc, gcc, clang)")
    flags = tuple(flags)
    template = chunk_source(loop, n_periods)
    h = hashlib.sha256()
    for part in (f"driver {DRIVER_VERSION}", f"casadi {ca.__version__}", " ".join(cc),
                 _compiler_identity(cc), " ".join(flags), template):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    key = h.hexdigest()
    name = f"hover_chunk_{key[:16]}"
    folder = Path(directory).expanduser() if directory is not None else cache_dir()
    so = folder / "chunks" / f"{name}.so"
    steps = int(n_periods) * loop.steps_per_period
    with _load_lock:
        fn = _loaded.get(str(so))
    hit, compile_s = True, 0.0
    if fn is None:
        if not so.exists():
            hit = False
            compile_s = _compile(cc, flags, template.replace(_SYMBOL, name), so)
        try:
            fn = ca.external(name, str(so))
        except RuntimeError:
            if not hit:
                raise
            # an unreadable library in the cache (e.g. from another platform): rebuild it once
            hit = False
            compile_s = _compile(cc, flags, template.replace(_SYMBOL, name), so)
            fn = ca.external(name, str(so))
        with _load_lock:
            fn = _loaded.setdefault(str(so), fn)
    info = BuildInfo(key=key, path=so, name=name, cache_hit=hit,
                     seconds=time.perf_counter() - t0, compile_seconds=compile_s,
                     n_periods=int(n_periods), steps=steps, compiler=cc, flags=flags)
    return fn, info


class CompiledRun:
    """The whole-run entry ``<name>_run`` of a compiled chunk library, called through ctypes.

    One call simulates one run over every plant step (no Python between chunks, no period
    input block assembled in Python: the driver reads the reference, disturbance and noise
    rows in place) and writes the record *signal-major*: signal ``j`` of kept row ``r`` at
    ``Y[j, r]`` of a C-order ``(n_out, n_rec)`` array, so every signal is one contiguous
    vector (the trajectory's ``x``, ``u``, ``log`` are transposed views of it).  The same
    period function in the same order as the chunk function: the same floats.

    Call ``run(s0, R, D, V, p, lim, n_rows, every, Y) -> status`` with C-contiguous float64
    arrays (``D``, ``V`` may be None: zeros); ``status = (row, column, value)`` of the first
    output outside ``|y| <= lim`` (``row = -1``: none; the run stops after that row); the
    closed-loop state after the last period is then in ``s_end`` (of the last call).
    Thread-safe (ctypes releases the GIL during the call; every buffer is the caller's or the
    call's own).
    """

    def __init__(self, path: Path, name: str, loop):
        import ctypes

        self.path, self.name = Path(path), name
        self._lib = ctypes.CDLL(str(path))
        fn = getattr(self._lib, f"{name}_run")
        dp, ll = ctypes.c_void_p, ctypes.c_longlong
        fn.argtypes = [dp, dp, dp, dp, ll, ll, dp, dp, ll, ll, dp, ll, dp, dp]
        fn.restype = ctypes.c_int
        self._fn = fn
        F = loop.period_function
        self.n_state, self.n_w, self.n_out = F.numel_in(0), F.size1_in(1), F.size1_out(1)
        self.nr, self.nd = loop.controller.nr, loop.plant.nd
        self.n_p = F.numel_in(2)

    def __call__(self, s0, R, D, V, p, lim, n_rows: int, every: int, Y):
        import numpy as np

        def ptr(a, shape, name):
            if a is None:
                return None
            if not (a.dtype == np.float64 and a.flags.c_contiguous and a.shape == shape):
                raise ValueError(f"{name}: expected a C-contiguous float64 array of shape "
                                 f"{shape}, got {a.dtype} {a.shape}")
            return a.ctypes.data

        n_rec = Y.shape[1]
        if not Y.flags.writeable:
            raise ValueError("Y: must be writeable")
        status = np.full(3, -1.0)             # per call: threads may share the object
        self.s_end = s_end = np.zeros(self.n_state)
        args = (ptr(s0, (self.n_state,), "s0"), ptr(R, (n_rows, self.nr), "R"),
                ptr(D, (n_rows, self.nd), "D"),
                ptr(V, (n_rows, self.n_w - self.nr - self.nd), "V"), self.nr, self.nd,
                ptr(p, (self.n_p,), "p"), ptr(lim, (self.n_out,), "lim"), int(n_rows),
                int(every), ptr(Y, (self.n_out, n_rec), "Y"), n_rec, s_end.ctypes.data,
                status.ctypes.data)
        if self.nr and R is None:
            raise ValueError("R: required")
        rc = self._fn(*args)
        if rc != 0:
            raise RuntimeError(f"{self.name}_run failed (code {rc}: "
                               f"{'no memory' if rc == 2 else 'the period function failed'})")
        return int(status[0]), int(status[1]), float(status[2])


def compiled_run(loop, n_periods: int, **kwargs) -> CompiledRun:
    """The :class:`CompiledRun` of ``loop``'s compiled library (:func:`compiled_chunk`, same
    arguments); cached on the loop (``loop._chunks``) with the chunk function."""
    key = ("run", int(n_periods))
    got = loop._chunks.get(key)
    if got is None:
        fn, info = compiled_chunk(loop, n_periods, **kwargs)
        loop._chunks.setdefault(("compiled", int(n_periods)), fn)
        got = loop._chunks[key] = CompiledRun(info.path, info.name, loop)
    return got


def _main(argv=None) -> int:  # pragma: no cover - tiny helper: python -m sim.engine.compiled
    """Print the compiler and the cache folder."""
    cc = find_compiler()
    print(f"compiler: {' '.join(cc) if cc else 'none'}"
          + (f" ({_compiler_identity(cc)})" if cc else ""))
    print(f"cache: {cache_dir()}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
