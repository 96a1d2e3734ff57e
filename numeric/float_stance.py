"""float64 Taylor stance integrator with the liftoff event (kernels compiled by numba).

Plain Python functions on numpy arrays, in the subset numba compiles.  :func:`symfactor.numeric.
jit.stance_kernels` decorates every function with ``numba.njit(cache=True)`` and imports the
result from a content-hashed file (numba cannot cache code made by ``exec``); importing this
module itself needs no numba and runs nothing.

:func:`series` evaluates a tape encoded by :mod:`.codegen_float` (the operation table shared with
the MPFR code generator, the recurrences of :mod:`symfactor.numeric.tape`) on doubles: a loop
over the operations per order, so that one compiled evaluator serves every model.

The integrator is that of :mod:`symfactor.numeric.stance` on IEEE doubles: Taylor order ``p``
(20 by default: Jorba-Zou for ``eps = 2^-52``), step
:math:`h = e^{-2} e^{-0.7/(p-1)} \\min(\\rho_{p-1}, \\rho_p)` from the state's last two
coefficient norms; the liftoff event ``g = y^2 + z^2 - 1`` crossed upwards is the auxiliary
output of the tape, its step polynomial screened by a cheap sign bound and Descartes' rule of
signs with bisection, the first root polished by safeguarded Newton.  The root at ``t = 0`` of
a touchdown state (``|g| <= 1e-12``) is divided out of the first step's polynomial (``P/tau``,
whose value at 0 is ``g'(0)``, which must be negative: compression; for a grazing touchdown
``tau`` is divided out again).  With ``jac`` the variational equations
:math:`\\Phi' = D_x f\\,\\Phi` are integrated in Taylor form from the coefficients of the
entries of ``D_x f`` (auxiliary outputs of a second tape; :func:`_phi_series`: the equation is
linear in :math:`\\Phi`) with the state's steps, and the stance-map Jacobian carries the
event-time correction :math:`D\\hat F_1 = \\Phi + \\hat f_1(x_e)\\nabla t`,
:math:`\\nabla t = -\\nabla g\\,\\Phi / (\\nabla g\\cdot\\hat f_1)`.

The model is passed as the tuple ``M`` built by :func:`symfactor.numeric.fast.float_stance_model`:
``(S_ops, S_K, S_out, S_event, S_nodes, J_ops, J_K, J_out, J_event, J_nodes, F_ops, F_K, F_out,
F_nodes, G_ops, G_K, G_out, G_nodes, NZ_I, NZ_J, NZ_ROW, NZ_CONST, z_index)`` -- the state tape
(``S``), the tape with the entries of ``D_x f`` as outputs (``J``), the field (``F``) and the
event gradient (``G``), and the sparsity of ``D_x f``.

Status codes (``STATUS_*``) are turned into the library's exceptions by :mod:`symfactor.numeric.fast`.
"""

import math

import numpy as np

STATUS_OK = 0
STATUS_OUTSIDE = 1  # zeta > 1 at the start (info: g0)
STATUS_NOT_COMPRESSING = 2  # on zeta = 1 but not compressing (info: first non-zero derivative)
STATUS_NO_LIFTOFF = 3  # t_max reached (info: t)
STATUS_STEPS = 4  # step budget exhausted / step collapse (info: t)
STATUS_NOT_FINITE = 5  # field not finite (zeta = 0?) (info: t)
STATUS_COLLAPSED = 6  # z reached 0 (info: t)
STATUS_INSIDE_GE_1 = 7  # zeta >= 1 inside stance (info: t)
STATUS_NEWTON = 8  # the event root did not converge (info: bracket width)
STATUS_TANGENTIAL = 9  # grad g . f <= 0 at the event (info: the product)

TOL_SECTION = 1e-12
MAX_STEPS = 20000


# operation codes: positions in symfactor.numeric.tape.OP_KINDS
K_CONST, K_ADD, K_SUB, K_NEG, K_CADD, K_CMUL, K_MUL, K_RECIP, K_DIV, K_SQRT, K_POW, K_DLIST, K_EXP, \
    K_SINCOS, K_LOG, K_ATAN, K_ASIN = range(17)


