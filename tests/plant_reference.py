"""Independent reference solution of the PamPlant equations (docs/paper-reading.md, "Plant"), by scipy Radau.

    M y'' + B y' + K y = F0 + F1 p - M g + F_ext,     M = m0 + load
    K = K10 + K11 p if p > p0 else K20 + K21 p        (switch on the actual pressure)
    B = B10 + B11 p if y' >= 0 else B20 + B21 p       (inflation / deflation, on the velocity sign)
    p' = (sat(p_cmd) - p) / tau_p  if tau_p > 0,  else  p = sat(p_cmd),  sat to [p_min, p_max]

The plant starts at rest at y_start with the holding pressure. Each communication interval is
integrated on its own with the input held (`simulate`), or with the input a given function of
time (`simulate_continuous`, for Model Exchange: then without a lag the p0 crossing is the
input's), and the right-hand side is smooth between two events:
a velocity reversal or a crossing of p0 ends the integration at the located root and it restarts
there with the other branch. Without that split a stiff solver would step over the kinks, and the
reference would be no better than the integrator under test.

This module shares no code with the FMU: it is what the FMU is checked against.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import Radau, solve_ivp
from scipy.linalg import lapack

#: Radau's relative tolerance (tight enough that its own error, ~1e-13 m, is far below the bounds it checks).
RTOL = 1e-11
#: Absolute tolerances of (y [m], v [m/s], p [Pa]). 1e-12 m is 1/20 000 of the 2e-8 m the plant is
#: held to; tightening all three by 100x moves the reference by ~1e-15 m on the 2 s test profile.
ATOL = (1e-12, 1e-11, 1e-6)
#: Limit of events inside one communication interval; more means the solution chatters.
MAX_EVENTS_PER_INTERVAL = 50


class _Radau(Radau):
    """scipy's Radau IIA (order 5), its dense LU factor and solve called straight through LAPACK's
    getrf/getrs. On this 3-state problem the checks of the general scipy.linalg wrappers took a
    third of the run time; the arithmetic is the same."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)

        def lu(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            self.nlu += 1
            getrf = lapack.zgetrf if np.iscomplexobj(a) else lapack.dgetrf
            factor, pivots, info = getrf(a, overwrite_a=True)
            if info < 0:
                raise ValueError(f"getrf: illegal argument {-info}")
            return factor, pivots

        def solve_lu(lu_piv: tuple[np.ndarray, np.ndarray], b: np.ndarray) -> np.ndarray:
            factor, pivots = lu_piv
            getrs = lapack.zgetrs if np.iscomplexobj(factor) else lapack.dgetrs
            x, info = getrs(factor, pivots, b)
            if info < 0:
                raise ValueError(f"getrs: illegal argument {-info}")
            return x

        self.lu, self.solve_lu = lu, solve_lu


@dataclass(frozen=True)
class PlantParams:
    """Parameters of the plant, named and defaulted as PamPlant's (Table I as docs/paper-reading.md reads it)."""

    F0: float = -202.32  # N, eq 5
    F1: float = 0.007  # N/Pa, eq 5
    K10: float = 17845.0  # N/m, eq 6 (p > p0)
    K11: float = 0.011  # N/(m Pa)
    K20: float = 77548.0  # N/m, eq 7 (p <= p0)
    K21: float = -0.206  # N/(m Pa)
    B10: float = 1546.0  # N s/m, eq 3 (inflation)
    B11: float = 0.067  # N s/(m Pa)
    B20: float = 15424.0  # N s/m, eq 4 (deflation)
    B21: float = 0.0040  # N s/(m Pa)
    p0: float = 325420.0  # Pa, spring switch
    m0: float = 1.0  # kg, fixture mass
    load: float = 0.0  # kg
    g: float = 9.81  # m/s^2
    tau_p: float = 0.0  # s, pressure lag, 0 = none
    p_min: float = 0.0  # Pa
    p_max: float = 700e3  # Pa
    y_start: float = 0.0  # m
    v_start: float = 0.0  # m/s

    @property
    def M(self) -> float:
        """Moving mass [kg]."""
        return self.m0 + self.load

    def replace(self, **changes: float) -> PlantParams:
        """A copy with some parameters changed."""
        return dataclasses.replace(self, **changes)

    def spring(self, p: float) -> tuple[float, float]:
        """(K0, K1) of the branch that pressure p selects."""
        return (self.K10, self.K11) if p > self.p0 else (self.K20, self.K21)

    def damping(self, inflation: bool) -> tuple[float, float]:
        """(B0, B1) of the inflation or deflation branch."""
        return (self.B10, self.B11) if inflation else (self.B20, self.B21)

    def saturate(self, p: float) -> float:
        """The command clipped to [p_min, p_max]."""
        return min(max(p, self.p_min), self.p_max)


def holding_pressure(params: PlantParams, y: float, f_ext: float = 0.0) -> float:
    """Pressure that holds the plant at rest at y: K(p) y = F0 + F1 p - M g + F_ext solved for p.

    On the low spring branch this is docs/paper-reading.md's p_hold(y) = (K20 y - F0 + M g) / (F1 - K21 y); the
    high branch is taken only when the low-branch solution lies above p0.
    """
    def on_branch(k0: float, k1: float) -> float:
        return (k0 * y - params.F0 + params.M * params.g - f_ext) / (params.F1 - k1 * y)

    p = on_branch(params.K20, params.K21)
    if p > params.p0:
        p = on_branch(params.K10, params.K11)
    return p


def _acceleration(params: PlantParams, y: float, v: float, p: float, f_ext: float,
                  inflation: bool) -> float:
    k0, k1 = params.spring(p)
    b0, b1 = params.damping(inflation)
    force = params.F0 + params.F1 * p - params.M * params.g + f_ext
    return (force - (b0 + b1 * p) * v - (k0 + k1 * p) * y) / params.M


def _moving_up(params: PlantParams, y: float, v: float, p: float, p_cmd: float,
               f_ext: float) -> bool:
    """Branch at a point of the trajectory: the sign of the first non-zero derivative of y.

    At v = 0 the acceleration is the same on both branches (B multiplies v), so it tells which way
    the velocity leaves zero; at rest with a = 0 the jerk, (F1 - K1 y) p' / M, does.
    """
    if v != 0.0:
        return v > 0.0
    a = _acceleration(params, y, 0.0, p, f_ext, True)
    if a != 0.0:
        return a > 0.0
    if params.tau_p > 0.0:
        _, k1 = params.spring(p)
        jerk = (params.F1 - k1 * y) * (p_cmd - p) / (params.tau_p * params.M)
        return jerk >= 0.0
    return True


@dataclass
class Trajectory:
    """Samples at the communication points t_0 .. t_N: time, position, velocity, pressure."""

    t: np.ndarray
    y: np.ndarray
    v: np.ndarray
    p: np.ndarray
    events: int


def _integrate_interval(params: PlantParams, t0: float, t1: float, state: np.ndarray,
                        p_cmd: float | Callable[[float], float],
                        f_ext: float) -> tuple[np.ndarray, int]:
    """State at t1 from state = (y, v, p) at t0 under the held inputs, or under the saturated
    command p_cmd(t) when it is a function; also the number of events."""
    lag = params.tau_p > 0.0
    held = not callable(p_cmd)
    command: Callable[[float], float] = (lambda _t: p_cmd) if held else p_cmd
    t, x = t0, state.copy()

    def pressure(t: float, z: np.ndarray) -> float:
        """The state p, or without a lag under a continuous input the command itself."""
        return z[2] if lag or held else command(t)

    up = _moving_up(params, x[0], x[1], pressure(t, x), command(t), f_ext)
    # On p = p0 the branch is the one the pressure moves into.
    high = pressure(t, x) > params.p0 or (x[2] == params.p0 and lag and command(t) > params.p0)
    m = params.M
    bias = params.F0 - m * params.g + f_ext
    for events in range(MAX_EVENTS_PER_INTERVAL + 1):
        k0, k1 = (params.K10, params.K11) if high else (params.K20, params.K21)
        b0, b1 = params.damping(up)

        def rhs(t: float, z: np.ndarray) -> np.ndarray:
            y, v, _ = z
            p = pressure(t, z)
            a = (bias + params.F1 * p - (b0 + b1 * p) * v - (k0 + k1 * p) * y) / m
            dp = (command(t) - p) / params.tau_p if lag else 0.0
            return np.array([v, a, dp])

        def jac(t: float, z: np.ndarray) -> np.ndarray:
            y, v, _ = z
            p = pressure(t, z)
            dp_state = 1.0 if lag or held else 0.0
            return np.array([
                [0.0, 1.0, 0.0],
                [-(k0 + k1 * p) / m, -(b0 + b1 * p) / m,
                 dp_state * (params.F1 - b1 * v - k1 * y) / m],
                [0.0, 0.0, -1.0 / params.tau_p if lag else 0.0],
            ])

        def reversal(_t: float, z: np.ndarray) -> float:
            return z[1]

        reversal.terminal = True
        reversal.direction = -1.0 if up else 1.0

        def p0_crossing(t: float, z: np.ndarray) -> float:
            return pressure(t, z) - params.p0

        p0_crossing.terminal = True
        p0_crossing.direction = -1.0 if high else 1.0

        sol = solve_ivp(rhs, (t, t1), x, method=_Radau, rtol=RTOL, atol=ATOL, jac=jac,
                        events=[reversal, p0_crossing] if lag or not held else [reversal])
        if sol.status == -1:
            raise RuntimeError(f"Radau failed on [{t}, {t1}]: {sol.message}")
        if sol.status == 0:
            return sol.y[:, -1], events
        # An event: restart exactly on the switching surface with the other branch.
        if sol.t_events[0].size:
            t, x = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
            x[1] = 0.0
            up = not up
        else:
            t, x = float(sol.t_events[1][0]), sol.y_events[1][0].copy()
            x[2] = params.p0
            high = not high
    raise RuntimeError(f"more than {MAX_EVENTS_PER_INTERVAL} events in [{t0}, {t1}]: chattering")


def simulate(params: PlantParams, p_cmd: np.ndarray, h: float,
             f_ext: np.ndarray | None = None) -> Trajectory:
    """Trajectory under p_cmd[k] (and F_ext[k]) held over [k h, (k+1) h), k = 0 .. len(p_cmd) - 1.

    Communication points are t_k = k h, as a master that computes them from the step count does.
    """
    n = len(p_cmd)
    f_ext = np.zeros(n) if f_ext is None else np.asarray(f_ext, dtype=float)
    t = np.arange(n + 1) * h
    out = np.empty((n + 1, 3))
    p_start = params.saturate(holding_pressure(params, params.y_start, float(f_ext[0])))
    out[0] = (params.y_start, params.v_start, p_start if params.tau_p > 0.0 else
              params.saturate(float(p_cmd[0])))
    events = 0
    for k in range(n):
        cmd = params.saturate(float(p_cmd[k]))
        x = out[k].copy()
        if params.tau_p == 0.0:
            x[2] = cmd
        out[k + 1], e = _integrate_interval(params, float(t[k]), float(t[k + 1]), x, cmd,
                                            float(f_ext[k]))
        events += e
    return Trajectory(t=t, y=out[:, 0], v=out[:, 1], p=out[:, 2], events=events)


def simulate_continuous(params: PlantParams, p_cmd: Callable[[float], float], h: float,
                        steps: int) -> Trajectory:
    """Trajectory under the input p_cmd(t) (F_ext = 0), sampled at t_k = k h, k = 0 .. steps: what
    a Model Exchange importer integrates when it hands the FMU the input at every time it sets."""
    t = np.arange(steps + 1) * h
    out = np.empty((steps + 1, 3))

    def command(time: float) -> float:
        return params.saturate(float(p_cmd(time)))

    p_start = params.saturate(holding_pressure(params, params.y_start))
    out[0] = (params.y_start, params.v_start, p_start if params.tau_p > 0.0 else command(0.0))
    events = 0
    for k in range(steps):
        out[k + 1], e = _integrate_interval(params, float(t[k]), float(t[k + 1]), out[k], command,
                                            0.0)
        if params.tau_p == 0.0:
            out[k + 1, 2] = command(float(t[k + 1]))
        events += e
    return Trajectory(t=t, y=out[:, 0], v=out[:, 1], p=out[:, 2], events=events)


def aggressive_profile(t: np.ndarray) -> np.ndarray:
    """The aggressive test input, spanning both spring branches' pressures and fast reversals: u = 30 kPa + 150 kPa (1 - cos pi t) + 20 kPa sin(14 pi t) [Pa].

    It crosses p0 and reverses the velocity many times within 2 s.
    """
    return 30e3 + 150e3 * (1.0 - np.cos(np.pi * t)) + 20e3 * np.sin(14.0 * np.pi * t)
