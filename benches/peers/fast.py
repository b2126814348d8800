"""The compiled Python peers of benches/peers/peers.py: numba (`@njit`, `prange`) and JAX (`jax.jit` +
`jax.lax.scan`, f64 on the CPU). Each is imported here; where one cannot be imported its error is kept
(NUMBA_ERROR, JAX_ERROR) and peers.py skips its rows with that message.

The sweep peers do the work of `qov sweep quarter-7dof --controller skyhook --vary csky=... --vary
ksp=...` with the default metrics, on the same samples (the initial state, every step and the final
state, the control force computed at each):

- each run's A from its ksp (A is affine in ksp: A0 + ksp dA, both from `qov ss`), its RK4 step with the
  force held over the step folded into one affine map x1 = S [x0, u, w(t), w(t + dt/2), w(t + dt)] (the
  same RK4 step, as qov's batched kernel folds it), the bump sampled once into a table shared by the runs;
- the classical skyhook force fd = csky vs when vs (vs - vu) > 0, else 0;
- the sprung mass's peak and rms acceleration, the suspension deflection's min and max, the tyre's rms
  dynamic load, ISO 2631-1 a_w at the seat (the Wk filter discretised exactly with the input interpolated
  linearly, as qov's, in its real modal form: four 2 x 2 blocks) and the largest |fd|.
"""

import math

import numpy as np

try:
    import numba
    from numba import njit, prange

    NUMBA_ERROR = None
except Exception as e:  # not installed, or a build that does not load with this numpy
    numba = None
    NUMBA_ERROR = f"{type(e).__name__}: {e}"

try:
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    JAX_ERROR = None
except Exception as e:
    jax = None
    JAX_ERROR = f"{type(e).__name__}: {e}"

# The metrics' order in every peer's result.
METRICS = ["zsp.peak_acceleration", "zsp.rms_acceleration", "suspension.min", "suspension.max",
           "tyre.rms_dynamic_load", "iso2631.a_w", "max_force"]


def rk4_map(A, bu, bw, dt):
    """RK4 with u held over the step as one affine map: x1 = S [x0, u, w0, w_mid, w_end] (A may be a
    stack of matrices, (..., n, n); S is then (..., n, n + 4))."""
    n = A.shape[-1]
    m = n + 4
    X = np.zeros((n, m))
    X[:, :n] = np.eye(n)

    def inputs(road_col):
        E = np.zeros((n, m))
        E[:, n] = bu
        E[:, road_col] = bw
        return E

    k1 = A @ X + inputs(n + 1)
    k2 = A @ (X + 0.5 * dt * k1) + inputs(n + 2)
    k3 = A @ (X + 0.5 * dt * k2) + inputs(n + 2)
    k4 = A @ (X + dt * k3) + inputs(n + 3)
    return X + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _expm(M):
    from scipy.linalg import expm

    return expm(M)


