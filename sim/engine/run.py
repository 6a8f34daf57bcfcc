"""Sampled-data closed-loop simulation: continuous plant, sampled controller, zero-order hold.

The engine composes a continuous-time :class:`Plant` ``x' = f(x, u, d)`` (paper Eq. 7-9: the
rigid body or one of its linearizations) with a pure sampled :class:`Controller` step
``(z[k+1], u[k], log[k]) = g(z[k], meas[k], r[k])`` (the discrete laws of Section IV, run at the
rates of Section V) into one CasADi function per control period, then iterates that function with
``Function.mapaccum`` over chunks of a few thousand plant steps.  No Python loop runs per time
step.

Timing convention (one control period of ``M = controller.dt / plant_dt`` plant steps)
-------------------------------------------------------------------------------------
At the start ``t_k`` of the period the controller samples ``meas = measure(x(t_k), v(t_k))`` and
the reference ``r(t_k)`` (first sub-step of the period), updates its state and returns ``u_k``,
which is held constant (zero-order hold) over ``[t_k, t_k + M plant_dt)``.  The plant is advanced
by ``M`` fixed steps of the classical fourth-order Runge-Kutta method (:func:`rk4_step`, each step
split into ``n_sub`` sub-steps), the disturbance ``d`` being held over each plant step at its
value at the start of that step.  There is no computational delay: ``u_k`` acts from ``t_k``.

Every array of a :class:`Trajectory` has one row per plant sample ``t_i = i plant_dt``,
``i = 0..N``, and row ``i`` is consistent in time:

* ``x[i]``   plant state at ``t_i`` (row 0 is the initial condition ``x0``),
* ``u[i]``   input held on ``[t_i, t_{i+1})`` (right-continuous ZOH; draw with ``steps-post``),
* ``log[i]`` the controller's log vector of the period that contains ``t_i`` (held),
* ``reference[i]``, ``disturbance[i]`` the input sequences at ``t_i``.

Units are those of the plant and controller (SI, radians inside; the paper's figures show
degrees: convert when plotting, see :mod:`sim.output.figures`).
"""


from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import casadi as ca
import numpy as np

from sim._checks import integer as _integer
from sim._checks import real as _real
from sim.engine.blocks import signal_axis
from sim.engine.loop import ClosedLoop

__all__ = ["DEFAULT_CHUNK_STEPS", "AUTO_MIN_STEPS", "DEFAULT_LIMITS", "DivergenceError",
           "Trajectory", "simulate"]

#: Plant steps per ``mapaccum`` chunk when ``chunk_periods`` is not given.  Building a
#: ``mapaccum`` of N iterations costs super-linearly in N (about 0.02 s for 2000, 3.5 s for
#: 100 000 on the development machine), evaluation cost is linear: chunks of a few thousand
#: steps keep both small.
DEFAULT_CHUNK_STEPS = 2000

#: Divergence bounds applied unless overridden (keys: group ``'x'``/``'u'``/``'log'``, a signal
#: name, or a dotted prefix such as ``'pitch'`` for ``'pitch.theta1'``).  Non-finite values are
#: always divergence.
DEFAULT_LIMITS: Mapping[str, float] = MappingProxyType({"x": 1e6, "u": 1e9})

# --------------------------------------------------------------------------------------------
# errors and small validators
# --------------------------------------------------------------------------------------------

class DivergenceError(RuntimeError):
    """The simulation left its admissible region (non-finite value or a bound exceeded).

    Attributes
    ----------
    time : float
        First sample time (s) at which an offending value appears.
    signal : str
        Name of the offending signal (plant state, input or controller log entry).
    axis : str or None
        Axis of that signal ('pitch', 'roll', 'yaw') when known (see :func:`signal_axis`).
    value : float
        The offending value (may be ``inf`` or ``nan``).
    limit : float
        The bound that applied (``inf`` when only finiteness was required).
    group : str or None
        ``'x'`` (plant state), ``'u'`` (input) or ``'log'`` (controller log).
    """

    def __init__(self, *, time, signal, axis, value, limit=math.inf, group=None):
        self.time = float(time)
        self.signal = str(signal)
        self.axis = axis
        self.value = float(value)
        self.limit = float(limit)
        self.group = group
        where = f" on axis '{axis}'" if axis else ""
        if math.isfinite(self.value) and math.isfinite(self.limit):
            bound = f"limit {self.limit:.3g}"
        else:
            bound = "non-finite"
        super().__init__(
            f"simulation diverged at t = {self.time:.3f} s: signal '{self.signal}'{where} = "
            f"{self.value:.6g} ({bound})"
        )

    def __reduce__(self):
        return (_rebuild_divergence, (self.time, self.signal, self.axis, self.value,
                                      self.limit, self.group))