def _order0(x, n_in, c, ops, K):
    """Coefficient 0 of every node at the point ``x``."""
    for i in range(n_in):
        c[i, 0] = x[i]
    for o in range(ops.shape[0]):
        kd = ops[o, 0]
        i = ops[o, 1]
        a = ops[o, 2]
        b = ops[o, 3]
        if kd == K_MUL:
            c[i, 0] = c[a, 0] * c[b, 0]
        elif kd == K_ADD:
            c[i, 0] = c[a, 0] + c[b, 0]
        elif kd == K_SUB:
            c[i, 0] = c[a, 0] - c[b, 0]
        elif kd == K_NEG:
            c[i, 0] = -c[a, 0]
        elif kd == K_CMUL:
            c[i, 0] = c[a, 0] * K[ops[o, 4]]
        elif kd == K_CADD:
            c[i, 0] = c[a, 0] + K[ops[o, 4]]
        elif kd == K_CONST:
            c[i, 0] = K[ops[o, 4]]
        elif kd == K_RECIP:
            c[i, 0] = 1.0 / c[a, 0]
        elif kd == K_DIV:
            c[i, 0] = c[a, 0] / c[b, 0]
        elif kd == K_SQRT:
            c[i, 0] = math.sqrt(c[a, 0])
        elif kd == K_POW:
            c[i, 0] = c[a, 0] ** K[ops[o, 4]]
        elif kd == K_DLIST:
            c[i, 0] = 0.0
        elif kd == K_EXP:
            c[i, 0] = math.exp(c[a, 0])
        elif kd == K_SINCOS:
            c[i, 0] = math.sin(c[a, 0])
            c[i + 1, 0] = math.cos(c[a, 0])
        elif kd == K_LOG:
            c[i, 0] = math.log(c[a, 0])
        elif kd == K_ATAN:
            c[i, 0] = math.atan(c[a, 0])
        elif kd == K_ASIN:
            if ops[o, 5] == -1:
                c[i, 0] = 0.5 * math.pi - math.asin(c[a, 0])
            else:
                c[i, 0] = math.asin(c[a, 0])


def series(x, order, c, ops, K, outs):
    """Taylor coefficients ``0..order`` of every node of an ``"ode"`` tape from the state ``x``.

    ``c`` has shape ``(n_nodes, order + 1)``; rows ``0..n-1`` receive the solution's
    coefficients (``x_{k+1} = f_k / (k+1)``), the other rows those of the tape's nodes.
    """
    n = outs.shape[0]
    _order0(x, n, c, ops, K)
    if order < 1:
        return
    for j in range(n):
        c[j, 1] = c[outs[j], 0]
    nops = ops.shape[0]
    for k in range(1, order + 1):
        fk = float(k)
        for o in range(nops):
            kd = ops[o, 0]
            i = ops[o, 1]
            a = ops[o, 2]
            b = ops[o, 3]
            if kd == K_MUL:
                s = 0.0
                for j in range(k + 1):
                    s += c[a, j] * c[b, k - j]
                c[i, k] = s
            elif kd == K_ADD:
                c[i, k] = c[a, k] + c[b, k]
            elif kd == K_SUB:
                c[i, k] = c[a, k] - c[b, k]
            elif kd == K_NEG:
                c[i, k] = -c[a, k]
            elif kd == K_CMUL:
                c[i, k] = c[a, k] * K[ops[o, 4]]
            elif kd == K_CADD:
                c[i, k] = c[a, k]
            elif kd == K_DIV:
                s = 0.0
                for j in range(1, k + 1):
                    s += c[b, j] * c[i, k - j]
                c[i, k] = (c[a, k] - s) / c[b, 0]
            elif kd == K_SQRT:
                s = 0.0
                for j in range(1, k):
                    s += c[i, j] * c[i, k - j]
                c[i, k] = (c[a, k] - s) / (2.0 * c[i, 0])
            elif kd == K_RECIP:
                s = 0.0
                for j in range(1, k + 1):
                    s += c[a, j] * c[i, k - j]
                c[i, k] = -s / c[a, 0]
            elif kd == K_CONST:
                c[i, k] = 0.0
            elif kd == K_POW:
                r = K[ops[o, 4]]
                s = 0.0
                for j in range(1, k + 1):
                    s += (r * j - k + j) * c[a, j] * c[i, k - j]
                c[i, k] = s / (fk * c[a, 0])
            elif kd == K_DLIST:
                c[i, k] = fk * c[a, k]
            elif kd == K_EXP:
                s = 0.0
                for j in range(1, k + 1):
                    s += c[b, j] * c[i, k - j]
                c[i, k] = s / fk
            elif kd == K_SINCOS:
                s = 0.0
                s2 = 0.0
                for j in range(1, k + 1):
                    s += c[b, j] * c[i + 1, k - j]
                    s2 += c[b, j] * c[i, k - j]
                c[i, k] = s / fk
                c[i + 1, k] = -s2 / fk
            elif kd == K_LOG:
                s = 0.0
                for j in range(1, k):
                    s += j * c[i, j] * c[a, k - j]
                c[i, k] = (c[a, k] - s / fk) / c[a, 0]
            else:  # K_ATAN, K_ASIN: (+-k a_k - sum_{j<k} j v_j d_{k-j}) / (k d_0)
                s = 0.0
                for j in range(1, k):
                    s += j * c[i, j] * c[b, k - j]
                sg = 1.0 if ops[o, 5] != -1 else -1.0
                c[i, k] = (sg * fk * c[a, k] - s) / (fk * c[b, 0])
        if k < order:
            for j in range(n):
                c[j, k + 1] = c[outs[j], k] / (fk + 1.0)