def wk_filter(dt):
    """ISO 2631-1 Wk (ISO 8041 Table 3.1 parameters) discretised for samples dt apart with the input
    interpolated linearly: per 2 x 2 block k, s_k' = phi[k] s_k + g0_k a_prev + g1_k a, and the output
    y = c . s' + d a. Returns (phi (4, 2, 2), g0 (8,), g1 (8,), c (8,), d)."""
    w = lambda hz: 2.0 * math.pi * hz
    q = 1.0 / math.sqrt(2.0)
    w1, w2, w4, w3, w5, w6 = w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35)
    q4, q5, q6 = 0.63, 0.91, 0.91
    # (b2, b1, b0) / (s^2 + a1 s + a0) per section, as the standard's factors made monic.
    sections = [((1.0, 0.0, 0.0), (w1 / q, w1 * w1)),
                ((0.0, 0.0, w2 * w2), (w2 / q, w2 * w2)),
                ((0.0, w4 * w4 / w3, w4 * w4), (w4 / q4, w4 * w4)),
                ((1.0, w5 / q5, w5 * w5), (w6 / q6, w6 * w6))]
    n = 2 * len(sections)
    A, B, c, d = np.zeros((n, n)), np.zeros(n), np.zeros(n), 1.0
    for k, ((b2, b1, b0), (a1, a0)) in enumerate(sections):
        i, j = 2 * k, 2 * k + 1
        A[i, j] = 1.0
        A[j, i] -= a0
        A[j, j] -= a1
        A[j, :] += c
        B[j] += d
        c = c * b2
        c[i] += b0 - b2 * a0
        c[j] += b1 - b2 * a1
        d *= b2
    # The real modal form: each complex pole pair's 2 x 2 block (all four pairs of Wk are complex).
    lam, vec = np.linalg.eig(A)
    cols = []
    for k in np.argsort(-lam.imag):
        if lam[k].imag > 0:
            cols += [vec[:, k].real, vec[:, k].imag]
    T = np.array(cols).T
    Ti = np.linalg.inv(T)
    Am, Bm, Cm = Ti @ A @ T, Ti @ B, c @ T
    phi, g0, g1 = np.zeros((n // 2, 2, 2)), np.zeros(n), np.zeros(n)
    for k in range(n // 2):
        s = slice(2 * k, 2 * k + 2)
        M = np.zeros((4, 4))
        M[:2, :2] = Am[s, s] * dt
        M[:2, 2] = Bm[s] * dt
        M[2, 3] = 1.0
        E = _expm(M)
        phi[k] = E[:2, :2]
        g0[s] = E[:2, 2] - E[:2, 3]
        g1[s] = E[:2, 3]
    return phi, g0, g1, Cm, d


def bump_table(steps, dt, h, t0, T):
    """The bump at every step's start, middle and end (t = i dt, i dt + dt/2, i dt + dt), i = 0..steps."""
    i = np.arange(steps + 1, dtype=float)

    def road(t):
        return np.where((t >= t0) & (t <= t0 + T), 0.5 * h * (1.0 - np.cos(2.0 * np.pi * (t - t0) / T)), 0.0)

    return road(i * dt), road(i * dt + 0.5 * dt), road(i * dt + dt)


class Problem:
    """Everything a sweep peer needs, as plain arrays."""

    def __init__(self, A0, dA, bu, bw, C, dw, outputs, states, csky, ksp, steps, dt, h, t0, T):
        self.A0, self.dA, self.bu, self.bw = A0, dA, bu, bw
        self.csky, self.ksp = np.ascontiguousarray(csky), np.ascontiguousarray(ksp)
        self.steps, self.dt = steps, dt
        self.vs, self.vu = states.index("zsp_dot"), states.index("zu_dot")
        self.vseat = states.index("zst_dot")
        self.cdef, self.ddef = C[outputs.index("suspension_deflection")], dw[outputs.index("suspension_deflection")]
        self.ctyre, self.dtyre = C[outputs.index("tyre_force")], dw[outputs.index("tyre_force")]
        self.road = bump_table(steps, dt, h, t0, T)
        self.wk = wk_filter(dt)


# ---------------------------------------------------------------------------------------------- numba

if numba is not None:

    @njit(cache=False)
    def _bump(t, h, t0, T):
        if t < t0 or t > t0 + T:
            return 0.0
        return 0.5 * h * (1.0 - math.cos(2.0 * math.pi * (t - t0) / T))

    @njit(cache=False)
    def _deriv(A, x, bu, u, bw, w, out):
        n = x.shape[0]
        for i in range(n):
            acc = bu[i] * u + bw[i] * w
            for j in range(n):
                acc += A[i, j] * x[j]
            out[i] = acc

    @njit(cache=False)
    def numba_rk4(A, bu, bw, csky, dt, steps, vs, vu, h, t0, T):
        """The numpy loop's algorithm (RK4, the skyhook force held over the step, the bump at the step's
        start, middle and end), every step's state recorded."""
        n = A.shape[0]
        x = np.zeros(n)
        out = np.empty((steps + 1, n))
        out[0] = x
        k1, k2, k3, k4, y = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        for s in range(steps):
            t = s * dt
            v, vw = x[vs], x[vu]
            u = csky * v if v * (v - vw) > 0.0 else 0.0
            w0, w1, w2 = _bump(t, h, t0, T), _bump(t + 0.5 * dt, h, t0, T), _bump(t + dt, h, t0, T)
            _deriv(A, x, bu, u, bw, w0, k1)
            for i in range(n):
                y[i] = x[i] + 0.5 * dt * k1[i]
            _deriv(A, y, bu, u, bw, w1, k2)
            for i in range(n):
                y[i] = x[i] + 0.5 * dt * k2[i]
            _deriv(A, y, bu, u, bw, w1, k3)
            for i in range(n):
                y[i] = x[i] + dt * k3[i]
            _deriv(A, y, bu, u, bw, w2, k4)
            for i in range(n):
                x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            out[s + 1] = x
        return out

    @njit(cache=False)
    def _rk4_map_nb(A, bu, bw, dt):
        n = A.shape[0]
        m = n + 4
        X = np.zeros((n, m))
        for i in range(n):
            X[i, i] = 1.0
        E1, E2, E3 = np.zeros((n, m)), np.zeros((n, m)), np.zeros((n, m))
        for i in range(n):
            E1[i, n], E2[i, n], E3[i, n] = bu[i], bu[i], bu[i]
            E1[i, n + 1], E2[i, n + 2], E3[i, n + 3] = bw[i], bw[i], bw[i]
        k1 = A @ X + E1
        k2 = A @ (X + 0.5 * dt * k1) + E2
        k3 = A @ (X + 0.5 * dt * k2) + E2
        k4 = A @ (X + dt * k3) + E3
        return X + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    @njit(parallel=True, fastmath={"contract", "reassoc"}, cache=False)
    def _numba_sweep(A0, dA, ksp, csky, bu, bw, dt, steps, w0s, wms, wes, vs, vu, vseat,
                     cdef, ddef, ctyre, dtyre, phi, g0, g1, fc, fd):
        runs = csky.shape[0]
        n = A0.shape[0]
        nf = g0.shape[0]
        out = np.empty((runs, 7))
        for r in prange(runs):
            A = A0 + ksp[r] * dA
            S = _rk4_map_nb(A, bu, bw, dt)
            g = csky[r]
            x, nx = np.zeros(n), np.zeros(n)
            sf, nsf = np.zeros(nf), np.zeros(nf)
            a_prev = 0.0
            peak, ss_acc, dmin, dmax, ss_tyre, ss_w, fmax = 0.0, 0.0, np.inf, -np.inf, 0.0, 0.0, 0.0
            for i in range(steps + 1):
                w = w0s[i]
                v, vw = x[vs], x[vu]
                u = g * v if v * (v - vw) > 0.0 else 0.0
                acc = bu[vs] * u + bw[vs] * w
                seat = bu[vseat] * u + bw[vseat] * w
                defl = ddef * w
                tyre = dtyre * w
                for j in range(n):
                    acc += A[vs, j] * x[j]
                    seat += A[vseat, j] * x[j]
                    defl += cdef[j] * x[j]
                    tyre += ctyre[j] * x[j]
                # The Wk filter (at the first sample its feedthrough alone).
                if i > 0:
                    for k in range(nf // 2):
                        p, q = 2 * k, 2 * k + 1
                        nsf[p] = phi[k, 0, 0] * sf[p] + phi[k, 0, 1] * sf[q] + g0[p] * a_prev + g1[p] * seat
                        nsf[q] = phi[k, 1, 0] * sf[p] + phi[k, 1, 1] * sf[q] + g0[q] * a_prev + g1[q] * seat
                    for k in range(nf):
                        sf[k] = nsf[k]
                y = fd * seat
                for k in range(nf):
                    y += fc[k] * sf[k]
                a_prev = seat
                peak = max(peak, abs(acc))
                ss_acc += acc * acc
                dmin = min(dmin, defl)
                dmax = max(dmax, defl)
                ss_tyre += tyre * tyre
                ss_w += y * y
                fmax = max(fmax, abs(u))
                if i < steps:
                    wm, we = wms[i], wes[i]
                    for p in range(n):
                        s = S[p, n] * u + S[p, n + 1] * w + S[p, n + 2] * wm + S[p, n + 3] * we
                        for j in range(n):
                            s += S[p, j] * x[j]
                        nx[p] = s
                    for p in range(n):
                        x[p] = nx[p]
            samples = steps + 1.0
            out[r, 0] = peak
            out[r, 1] = math.sqrt(ss_acc / samples)
            out[r, 2] = dmin
            out[r, 3] = dmax
            out[r, 4] = math.sqrt(ss_tyre / samples)
            out[r, 5] = math.sqrt(ss_w / samples)
            out[r, 6] = fmax
        return out


def numba_sweep(p, runs=None):
    """The sweep on numba's prange (every run, or the first `runs`), as (runs, 7) metrics."""
    k = slice(None) if runs is None else slice(0, runs)
    phi, g0, g1, fc, fd = p.wk
    w0s, wms, wes = p.road
    return _numba_sweep(p.A0, p.dA, p.ksp[k], p.csky[k], p.bu, p.bw, p.dt, p.steps, w0s, wms, wes,
                        p.vs, p.vu, p.vseat, p.cdef, p.ddef, p.ctyre, p.dtyre, phi, g0, g1, fc, fd)


# ------------------------------------------------------------------------------------------------ JAX

def jax_sweep(p, chunk=None):
    """The sweep as one jitted JAX program over all the runs (state (runs, n), each run's step map
    (runs, n, n + 4), applied by a batched einsum), lax.scan over the samples; with `chunk`, `lax.map`
    over blocks of that many runs, each scanned on its own (its step maps stay in cache: measured here
    4-5 times faster than the 10 000 runs scanned at once). Returns (compiled, args): compiled(*args)
    gives the (7, runs) metrics; the compile is done here (`jit(...).lower(...).compile()`)."""
    n = p.A0.shape[0]
    steps = p.steps
    phi, g0, g1, fc, fd = p.wk
    nf = g0.shape[0]
    # Block-diagonal phi as a dense (nf, nf) matrix for one small matrix product per sample.
    phi_dense = np.zeros((nf, nf))
    for k in range(nf // 2):
        phi_dense[2 * k:2 * k + 2, 2 * k:2 * k + 2] = phi[k]
    vs, vu, vseat = p.vs, p.vu, p.vseat
    bu, bw, dt = p.bu, p.bw, p.dt

    def block(A0, dA, ksp, csky, w0s, wms, wes, cdef, ddef, ctyre, dtyre, phid, g0, g1, fc, fd):
        A = A0[None] + ksp[:, None, None] * dA[None]  # (runs, n, n)
        m = n + 4
        X = jnp.zeros((n, m)).at[:, :n].set(jnp.eye(n))

        def inputs(col):
            return jnp.zeros((n, m)).at[:, n].set(bu).at[:, col].set(bw)

        k1 = A @ X + inputs(n + 1)
        k2 = A @ (X + 0.5 * dt * k1) + inputs(n + 2)
        k3 = A @ (X + 0.5 * dt * k2) + inputs(n + 2)
        k4 = A @ (X + dt * k3) + inputs(n + 3)
        S = X + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)  # (runs, n, n + 4)
        P, su, s0, s1, s2 = S[:, :, :n], S[:, :, n], S[:, :, n + 1], S[:, :, n + 2], S[:, :, n + 3]
        acc_row, seat_row = A[:, vs, :], A[:, vseat, :]  # (runs, n)
        runs = csky.shape[0]
        phit = phid.T

        def probes(x, w):
            v, vw = x[:, vs], x[:, vu]
            u = jnp.where(v * (v - vw) > 0.0, csky * v, 0.0)
            acc = jnp.sum(acc_row * x, axis=1) + bu[vs] * u + bw[vs] * w
            seat = jnp.sum(seat_row * x, axis=1) + bu[vseat] * u + bw[vseat] * w
            defl = x @ cdef + ddef * w
            tyre = x @ ctyre + dtyre * w
            return u, acc, seat, defl, tyre

        def observe(stats, u, acc, defl, tyre, y):
            peak, ss_acc, dmin, dmax, ss_tyre, ss_w, fmax = stats
            return (jnp.maximum(peak, jnp.abs(acc)), ss_acc + acc * acc, jnp.minimum(dmin, defl),
                    jnp.maximum(dmax, defl), ss_tyre + tyre * tyre, ss_w + y * y, jnp.maximum(fmax, jnp.abs(u)))

        def advance(x, u, w, wm, we):
            return jnp.einsum("rij,rj->ri", P, x) + su * u[:, None] + s0 * w + s1 * wm + s2 * we

        def wk(sf, a_prev, seat):
            sf = sf @ phit + g0[None, :] * a_prev[:, None] + g1[None, :] * seat[:, None]
            return sf, sf @ fc + fd * seat

        # Sample 0: the filter's feedthrough alone, then the first step.
        x = jnp.zeros((runs, n))
        zero = jnp.zeros(runs)
        stats = (zero, zero, jnp.full(runs, jnp.inf), jnp.full(runs, -jnp.inf), zero, zero, zero)
        u, acc, seat, defl, tyre = probes(x, w0s[0])
        stats = observe(stats, u, acc, defl, tyre, fd * seat)
        sf = jnp.zeros((runs, nf))
        x = advance(x, u, w0s[0], wms[0], wes[0])

        def sample(carry, road):
            x, sf, a_prev, stats = carry
            w, wm, we = road
            u, acc, seat, defl, tyre = probes(x, w)
            sf, y = wk(sf, a_prev, seat)
            stats = observe(stats, u, acc, defl, tyre, y)
            return (advance(x, u, w, wm, we), sf, seat, stats), None

        # Samples 1..steps-1 step on; the last sample only observes.
        (x, sf, a_prev, stats), _ = jax.lax.scan(sample, (x, sf, seat, stats),
                                                 (w0s[1:steps], wms[1:steps], wes[1:steps]))
        u, acc, seat, defl, tyre = probes(x, w0s[steps])
        sf, y = wk(sf, a_prev, seat)
        stats = observe(stats, u, acc, defl, tyre, y)
        peak, ss_acc, dmin, dmax, ss_tyre, ss_w, fmax = stats
        samples = steps + 1.0
        return jnp.stack([peak, jnp.sqrt(ss_acc / samples), dmin, dmax, jnp.sqrt(ss_tyre / samples),
                          jnp.sqrt(ss_w / samples), fmax])

    def program(A0, dA, ksp, csky, *rest):
        if chunk is None:
            return block(A0, dA, ksp, csky, *rest)
        blocks = jax.lax.map(lambda kc: block(A0, dA, kc[0], kc[1], *rest),
                             (ksp.reshape(-1, chunk), csky.reshape(-1, chunk)))  # (blocks, 7, chunk)
        return jnp.transpose(blocks, (1, 0, 2)).reshape(7, -1)

    if chunk is not None and len(p.csky) % chunk:
        raise ValueError(f"{len(p.csky)} runs are not a multiple of the chunk {chunk}")
    w0s, wms, wes = p.road
    args = tuple(jnp.asarray(a) for a in (p.A0, p.dA, p.ksp, p.csky, w0s, wms, wes, p.cdef, p.ddef, p.ctyre,
                                          p.dtyre, phi_dense, g0, g1, fc, fd))
    compiled = jax.jit(program).lower(*args).compile()
    return compiled, args
