r"""The stacked lanes of the reach tubes (:mod:`drake_lippfm.analysis.reach`):
one RK4 step of the saturated closed loop and the tube-radius update of every
lane, fused on preallocated rows.

Each lane is one box's tube: its centre y, f(y), R y and R f(y) (R the
terminal norm's factor, P = Rᵀ R), the commands u* = -K y of the last step,
the box centre, the tube radius r and a point radius (below). The rows live in
one (rows, capacity) buffer; a finished lane's column is given to the next
queued box, so a stack stays full without copying.

**The same numbers as the library's closed loop.** The right-hand side is
:func:`drake_lippfm.model.closed_loop.closed_loop_rhs` with the hip stop off
(``ControlLaw`` u = clip(-K x), ``dynamics.accelerations_from_trig``, no
push), written out operation by operation in the same order: the four
products of each ``K x`` and ``R x`` added one after the other (what
``einsum`` does on two or more lanes), ``mu·g`` formed as
``dynamics.accelerations_from_trig`` forms it, the RK4 sums as
:func:`~drake_lippfm.model.integrators.rk4_step` adds them. Every operation is
element-wise, so a lane's numbers do not depend on the other lanes nor on
its column. ``tests/test_reach.py`` checks the tube centres against
``rk4_step`` of ``closed_loop_rhs``.

**The tube update** is the one of :mod:`drake_lippfm.analysis.reach` (the
module docstring there states the bound): the defect from the chord, the
a-priori radius from the global constants, the spans of (-K y, theta_a,
theta_w) over the step widened by the dual norms, the limits test, the
saturation pattern and the cos interval that pick (mu, L) from the table, and
the Grönwall update. ``exp(mu h)`` and ``(e^{mu h} - 1)/mu`` take only the
table's values, so they are tabulated too (same bits as computing them per
lane: the functions are element-wise).

**The point radius.** Every lane also carries ``rp``, a Grönwall radius for
the box's *centre* alone (it starts at 0). It uses the lane's own mu and L,
which bound the Jacobians of the narrower point tube as well (they are maxima
over a superset of its saturation patterns and cos interval) and the same
defect (which depends on y only), so ``rp`` bounds the distance from the true
trajectory of the centre to y. After the box's tube fails, a lane may go on
as a *point* lane (r := rp): it ends when the centre provably crosses a limit
(code :data:`CROSSED`; ``|y_i| - dual_i r >= limit`` at a step's end), or
provably enters the terminal region, or gives up (radius, horizon, or
``point_steps`` steps).
"""

from __future__ import annotations

import math

import numpy as np

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "CROSSED",
    "TubeLanes",
]

#: Outcome of a point lane whose centre provably crossed the fall angle or the hip stop.
CROSSED = 4

# Float rows of the lane buffer: two sets of the per-step rows (a step reads
# one and writes the other), then the rows a step updates in place.
_Y, _F, _RY, _RF = 0, 4, 8, 12  # 4 rows each
_US = 16  # u* = -K y at the last step, 2 rows
_SET = 18  # rows per set
_CEN = 2 * _SET  # box centre (theta_a, theta_a_dot), 2 rows
_R, _RP = _CEN + 2, _CEN + 3  # tube radius, point radius
_N_FLOAT = _CEN + 4

# Integer rows.
_K, _ROOT, _DEPTH, _KEY, _POINT, _PSTEPS = range(6)
_N_INT = 6