def evaluate(x, n_in, c, ops, K, outs, out):
    """Values of a ``"map"`` tape's outputs at the point ``x`` (``c``: scratch, ``(n_nodes, 1)``)."""
    _order0(x, n_in, c, ops, K)
    for j in range(outs.shape[0]):
        out[j] = c[outs[j], 0]


def _horner(p, m, tau):
    """``sum_{k<=m} p[k] tau^k``."""
    acc = p[m]
    for k in range(m - 1, -1, -1):
        acc = acc * tau + p[k]
    return acc


def _descartes(p, m, a, w, q):
    """Sign variations of ``(1+u)^m Q(1/(1+u))``, ``Q(s) = P(a + w s)``: a bound on the roots of ``P`` in ``(a, a+w)``."""
    for k in range(m + 1):
        q[k] = p[k]
    if a != 0.0:
        for i in range(m):
            for j in range(m - 1, i - 1, -1):
                q[j] = q[j] + a * q[j + 1]
    s = w
    for k in range(1, m + 1):
        q[k] = q[k] * s
        s = s * w
    # reverse
    for k in range((m + 1) // 2):
        tmp = q[k]
        q[k] = q[m - k]
        q[m - k] = tmp
    for i in range(m):
        for j in range(m - 1, i - 1, -1):
            q[j] = q[j] + q[j + 1]
    count = 0
    last = 0
    for k in range(m + 1):
        v = q[k]
        if v > 0.0:
            sg = 1
        elif v < 0.0:
            sg = -1
        else:
            continue
        if last != 0 and sg != last:
            count += 1
        last = sg
    return count


def _first_upward_bracket(p, m, h, depth_max, q, out):
    """First ``[a, b]`` in ``(0, h]`` with ``P(a) < 0 <= P(b)`` holding a root (``P(0) < 0``); False if none."""
    sa = np.empty(2 * depth_max + 4)
    sb = np.empty(2 * depth_max + 4)
    sd = np.empty(2 * depth_max + 4, dtype=np.int64)
    top = 0
    sa[0] = 0.0
    sb[0] = h
    sd[0] = 0
    top = 1
    while top > 0:
        top -= 1
        a = sa[top]
        b = sb[top]
        depth = sd[top]
        cnt = _descartes(p, m, a, b - a, q)
        if cnt == 0:
            continue
        pa = _horner(p, m, a)
        pb = _horner(p, m, b)
        if cnt == 1 and pa < 0.0 <= pb:
            out[0] = a
            out[1] = b
            return True
        if depth >= depth_max:
            if pa < 0.0 <= pb:
                out[0] = a
                out[1] = b
                return True
            continue
        mid = 0.5 * (a + b)
        sa[top] = mid
        sb[top] = b
        sd[top] = depth + 1
        sa[top + 1] = a
        sb[top + 1] = mid
        sd[top + 1] = depth + 1
        top += 2
    return False


def _newton_root(p, m, a, b, tol):
    """Root of ``P`` in ``[a, b]`` (``P(a) < 0 <= P(b)``), Newton safeguarded by bisection; NaN if not converged."""
    x = 0.5 * (a + b)
    for _it in range(200):
        pv = p[m]
        d = 0.0
        for k in range(m - 1, -1, -1):
            d = d * x + pv
            pv = pv * x + p[k]
        if pv == 0.0:
            return x
        if pv < 0.0:
            a = x
        else:
            b = x
        xn = x - pv / d if d > 0.0 else math.nan
        if not (a <= xn <= b):
            xn = 0.5 * (a + b)
        if abs(xn - x) <= tol or b - a <= tol:
            return xn
        x = xn
    return math.nan


def _negative_on(p, m, h):
    """``P < 0`` on ``[0, h]`` by the bound ``p_0 + sum max(p_k, 0) h^k < 0``."""
    if not p[0] < 0.0:
        return False
    acc = p[0]
    s = h
    for k in range(1, m + 1):
        if p[k] > 0.0:
            acc += p[k] * s
        s *= h
    return acc < 0.0


def _positive_on(c, row, m, h, buf, q, out):
    """``c[row, :m+1]`` as a polynomial is ``> 0`` on ``[0, h]`` (bound, else Descartes with bisection)."""
    if not c[row, 0] > 0.0:
        return False
    bound = c[row, 0]
    s = h
    for k in range(1, m + 1):
        bound -= abs(c[row, k]) * s
        s *= h
    if bound > 0.0:
        return True
    for k in range(m + 1):
        buf[k] = -c[row, k]
    if _first_upward_bracket(buf, m, h, 40, q, out):
        return False
    return -_horner(buf, m, h) > 0.0


def _step_size(c, n, order, hmax):
    norm0 = 0.0
    na = 0.0
    nb = 0.0
    for i in range(n):
        norm0 = max(norm0, abs(c[i, 0]))
        na = max(na, abs(c[i, order - 1]))
        nb = max(nb, abs(c[i, order]))
    scale = max(1.0, norm0)
    rho = math.inf
    if na > 0.0:
        rho = min(rho, (scale / na) ** (1.0 / (order - 1)))
    if nb > 0.0:
        rho = min(rho, (scale / nb) ** (1.0 / order))
    if rho == math.inf:
        return hmax
    return min(rho * math.exp(-2.0 - 0.7 / (order - 1)), hmax)


def _advance(c, rows, order, tau, out):
    for i in range(rows):
        acc = c[i, order]
        for k in range(order - 1, -1, -1):
            acc = acc * tau + c[i, k]
        out[i] = acc


def _phi_series(c, P, order, n, NZ_I, NZ_J, NZ_ROW, NZ_CONST):
    """Taylor coefficients of the state-transition matrix from those of ``D_x f`` (rows of ``c``).

    ``Phi' = D_x f(x(t)) Phi`` is linear in ``Phi``:
    ``Phi_{k+1} = (1/(k+1)) sum_{l<=k} (D_x f)_l Phi_{k-l}``, with the non-zero entries of
    ``D_x f`` listed in ``NZ_I, NZ_J`` -- rows ``NZ_ROW`` of ``c`` (the ``J`` tape's nodes), or the constant
    ``NZ_CONST`` where ``NZ_ROW < 0``.  ``P[i * n + col, k]``; column 0 holds ``Phi`` now.
    """
    for k in range(order):
        for r in range(n * n):
            P[r, k + 1] = 0.0
        for e in range(NZ_I.shape[0]):
            i = NZ_I[e]
            j = NZ_J[e]
            row = NZ_ROW[e]
            if row < 0:
                cv = NZ_CONST[e]
                for col in range(n):
                    P[i * n + col, k + 1] += cv * P[j * n + col, k]
            else:
                for col in range(n):
                    s = 0.0
                    for l in range(k + 1):
                        s += c[row, l] * P[j * n + col, k - l]
                    P[i * n + col, k + 1] += s
        inv = 1.0 / (k + 1.0)
        for r in range(n * n):
            P[r, k + 1] *= inv


def _integrate(x0, jac, t_max, order, M, xe, DF, res):
    """One stance from ``x0`` (full state) to liftoff.

    Writes the liftoff state into ``xe`` and (``jac``) the stance-map Jacobian into ``DF``;
    ``res = [t, info, steps]``.  Returns a ``STATUS_*`` code.
    """
    S_ops, S_K, S_out, S_event, S_nodes = M[0], M[1], M[2], M[3], M[4]
    J_ops, J_K, J_out, J_event, J_nodes = M[5], M[6], M[7], M[8], M[9]
    z_index = M[22]
    n = S_out.shape[0]
    aux = J_event if jac else S_event
    c = np.zeros((J_nodes if jac else S_nodes, order + 1))
    state = np.zeros(n)
    for i in range(n):
        state[i] = x0[i]
    P = np.zeros((n * n if jac else 1, order + 1))
    Phi = np.zeros(n * n if jac else 1)
    if jac:
        for i in range(n):
            Phi[i * n + i] = 1.0
    p = np.empty(order + 1)
    q = np.empty(order + 1)
    buf = np.empty(order + 1)
    br = np.empty(2)
    res[0] = 0.0
    res[1] = 0.0
    res[2] = 0.0
    series(state, 0, c, S_ops, S_K, S_out)
    g0 = c[S_event, 0]
    if not g0 <= TOL_SECTION:
        res[1] = g0
        return STATUS_OUTSIDE
    on_section = abs(g0) <= TOL_SECTION
    t = 0.0
    steps = 0
    first = True
    while True:
        if steps >= MAX_STEPS:
            res[0] = t
            return STATUS_STEPS
        if jac:
            series(state, order, c, J_ops, J_K, J_out)
        else:
            series(state, order, c, S_ops, S_K, S_out)
        for i in range(n):
            for k in range(order + 1):
                if not math.isfinite(c[i, k]):
                    res[0] = t
                    return STATUS_NOT_FINITE
        if jac:
            for r in range(n * n):
                P[r, 0] = Phi[r]
            _phi_series(c, P, order, n, M[18], M[19], M[20], M[21])
        h = _step_size(c, n, order, max(t_max - t, 1e-300))
        steps += 1
        res[2] = steps
        d = 0
        if first and on_section:
            d = 1
            while abs(c[aux, d]) <= TOL_SECTION and d < 3:
                d += 1
            if not c[aux, d] < 0.0:
                res[1] = c[aux, d] * math.gamma(d + 1.0)
                return STATUS_NOT_COMPRESSING
        elif not c[aux, 0] < 0.0:
            res[0] = t
            return STATUS_INSIDE_GE_1
        first = False
        m = order - d
        for k in range(m + 1):
            p[k] = c[aux, k + d]
        found = False
        if _negative_on(p, m, h):
            found = False
        elif not _horner(p, m, h) > 0.0 and _descartes(p, m, 0.0, 0.5 * h, q) == 0:
            h = 0.5 * h  # the first half is root-free: take it rather than isolating roots past it
        else:
            found = _first_upward_bracket(p, m, h, 80, q, br)
            if not found and _horner(p, m, h) > 0.0:
                br[0] = 0.0
                br[1] = h
                found = True
        if found:
            tol = 2.0 ** -50 * max(1.0, abs(t) + abs(h))
            tau = _newton_root(p, m, br[0], br[1], tol)
            if not math.isfinite(tau):
                res[0] = t
                res[1] = br[1] - br[0]
                return STATUS_NEWTON
            if not _positive_on(c, z_index, order, tau, buf, q, br):
                res[0] = t
                return STATUS_COLLAPSED
            _advance(c, n, order, tau, state)
            t += tau
            res[0] = t
            for i in range(n):
                xe[i] = state[i]
            if jac:
                _advance(P, n * n, order, tau, Phi)
                fe = np.empty(n)
                evaluate(state, n, np.empty((M[13], 1)), M[10], M[11], M[12], fe)
                gg = np.empty(n)
                evaluate(state, n, np.empty((M[17], 1)), M[14], M[15], M[16], gg)
                den = 0.0
                for i in range(n):
                    den += gg[i] * fe[i]
                if not den > 0.0:
                    res[1] = den
                    return STATUS_TANGENTIAL
                for j in range(n):
                    gp = 0.0
                    for k in range(n):
                        gp += gg[k] * Phi[k * n + j]
                    gt = -gp / den
                    for i in range(n):
                        DF[i, j] = Phi[i * n + j] + fe[i] * gt
            return STATUS_OK
        if not _positive_on(c, z_index, order, h, buf, q, br):
            res[0] = t
            return STATUS_COLLAPSED
        _advance(c, n, order, h, state)
        if jac:
            _advance(P, n * n, order, h, Phi)
        t += h
        if t >= t_max:
            res[0] = t
            return STATUS_NO_LIFTOFF


def stance_batch(X0, jac, t_max, order, M, XE, DF, RES, STATUS):
    """:func:`_integrate` for each row of ``X0`` (outputs by row: ``XE``, ``DF``, ``RES``, ``STATUS``)."""
    for b in range(X0.shape[0]):
        STATUS[b] = _integrate(X0[b], jac, t_max, order, M, XE[b], DF[b], RES[b])