def _rebuild_divergence(time, signal, axis, value, limit, group):
    return DivergenceError(time=time, signal=signal, axis=axis, value=value, limit=limit,
                           group=group)

# --------------------------------------------------------------------------------------------
# trajectory and simulate
# --------------------------------------------------------------------------------------------

def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Result of :func:`simulate`: one row per plant sample ``t_i = i plant_dt``, ``i = 0..N``.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times (s), ``t[0] = 0``.
    x : ndarray (N+1, nx)
        Plant state at ``t_i`` (row 0 = ``x0``).
    u : ndarray (N+1, nu)
        Input held on ``[t_i, t_{i+1})`` (ZOH, right-continuous).
    log : ndarray (N+1, nl)
        Controller log of the control period containing ``t_i`` (held between samples).
    reference : ndarray (N+1, nr)
        Reference sequence at the plant rate (the controller samples it at period starts).
    disturbance : ndarray (N+1, nd)
        Disturbance sequence at the plant rate (held over each plant step).
    state_names, input_names, log_names, reference_names, disturbance_names : tuple of str
    plant_name, controller_name : str
    plant_dt, control_dt : float
        Plant step and control period (s).
    u_cmd : ndarray (N+1, nc)
        The controller's command of the period containing ``t_i`` (before the actuator; equal
        to ``u`` without one).
    command_names : tuple of str
    parameters : ndarray (n_p,)
        The run-time parameters of the run; ``parameter_names`` their names.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    log: np.ndarray
    reference: np.ndarray
    disturbance: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    log_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    plant_name: str
    controller_name: str
    plant_dt: float
    control_dt: float
    u_cmd: np.ndarray | None = None
    command_names: tuple[str, ...] = ()
    parameters: np.ndarray | None = None
    parameter_names: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        """All signal names: states, inputs, log, reference, disturbance, commands."""
        return (self.state_names + self.input_names + self.log_names + self.reference_names
                + self.disturbance_names + tuple(self.command_names))

    def signal(self, name: str) -> np.ndarray:
        """Column of the signal ``name`` (searched in x, u, log, reference, disturbance, u_cmd)."""
        for names, data in ((self.state_names, self.x), (self.input_names, self.u),
                            (self.log_names, self.log), (self.reference_names, self.reference),
                            (self.disturbance_names, self.disturbance),
                            (tuple(self.command_names), self.u_cmd)):
            if name in names:
                return data[:, names.index(name)]
        raise KeyError(f"name: no signal {name!r}; known: {', '.join(self.names)}")


def _sequence(name: str, value, t: np.ndarray, width: int, *, default_zero: bool) -> np.ndarray:
    """Evaluate/validate an input sequence to shape (len(t), width)."""
    n = t.size
    if value is None:
        if default_zero:
            return np.zeros((n, width))
        raise TypeError(f"{name}: required")
    if callable(value):
        try:
            arr = value(t.copy())
        except Exception as exc:
            raise ValueError(f"{name}: calling it on the time grid (shape {t.shape}) failed: "
                             f"{exc}") from exc
        origin = f"{name}(t)"
    else:
        arr = value
        origin = name
    if isinstance(arr, (str, bytes)):
        raise TypeError(f"{name}: expected a callable or an array, got {type(arr).__name__}")
    try:
        arr = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a callable or a numeric array, got "
                        f"{type(value).__name__}") from exc
    if arr.ndim == 0:
        arr = np.full((n, width), float(arr))
    elif arr.ndim == 1 and width == 1 and arr.shape[0] == n:
        arr = arr.reshape(n, 1)
    elif arr.ndim == 1 and arr.shape[0] == width and n != width:
        arr = np.broadcast_to(arr, (n, width))
    if arr.shape != (n, width):
        raise ValueError(f"{name}: {origin} must have shape ({n}, {width}) (one row per plant "
                         f"sample, N+1 = {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite")
    return arr