class TubeLanes:
    """Up to ``capacity`` tube lanes integrated together (see the module doc).

    Args:
        K: 2×4 LQR gain; ``u_lo``, ``u_hi``: (2,) torque limits [N·m].
        c: the plant's constants (``dynamics.LippfmConstants``).
        R: 4×4 upper-triangular factor of the terminal norm (P = Rᵀ R).
        h: RK4 step [s]; ``steps``: horizon in steps; ``max_radius``.
        dual: (4,) dual norms of the rows (-K_a, -K_w, e_theta_a, e_theta_w).
        fall_angle, hip_limit: the limits [rad].
        cos_points: the cos(theta_a) grid of the tables; ``mu_table``,
            ``lip_table``: (16·len(cos_points),) per saturation pattern.
        mu_all, lip_all: global constants (the a-priori radius).
        inflation, margin: the defect inflation and the terminal test's margin.
    """

    def __init__(
        self,
        capacity,
        *,
        K,
        u_lo,
        u_hi,
        c,
        R,
        h,
        steps,
        max_radius,
        dual,
        fall_angle,
        hip_limit,
        cos_points,
        mu_table,
        lip_table,
        mu_all,
        lip_all,
        inflation,
        margin,
        hermite=True,
    ):
        self.cap = int(capacity)
        self.K = np.asarray(K, float)
        self.u_lo = [float(v) for v in u_lo]
        self.u_hi = [float(v) for v in u_hi]
        self.R = np.asarray(R, float)
        if self.R.shape != (4, 4) or np.any(np.tril(self.R, -1)):
            raise ParameterError("R", self.R.shape, "a 4×4 upper-triangular factor (P = RᵀR)")
        self.h = float(h)
        self.steps = int(steps)
        self.max_radius = float(max_radius)
        self.dual = [float(v) for v in dual]
        self.fall_angle, self.hip_limit = float(fall_angle), float(hip_limit)
        # The constants of dynamics.accelerations_from_trig, formed as it forms them.
        self.gamma = c.gamma
        self.mg = c.mu * (c.g + 0.0)
        self.w_num = self.gamma + c.Iw
        self.w_den = self.gamma * c.Iw
        n_cos = len(cos_points)
        self.n_cos = n_cos
        self.dc = cos_points[1] - cos_points[0]
        self.mu_table = np.ascontiguousarray(mu_table, float)
        self.lip_table = np.ascontiguousarray(lip_table, float)
        mh = self.mu_table * self.h
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            self.exp_table = np.exp(mh)
            self.phi_table = np.where(
                np.abs(self.mu_table) > 1e-12,
                np.expm1(mh) / np.where(self.mu_table == 0.0, 1.0, self.mu_table),
                self.h,
            )
        self.lip_all = float(lip_all)
        self.grow_all = math.exp(float(mu_all) * self.h)
        self.inflation, self.margin = float(inflation), float(margin)
        self.hermite = bool(hermite)
        # mg |R e|, e = (0, 0, 1/gamma, -1/gamma) the gravity column of the accelerations.
        e = np.array([0.0, 0.0, 1.0 / self.gamma, -1.0 / self.gamma])
        self.mg_re = abs(self.mg) * float(np.linalg.norm(self.R @ e))
        self._hs = np.empty((40, self.cap))
        self._hb = np.empty((4, self.cap), dtype=bool)
        self.F = np.zeros((_N_FLOAT, self.cap))
        self.I = np.zeros((_N_INT, self.cap), dtype=np.int64)
        self._set = 0  # the set of per-step rows holding the current step
        # Views of the rows the caller reads (per column).
        self.cen = self.F[_CEN : _CEN + 2]
        self.r, self.rp = self.F[_R], self.F[_RP]
        self.k, self.root, self.depth = self.I[_K], self.I[_ROOT], self.I[_DEPTH]
        self.key, self.point = self.I[_KEY], self.I[_POINT]
        self.live = np.zeros(self.cap, dtype=bool)
        self.n = 0  # columns in use (live or finished, not yet reused)
        self._scratch = np.empty((41, self.cap))
        self._bools = np.empty((5, self.cap), dtype=bool)
        self._ints = np.empty((3, self.cap), dtype=np.int64)
        self._any_point = False

    # ----- lane bookkeeping ---------------------------------------------
    @property
    def y(self) -> np.ndarray:
        """The tube centres (4, capacity) at the current step."""
        b = _SET * self._set
        return self.F[b + _Y : b + _Y + 4]

    @property
    def n_live(self) -> int:
        return int(np.count_nonzero(self.live[: self.n]))

    @property
    def free(self) -> int:
        """Columns a new lane can take (finished ones and the unused tail)."""
        return self.cap - self.n_live

    def compact(self):
        """Move the live lanes to the first columns (in order)."""
        j = np.flatnonzero(self.live[: self.n])
        m = len(j)
        self.F[:, :m] = self.F[:, j]
        self.I[:, :m] = self.I[:, j]
        self.live[:m] = True
        self.live[m : self.n] = False
        self.n = m

    def add(self, cen, depth, key, root, half0):
        """Lanes for boxes centred at cen (2, m) of refinement ``depth`` (m,)
        (half-widths ``half0``·2^-depth), in finished columns first, then
        after the used ones. Returns their columns."""
        m = cen.shape[1]
        dead = np.flatnonzero(~self.live[: self.n])[:m]
        cols = np.concatenate([dead, np.arange(self.n, self.n + m - len(dead))])
        if m == 0:
            return cols
        self.n = max(self.n, int(cols[-1]) + 1)
        y = np.zeros((4, m))
        y[0], y[2] = cen
        u_star = np.empty((2, m))
        self._law(y, u_star[0], u_star[1], np.empty(m))
        f = np.empty((4, m))
        f[0], f[1] = y[2], y[3]
        self._accel(y[0], u_star[0], u_star[1], f[2], f[3], np.empty((3, m)))
        F = np.zeros((_N_FLOAT, m))
        b = _SET * self._set
        F[b + _Y : b + _Y + 4] = y
        F[b + _F : b + _F + 4] = f
        self._times_r(y, F[b + _RY : b + _RY + 4])
        self._times_r(f, F[b + _RF : b + _RF + 4])
        F[b + _US : b + _US + 2] = u_star
        F[_CEN : _CEN + 2] = cen
        hw = half0[:, None] * np.ldexp(1.0, -depth)
        corner = np.zeros((4, m))
        corner[0], corner[2] = hw
        rc, t = np.empty((4, m)), np.empty(m)
        r0 = _length(self._times_r(corner, rc), np.empty(m), t)
        corner[2] = -hw[1]
        F[_R] = np.maximum(r0, _length(self._times_r(corner, rc), np.empty(m), t))
        F[_RP] = 0.0
        self.F[:, cols] = F
        self.I[:, cols] = np.stack(
            [np.zeros(m, np.int64), root, depth, key, np.zeros(m, np.int64),
             np.zeros(m, np.int64)]
        )
        self.live[cols] = True
        return cols

    def to_point(self, cols, point_steps):
        """The lanes ``cols`` go on as point lanes (r := rp) for at most
        ``point_steps`` more steps."""
        self.F[_R, cols] = self.F[_RP, cols]
        self.I[_POINT, cols] = 1
        self.I[_PSTEPS, cols] = self.I[_K, cols] + int(point_steps)
        self.live[cols] = True
        self._any_point = True

    # ----- the closed loop (closed_loop_rhs, hip stop off, no push) -----
    def _times_r(self, v, out, t=None):
        """out = R v for an upper-triangular R, the products added in order
        (the zero products of the lower triangle left out: adding them changes
        no bit); t: a scratch row."""
        R = self.R
        t = np.empty(v.shape[1]) if t is None else t
        for i in range(4):
            s = out[i]
            np.multiply(v[i], R[i, i], out=s)
            for j in range(i + 1, 4):
                np.multiply(v[j], R[i, j], out=t)
                s += t
        return out

    def _law(self, x, us0, us1, t):
        """u* = 0 - K x (ControlLaw's feedback, no feed-forward), rows us0, us1."""
        K = self.K
        for i, us in ((0, us0), (1, us1)):
            np.multiply(x[0], K[i, 0], out=us)
            for j in (1, 2, 3):
                np.multiply(x[j], K[i, j], out=t)
                np.add(us, t, out=us)
            np.subtract(0.0, us, out=us)

    def _accel(self, x0, us0, us1, a2, a3, t):
        """(theta_a_ddot, theta_w_ddot) into a2, a3 under u = clip(u*) at
        theta_a = x0 (t: three scratch rows)."""
        u0, u1, q = t[0], t[1], t[2]
        np.maximum(us0, self.u_lo[0], out=u0)
        np.minimum(u0, self.u_hi[0], out=u0)
        np.maximum(us1, self.u_lo[1], out=u1)
        np.minimum(u1, self.u_hi[1], out=u1)
        np.sin(x0, out=q)
        np.multiply(q, self.mg, out=q)
        np.add(u0, q, out=q)  # qa = tau_a + mu g sin(theta_a); qw = tau_w
        np.subtract(q, u1, out=a2)
        np.divide(a2, self.gamma, out=a2)
        np.divide(q, -self.gamma, out=q)  # -qa / gamma
        np.multiply(u1, self.w_num, out=a3)
        np.divide(a3, self.w_den, out=a3)
        np.add(q, a3, out=a3)

    def _stage(self, y, k, c, out, acc, t):
        """out = y + c·k (4 rows) and the accelerations there into acc (2 rows)."""
        for i in range(4):
            np.multiply(k[i], c, out=out[i])
            np.add(y[i], out[i], out=out[i])
        self._law(out, t[0], t[1], t[2])
        self._accel(out[0], t[0], t[1], acc[0], acc[1], t[2:5])

    # ----- the Hermite defect ------------------------------------------
    def _hermite_defect(self, y, y1, f0, f1, us0, us1, w, n):
        """A bound of sup |f(y_H(s)) - y_H'(s)| (terminal norm) over the step for
        the cubic Hermite curve y_H through (y, f0), (y1, f1), per lane; +inf
        where a torque's saturation state may change along the curve (the
        span of -K y over the chord widened by ``w`` meets a limit). See
        :mod:`drake_lippfm.analysis.reach` ("The Hermite defect")."""
        h = self.h
        H = self._hs[:, :n]
        B = self._hb[:, :n]
        v = np.subtract(y1, y, out=H[0:4])
        v /= h
        d0 = np.subtract(f0, v, out=H[4:8])  # D0 = f0 - v
        d1 = np.subtract(f1, v, out=H[8:12])  # D1 = f1 - v
        # Second derivatives of the curve at both ends and its (constant) third.
        ydd0, ydd1, y3 = H[12:16], H[16:20], H[20:24]
        t = H[24]
        for i in range(4):
            np.multiply(d0[i], 4.0, out=ydd0[i])
            np.multiply(d1[i], 2.0, out=t)
            ydd0[i] += t
            np.divide(ydd0[i], -h, out=ydd0[i])  # -(4 D0 + 2 D1)/h
            np.multiply(d0[i], 2.0, out=ydd1[i])
            np.multiply(d1[i], 4.0, out=t)
            ydd1[i] += t
            ydd1[i] /= h  # (2 D0 + 4 D1)/h
            np.add(d0[i], d1[i], out=y3[i])
            y3[i] *= 6.0 / (h * h)  # 6 (D0 + D1)/h^2
        # The saturation state of each torque along the curve: fixed, and its slope.
        fixed = B[0]
        fixed[:] = True
        slope = H[25:27]
        lo, hi = H[27], H[28]
        for i in range(2):
            np.multiply(w, self.dual[i], out=t)
            np.minimum(us0[i], us1[i], out=lo)
            lo -= t
            np.maximum(us0[i], us1[i], out=hi)
            hi += t
            lin = np.greater(lo, self.u_lo[i], out=B[1])
            lin &= np.less(hi, self.u_hi[i], out=B[2])
            np.copyto(slope[i], lin)
            one = np.less(hi, self.u_lo[i], out=B[2])
            one |= np.greater(lo, self.u_hi[i], out=B[3])
            one |= lin
            fixed &= one
        # delta'' at both ends: A_m y'' - y3 + mg G e, G = cos(th) th'' - sin(th) th'^2.
        q, rq, best, g = H[29:33], H[33:37], H[37], H[38]
        best[:] = 0.0
        K = self.K
        for ydd, th, fth in ((ydd0, y[0], f0[0]), (ydd1, y1[0], f1[0])):
            np.cos(th, out=g)
            g *= ydd[0]
            np.sin(th, out=t)
            t *= fth
            t *= fth
            g -= t
            g *= self.mg / self.gamma  # mg G / gamma
            for i in range(2):  # q[2 + i] = s_i (-K_i y'')
                u = q[2 + i]
                np.multiply(ydd[0], -K[i, 0], out=u)
                for j in (1, 2, 3):
                    np.multiply(ydd[j], -K[i, j], out=t)
                    u += t
                u *= slope[i]
            # a2 = (t0 - t1)/gamma + mg G/gamma; a3 = -t0/gamma + t1 w_num/w_den - mg G/gamma
            a3 = np.multiply(q[3], self.w_num / self.w_den, out=rq[0])
            np.divide(q[2], self.gamma, out=t)
            a3 -= t
            a3 -= g
            q[2] -= q[3]
            q[2] /= self.gamma
            q[2] += g
            np.copyto(q[3], a3)
            np.subtract(ydd[2], y3[0], out=q[0])
            np.subtract(ydd[3], y3[1], out=q[1])
            q[2] -= y3[2]
            q[3] -= y3[3]
            self._times_r(q, rq, t)
            np.maximum(best, _length(rq, g, t), out=best)
        # + mg |R e| h M / 2 with M >= |G'| = |cos (th3 - th'^3) - 3 sin th' th''|.
        thp = np.maximum(np.abs(f0[0], out=t), np.abs(f1[0], out=g), out=g)
        np.abs(y3[0], out=t)
        t *= h * h / 8.0
        thp += t  # a bound of |th'| on the step
        thpp = np.maximum(np.abs(ydd0[0], out=lo), np.abs(ydd1[0], out=hi), out=lo)
        m = np.multiply(thp, thpp, out=hi)
        m *= 3.0
        np.multiply(thp, thp, out=t)
        t *= thp
        m += t
        m += np.abs(y3[0], out=t)
        m *= 0.5 * h * self.mg_re
        best += m
        best *= (1.0 + 1e-9) * h * h / 8.0
        best[~fixed] = np.inf
        return best

    # ----- one step ------------------------------------------------------
    def step(self):
        """One RK4 step and radius update of every used column, in place.
        Returns the outcome code per column (index into the reasons:
        0 certified, 1 limits, 2 radius, 3 horizon; :data:`CROSSED` for a
        point lane whose centre crossed a limit; -1 still running), or None
        when no column finished."""
        n, h, F = self.n, self.h, self.F
        S = self._scratch[:, :n]
        a, b = _SET * self._set, _SET * (1 - self._set)  # read set, written set
        y = F[a + _Y : a + _Y + 4, :n]
        k1 = F[a + _F : a + _F + 4, :n]
        xa, xb, xc = S[0:4], S[4:8], S[8:12]
        acc, t = S[12:18], S[18:24]
        hh = 0.5 * h
        self._stage(y, k1, hh, xa, acc[0:2], t)
        k2 = (xa[2], xa[3], acc[0], acc[1])
        self._stage(y, k2, hh, xb, acc[2:4], t)
        k3 = (xb[2], xb[3], acc[2], acc[3])
        self._stage(y, k3, h, xc, acc[4:6], t)
        k4 = (xc[2], xc[3], acc[4], acc[5])
        y1 = F[b + _Y : b + _Y + 4, :n]
        h6 = h / 6.0
        s, s2 = t[0], t[1]
        for i in range(4):
            np.multiply(k2[i], 2.0, out=s)
            np.add(k1[i], s, out=s)
            np.multiply(k3[i], 2.0, out=s2)
            np.add(s, s2, out=s)
            np.add(s, k4[i], out=s)
            np.multiply(s, h6, out=s)
            np.add(y[i], s, out=y1[i])
        # f(y1) from the law's u* at y1 (also the spans' torque rows).
        us1 = F[b + _US : b + _US + 2, :n]
        self._law(y1, us1[0], us1[1], t[0])
        f1 = F[b + _F : b + _F + 4, :n]
        f1[0:2] = y1[2:4]
        self._accel(y1[0], us1[0], us1[1], f1[2], f1[3], t[0:3])
        Ry1 = self._times_r(y1, F[b + _RY : b + _RY + 4, :n], t[0])
        Rf1 = self._times_r(f1, F[b + _RF : b + _RF + 4, :n], t[0])
        Ry, Rf = F[a + _RY : a + _RY + 4, :n], F[a + _RF : a + _RF + 4, :n]
        dY = np.subtract(Ry1, Ry, out=S[0:4])
        Rv = np.divide(dY, h, out=S[4:8])  # R v, v the chord's velocity
        t0 = t[0]
        ab = _length(np.subtract(Rf, Rv, out=S[8:12]), S[24], t0)
        ab1 = _length(np.subtract(Rf1, Rv, out=S[8:12]), S[25], t0)
        if self.hermite:
            # The cubic Hermite curve through (y, f(y)), (y1, f(y1)) is within
            # w = h/4 max(|f(y) - v|, |f(y1) - v|) of the chord.
            w_h = np.maximum(ab, ab1, out=self._hs[39, :n])
            w_h *= 0.25 * h
        ab += ab1
        dy = _length(dY, S[26], t0)
        r, rp = F[_R, :n], F[_RP, :n]
        # r_hat = (r + h (0.5 (ab + L_all dy) + inflation)) e^{mu_all h}
        r_hat = np.multiply(dy, self.lip_all, out=S[27])
        r_hat += ab
        r_hat *= 0.5
        r_hat += self.inflation
        r_hat *= h
        np.add(r, r_hat, out=r_hat)
        r_hat *= self.grow_all
        if self.hermite:
            r_hat += w_h  # the spans cover the tube about the Hermite curve too
        # Spans of (-K y, theta_a, theta_w) over the step, widened by the tube.
        us0 = F[a + _US : a + _US + 2, :n]
        lo, hi, w = S[28:32], S[32:36], t0
        for i, (p, q) in enumerate(((us0[0], us1[0]), (us0[1], us1[1]), (y[0], y1[0]),
                                    (y[1], y1[1]))):
            np.multiply(r_hat, self.dual[i], out=w)
            np.minimum(p, q, out=lo[i])
            lo[i] -= w
            np.maximum(p, q, out=hi[i])
            hi[i] += w
        B = self._bools[:, :n]
        t_lo, t_hi = lo[2], hi[2]
        ext = S[36:38]  # largest and least |theta_a| on the tube
        np.negative(t_lo, out=ext[0])
        np.maximum(ext[0], t_hi, out=ext[0])
        limits = np.greater_equal(ext[0], self.fall_angle, out=B[0])
        np.negative(lo[3], out=w)
        np.maximum(w, hi[3], out=w)
        limits |= np.greater_equal(w, self.hip_limit, out=B[1])
        # Saturation states each torque may take on the tube: the pattern
        # lin_a + 2 sat_a + 4 lin_w + 8 sat_w, then its table row.
        pattern = self._ints[0, :n]
        pattern[:] = 0
        for i, weight in ((0, 1), (1, 4)):
            lin = np.greater(hi[i], self.u_lo[i], out=B[1])
            lin &= np.less(lo[i], self.u_hi[i], out=B[2])
            sat = np.less(lo[i], self.u_lo[i], out=B[2])
            sat |= np.greater(hi[i], self.u_hi[i], out=B[3])
            pattern += np.multiply(lin, weight, out=self._ints[1, :n])
            pattern += np.multiply(sat, 2 * weight, out=self._ints[1, :n])
        pattern *= self.n_cos
        ext[1] = 0.0
        np.negative(t_hi, out=ext[1], where=np.less(t_hi, 0.0, out=B[1]))
        np.copyto(ext[1], t_lo, where=np.greater(t_lo, 0.0, out=B[1]))
        np.minimum(ext, math.pi, out=ext)
        # (mu, L) over the cos interval and the admitted slope pairs: table rows.
        np.cos(ext, out=ext)
        ext += 1.0
        ext /= self.dc
        np.floor(ext[0], out=ext[0])
        np.ceil(ext[1], out=ext[1])
        idx = self._ints[1:3, :n]  # i_lo, i_hi
        np.copyto(idx, ext, casting="unsafe")
        np.maximum(idx, 0, out=idx)
        np.minimum(idx, self.n_cos - 1, out=idx)
        idx += pattern
        lip, t1 = S[38], S[39]
        self.lip_table.take(idx[0], out=lip)
        np.maximum(lip, self.lip_table.take(idx[1], out=t1), out=lip)
        self.mu_table.take(idx[0], out=t0)
        self.mu_table.take(idx[1], out=t1)
        pick = idx[0]  # the end with the larger mu
        np.copyto(pick, idx[1], where=np.greater(t1, t0, out=B[1]))
        # d = 0.5 (ab + L dy) + inflation; r <- r e^{mu h} + d (e^{mu h} - 1)/mu
        d = np.multiply(lip, dy, out=lip)
        d += ab
        d *= 0.5
        if self.hermite:
            np.minimum(d, self._hermite_defect(y, y1, k1, f1, us0, us1, w_h, n), out=d)
        d += self.inflation
        grow, phi = self.exp_table.take(pick, out=t0), self.phi_table.take(pick, out=t1)
        d *= phi
        r *= grow
        r += d
        rp *= grow
        rp += d
        r1 = r
        self._set = 1 - self._set
        kk = self.I[_K, :n]
        kk += 1
        if self._any_point:
            point = self.I[_POINT, :n] == 1
            if not point.any():
                self._any_point = False
        if self._any_point:
            crossed = (np.abs(y1[0]) - self.dual[2] * r1 >= self.fall_angle) | (
                np.abs(y1[1]) - self.dual[3] * r1 >= self.hip_limit
            )
            stop = np.where(point, crossed, limits)
            late = (kk >= self.steps) | (point & (kk >= self.I[_PSTEPS, :n]))
        else:
            stop = limits
            late = np.greater_equal(kk, self.steps, out=B[4])
        size = _length(Ry1, S[40], t0)
        size += r1
        go_on = np.logical_not(stop, out=B[2])
        inside = np.less_equal(size, 1.0 - self.margin, out=B[1])
        inside &= go_on
        wide = np.greater(r1, self.max_radius, out=B[3])
        wide &= go_on
        wide &= ~inside
        if not (inside.any() or (~go_on).any() or wide.any() or late.any()):
            return None
        code = np.where(inside, 0, np.where(stop, 1, np.where(wide, 2, np.where(late, 3, -1))))
        if self._any_point:
            code[point & stop] = CROSSED
        return code


def _length(z, out, t):
    """out = the Euclidean length of each column of z (4, N), the squares
    added in order (t: a scratch row)."""
    np.multiply(z[0], z[0], out=out)
    for i in (1, 2, 3):
        np.multiply(z[i], z[i], out=t)
        out += t
    return np.sqrt(out, out=out)