def _limit_vector(limits, loop: ClosedLoop):
    """Per-output-row bound (inf = only finiteness) from DEFAULT_LIMITS updated with limits."""
    if limits is not None and not isinstance(limits, Mapping):
        raise TypeError(f"limits: expected a dict name -> bound, got {type(limits).__name__}")
    p, c = loop.plant, loop.controller
    groups = (("x",) * p.nx + ("u",) * p.nu + ("log",) * c.nl
              + ("u",) * (len(loop.output_names) - p.nx - p.nu - c.nl))
    names = loop.output_names
    merged = dict(DEFAULT_LIMITS)
    user = dict(limits or {})
    for key, val in user.items():
        if not isinstance(key, str):
            raise TypeError(f"limits: keys must be str, got {key!r}")
        v = _real(f"limits[{key!r}]", val, positive=True, finite=False)
        if key not in ("x", "u", "log") and not any(
                n == key or n.startswith(key + ".") for n in names):
            raise ValueError(f"limits: key {key!r} matches no signal; use 'x', 'u', 'log', a "
                             f"signal name or a dotted prefix (signals: {', '.join(names)})")
        merged[key] = v
    lim = np.full(len(names), math.inf)
    for j, (n, g) in enumerate(zip(names, groups)):
        best, rank = None, -1
        for key, v in merged.items():
            if key == n:
                r = 10_000
            elif n.startswith(key + "."):
                r = 1 + len(key)
            elif key == g:
                r = 0
            else:
                continue
            if r > rank:
                best, rank = v, r
        if best is not None:
            lim[j] = best
    return lim, groups


def _axis_of_row(loop: ClosedLoop, j: int) -> str | None:
    p = loop.plant
    name = loop.output_names[j]
    if j < p.nx and p.state_axes is not None:
        return p.state_axes[j]
    if p.nx <= j < p.nx + p.nu and p.input_axes is not None:
        return p.input_axes[j - p.nx]
    return signal_axis(name)


#: ``engine='auto'`` compiles (:mod:`sim.engine.compiled`) only runs of at least this many plant steps
#: (10 s at 2 kHz; the paper's 60 s runs have 120 000): a first build of a loop structure costs
#: about 0.2-1 s of C compilation (cached on disk afterwards), the SX engine about 2 us per
#: step, so shorter runs stay on SX unless the loop already holds its compiled chunk.
AUTO_MIN_STEPS = 20_000


def _first_offence(block: np.ndarray, lim_cmp: np.ndarray):
    """``(row, column)`` of the first entry of ``block`` with ``not |v| <= lim``, or None.

    Two column reductions (no temporaries of the block's size) decide; only a failing block is
    searched element by element.  NaN fails every comparison.
    """
    if block.size == 0:
        return None
    if np.all(block.max(axis=0) <= lim_cmp) and np.all(-block.min(axis=0) <= lim_cmp):
        return None
    bad = ~(np.abs(block) <= lim_cmp)
    i, j = (int(a[0]) for a in np.nonzero(bad))
    return i, j


class _Runner:
    """Evaluate one chunk function on NumPy buffers (no DM conversion, no per-step objects).

    ``engine='sx'``: the ``mapaccum`` chunk (``P`` repeated per period), checked afterwards with
    :func:`_first_offence`; ``engine='compiled'``: the compiled chunk, checked in C as written
    (``status``).  ``run(s, W, Y)`` writes the outputs into ``Y`` (C-order ``(K M, n_out)``)
    and returns the state after the chunk; ``offence(n_rows)`` the first offending
    ``(row, column)`` among the first ``n_rows`` rows of the last call, or None.
    """

    def __init__(self, fn: ca.Function, n_periods: int, n_state: int, p: np.ndarray, *,
                 engine: str = "sx", lim_cmp: np.ndarray | None = None):
        self.fn, self.engine = fn, engine
        p = np.asarray(p, dtype=float).reshape(1, -1)
        self.lim = None if lim_cmp is None else np.ascontiguousarray(lim_cmp, dtype=float)
        self.Y = None
        if engine == "compiled":
            self.S = np.zeros((1, n_state))
            self.P = np.ascontiguousarray(p)
            self.status = np.full(2, -1.0)
            if self.lim is None:
                self.lim = np.full(fn.numel_in(3), np.finfo(float).max)
        else:
            self.S = np.zeros((n_periods, n_state))  # col-major (ns x K) == C-order (K x ns)
            self.P = np.ascontiguousarray(np.repeat(p, n_periods, axis=0))
        try:
            self.buf, self.trig = fn.buffer()
        except (AttributeError, NotImplementedError, RuntimeError):  # pragma: no cover
            self.buf = None

    def __call__(self, s: np.ndarray, W: np.ndarray, Y: np.ndarray) -> np.ndarray:
        self.Y = Y
        s = np.ascontiguousarray(s, dtype=float)
        if self.buf is not None:
            b = self.buf
            b.set_arg(0, memoryview(s))
            b.set_arg(1, memoryview(W))
            b.set_arg(2, memoryview(self.P))
            b.set_res(0, memoryview(self.S))
            b.set_res(1, memoryview(Y))
            if self.engine == "compiled":
                b.set_arg(3, memoryview(self.lim))
                b.set_res(2, memoryview(self.status))
            self.trig()
            if b.ret() != 0:  # pragma: no cover
                raise RuntimeError(f"casadi evaluation of {self.fn.name()} failed")
        elif self.engine == "compiled":  # pragma: no cover - old CasADi
            S, Yd, st = self.fn(s, W.T, self.P.T, self.lim)
            self.S[...] = np.asarray(S).T
            Y[...] = np.asarray(Yd).T
            self.status[...] = np.asarray(st).ravel()
        else:  # pragma: no cover - old CasADi
            S, Yd = self.fn(s, W.T, self.P.T)
            self.S[...] = np.asarray(S).T
            Y[...] = np.asarray(Yd).T
        return self.S[-1].copy()

    def offence(self, n_rows: int):
        if self.engine == "compiled":
            i = int(self.status[0])
            return (i, int(self.status[1])) if 0 <= i < n_rows else None
        return _first_offence(self.Y[:n_rows], self.lim)


def _vector(name, value, size):
    """A finite float vector of ``size`` entries (``(1, size)`` and ``(size, 1)`` accepted)."""
    if value is None:
        raise TypeError(f"{name}: required")
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected {size} numbers") from exc
    if v.ndim > 1 and v.size == size:
        v = v.reshape(-1)
    if v.shape != (size,):
        raise ValueError(f"{name}: expected {size} values, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: must be finite")
    return v


def _step_count(loop: ClosedLoop, duration) -> int:
    """``N = duration / plant_dt`` (a positive integer, relative tolerance 1e-9;
    :func:`sim.engine.signals.step_count`)."""
    from sim.engine.signals import step_count

    return step_count(duration, loop.plant_dt)


def _initial_state(loop: ClosedLoop, x0, z0=None, xa0=None, xs0=None, *, where: str = ""
                   ) -> np.ndarray:
    """The closed-loop state ``s = [z; xa; xs; x]`` at ``t = 0`` (defaults from the loop).

    ``where`` is appended to the argument names in messages (``'x0[3]'`` for a batch run).
    """
    c = loop.controller
    x0 = _vector(f"x0{where}", x0, loop.plant.nx)
    z0 = c.z0 if z0 is None else _vector(f"z0{where}", z0, c.nz)
    xa0 = (np.zeros(0) if loop.actuator is None else loop.actuator.xa0) if xa0 is None else \
        _vector(f"xa0{where}", xa0, loop.na)
    xs0 = (np.zeros(0) if loop.sensor is None else loop.sensor.xs0) if xs0 is None else \
        _vector(f"xs0{where}", xs0, loop.ns)
    return np.concatenate([z0, xa0, xs0, x0])


def _chunk_periods(loop: ClosedLoop, chunk_periods) -> int:
    if chunk_periods is None:
        return max(1, -(-DEFAULT_CHUNK_STEPS // loop.steps_per_period))
    return _integer("chunk_periods", chunk_periods)


def _choose_engine(loop: ClosedLoop, engine, steps: int, n_periods: int) -> str:
    """``'sx'`` or ``'compiled'`` for ``engine`` and a run of ``steps`` plant steps."""
    from sim.engine.compiled import resolve_engine

    if engine == "auto" and steps < AUTO_MIN_STEPS and \
            ("compiled", n_periods) not in loop._chunks:
        return resolve_engine("sx")
    return resolve_engine(engine)


def _compiled_or_sx(loop: ClosedLoop, engine: str, chosen: str, n_periods: int):
    """The compiled chunk function, or None (SX) when ``'auto'`` cannot build it."""
    if chosen != "compiled":
        return None
    from sim.engine.compiled import CompileError, _notice

    try:
        return loop.chunk_function(n_periods, engine="compiled")
    except (CompileError, RuntimeError, NotImplementedError) as exc:
        if engine == "compiled":
            if isinstance(exc, CompileError):
                raise
            raise CompileError(f"engine: the loop cannot be compiled: {exc}") from exc
        _notice("build", f"hover-adaptive: compiled engine unavailable ("
                         f"{' '.join(str(exc).split())[:200]}); simulating with the SX engine")
        return None


def _record_rows(n: int, every: int) -> np.ndarray | None:
    """Rows kept by ``record_every`` (None = all): every ``every``-th sample and the last, the
    rule of the trajectory files (:func:`sim.engine.signals.decimated_rows` at a rate of one
    row per ``every`` plant steps)."""
    if every == 1:
        return None
    from sim.engine.signals import decimated_rows

    return decimated_rows(n, 1.0, 1.0 / every)


def simulate(loop: ClosedLoop, *, x0, duration, reference, disturbance=None, noise=None,
             z0=None, xa0=None, xs0=None, p=None, chunk_periods: int | None = None,
             limits=None, engine: str = "auto", record_every: int = 1) -> Trajectory:
    """Simulate a :class:`ClosedLoop` from ``x0`` over ``[0, duration]``.

    Parameters
    ----------
    loop : ClosedLoop
    x0 : array_like (nx,)
        Initial plant state.
    duration : float
        Simulated time (s), > 0, an integer multiple ``N plant_dt`` (relative tol. 1e-9).
    reference : callable or array_like
        ``reference(t)`` evaluated once on the time grid ``t`` (shape (N+1,)), or an array, of
        shape (N+1, nr) ((N+1,) when nr = 1; a scalar or an (nr,) vector = constant).
    disturbance, noise : callable, array_like or None
        Same conventions with widths ``nd`` and ``nv`` (noise entering ``controller.measure``);
        ``None`` = zeros.
    z0 : array_like (nz,), optional
        Controller initial state (default ``loop.controller.z0``).
    xa0 : array_like (na,), optional
        Actuator initial state (default ``loop.actuator.xa0``).
    xs0 : array_like (ns,), optional
        Sensor initial state (default ``loop.sensor.xs0``).
    p : array_like (n_p,) or dict, optional
        Run-time parameters (plant's then controller's, :attr:`ClosedLoop.parameter_names`):
        a whole vector or ``{name: value}`` overrides of ``loop.p0``.  One built loop serves
        every value.
    chunk_periods : int, optional
        Control periods per chunk (default: about DEFAULT_CHUNK_STEPS plant steps).  Results
        do not depend on it.
    limits : dict, optional
        Divergence bounds ``|value| <= limit`` merged over :data:`DEFAULT_LIMITS`.  Keys:
        ``'x'``, ``'u'``, ``'log'`` (whole group), a signal name (``'tau_x'``), or a dotted
        prefix (``'pitch'`` bounds ``'pitch.theta1'``, ...); most specific key wins; ``inf``
        removes a bound.  Non-finite values are always divergence.
    engine : {'auto', 'sx', 'compiled'}
        ``'sx'``: CasADi's virtual machine evaluates the ``mapaccum`` chunks; ``'compiled'``:
        the whole run in C, built once per loop structure and cached on disk
        (:mod:`sim.engine.compiled`: one call of its whole-run entry, the record written
        signal-major, so the arrays are column-contiguous transposed views; agrees with
        ``'sx'`` to rounding, 6-8x faster); no C
        compiler: a one-line :class:`sim.engine.compiled.CompilerNotice` and ``'sx'``.  ``'auto'``
        (default): ``'compiled'`` for runs of at least :data:`AUTO_MIN_STEPS` plant steps or
        when the loop already holds its compiled chunk, else ``'sx'``.
    record_every : int
        Keep every ``record_every``-th sample (rows ``0, k, 2k, ...`` and always the last, as
        the trajectory files decimate); divergence is still checked on every sample.  Default
        1 (every plant step).

    Returns
    -------
    Trajectory
        With ``record_every > 1`` its arrays hold the kept rows only (``t`` gives their times).

    Raises
    ------
    DivergenceError
        At the end of the first chunk containing an offending sample, naming the first offending
        time, signal and axis (the simulation stops there).
    ValueError, TypeError
        Bad arguments; the message starts with the argument name.
    sim.engine.compiled.CompileError
        ``engine='compiled'`` and the compiler fails on the generated code.
    """
    if not isinstance(loop, ClosedLoop):
        raise TypeError(f"loop: expected a ClosedLoop (see build_closed_loop), got "
                        f"{type(loop).__name__}")
    pv, c = p, loop.controller
    p = loop.plant
    M, dt = loop.steps_per_period, loop.plant_dt
    N = _step_count(loop, duration)
    t = np.arange(N + 1) * dt
    s = _initial_state(loop, x0, z0, xa0, xs0)
    pvec = loop.parameters(pv)
    R = _sequence("reference", reference, t, c.nr, default_zero=c.nr == 0)
    D = _sequence("disturbance", disturbance, t, p.nd, default_zero=True)
    V = _sequence("noise", noise, t, loop.n_noise, default_zero=True)
    K = _chunk_periods(loop, chunk_periods)
    lim, groups = _limit_vector(limits, loop)
    lim_cmp = np.where(np.isfinite(lim), lim, np.finfo(float).max)
    every = _integer("record_every", record_every)
    fn_c = _compiled_or_sx(loop, engine, _choose_engine(loop, engine, N, K), K)

    if fn_c is not None:
        run_c = _compiled_run_of(loop, K)
        if run_c is not None:
            return _simulate_compiled(loop, run_c, t=t, s=s, pvec=pvec, R=R, D=D, V=V,
                                      disturbance=disturbance, noise=noise, lim=lim,
                                      lim_cmp=lim_cmp, groups=groups, every=every)
    P = N // M + 1                      # periods needed to reach sample N (row N included)
    if fn_c is not None:                # one compiled chunk length: pad the last chunk
        P = -(-P // K) * K
    rows = P * M
    # the period inputs [ref; d; noise] of one chunk, filled per chunk (cache-resident, no full
    # copy of the sequences); omitted sequences stay zero; rows beyond the horizon repeat
    # sample N (their outputs are discarded)
    Wc = np.zeros((K * M, loop.n_w))
    nr, nd = R.shape[1], D.shape[1]
    sources = [(slice(0, nr), R)] + ([(slice(nr, nr + nd), D)] if disturbance is not None
                                     else []) + \
        ([(slice(nr + nd, loop.n_w), V)] if noise is not None else [])
    keep = _record_rows(N + 1, every)
    if keep is None:
        Y = np.empty((rows, loop.n_out))
    else:
        Y = np.empty((keep.size, loop.n_out))
        Yc = np.empty((K * M, loop.n_out))  # one chunk, reused
    runners: dict[int, _Runner] = {}
    period = 0
    while period < P:
        k = K if fn_c is not None else min(K, P - period)
        run = runners.get(k)
        if run is None:
            run = runners[k] = _Runner(fn_c if fn_c is not None else loop.chunk_function(k), k,
                                       loop.n_state, pvec, lim_cmp=lim_cmp,
                                       engine="sx" if fn_c is None else "compiled")
        r0, r1 = period * M, (period + k) * M
        r1c = min(r1, N + 1)
        Wk = Wc[:r1 - r0]
        for cols, seq in sources:
            Wk[:r1c - r0, cols] = seq[r0:r1c]
            Wk[r1c - r0:, cols] = seq[N]
        out = Y[r0:r1] if keep is None else Yc[:r1 - r0]
        s = run(s, Wk, out)
        bad = run.offence(r1c - r0)
        if bad is not None:
            i, j = bad
            raise DivergenceError(time=t[r0 + i], signal=loop.output_names[j],
                                  axis=_axis_of_row(loop, j), value=out[i, j],
                                  limit=lim[j], group=groups[j])
        if keep is not None:
            a, b = np.searchsorted(keep, (r0, r1c))
            Y[a:b] = out[keep[a:b] - r0]
        period += k

    if keep is None:
        Y = Y[:N + 1]
    else:
        t, R, D = t[keep], R[keep], D[keep]
    return _trajectory(loop, Y, t, R, D, pvec)


def _compiled_run_of(loop: ClosedLoop, K: int):
    """The loop's :class:`sim.engine.compiled.CompiledRun` (its chunk library is built), or
    None when that library has no whole-run entry."""
    from sim.engine.compiled import compiled_run

    try:
        return compiled_run(loop, K)
    except (AttributeError, OSError):  # pragma: no cover - a library without the entry
        return None


def _simulate_compiled(loop, run_c, *, t, s, pvec, R, D, V, disturbance, noise, lim, lim_cmp,
                       groups, every) -> "Trajectory":
    """One run through the whole-run entry of the compiled library: the record is written
    signal-major in one call (:class:`sim.engine.compiled.CompiledRun`)."""
    n_rows = t.size
    keep = _record_rows(n_rows, every)
    n_rec = n_rows if keep is None else keep.size
    Yt = np.empty((loop.n_out, n_rec))
    f64 = np.float64
    Rc = np.ascontiguousarray(R, dtype=f64)
    Dc = np.ascontiguousarray(D, dtype=f64) if disturbance is not None else None
    Vc = np.ascontiguousarray(V, dtype=f64) if noise is not None else None
    row, j, value = run_c(np.ascontiguousarray(s, dtype=f64), Rc, Dc, Vc,
                          np.ascontiguousarray(pvec, dtype=f64),
                          np.ascontiguousarray(lim_cmp, dtype=f64), n_rows, every, Yt)
    if row >= 0:
        raise DivergenceError(time=t[row], signal=loop.output_names[j],
                              axis=_axis_of_row(loop, j), value=value, limit=lim[j],
                              group=groups[j])
    if keep is not None:
        t, R, D = t[keep], R[keep], D[keep]
    return _trajectory(loop, Yt.T, t, R, D, pvec)


def _trajectory(loop, Y, t, R, D, pvec) -> "Trajectory":
    """The :class:`Trajectory` of a record ``Y`` (rows = samples; C-order from the chunked
    engines, a transposed signal-major block from the whole-run one: every array a view)."""
    p, c = loop.plant, loop.controller
    dt = loop.plant_dt
    Y.setflags(write=False)             # x, u, log are read-only column views of one block
    nx, nu, nl = p.nx, p.nu, c.nl
    return Trajectory(
        t=_readonly(t), x=Y[:, :nx], u=Y[:, nx:nx + nu], log=Y[:, nx + nu:nx + nu + nl],
        reference=_readonly(R), disturbance=_readonly(D),
        state_names=p.state_names, input_names=p.input_names, log_names=c.log_names,
        reference_names=c.reference_names, disturbance_names=p.disturbance_names,
        plant_name=p.name, controller_name=c.name, plant_dt=dt, control_dt=c.dt,
        u_cmd=Y[:, nx + nu + nl:], command_names=loop.output_names[nx + nu + nl:],
        parameters=pvec, parameter_names=loop.parameter_names,
    )
