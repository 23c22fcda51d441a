"""The χ² quantile for the innovation gates, in plain Python.

``scipy.stats`` took about 1.6 s to import on the vehicle computer, in every node and every
offline run, for the one call that turns a gate's probability into its threshold. This is
that call: the regularized incomplete gamma functions P(a, x) and Q(a, x) = 1 - P (P's series
below x = a + 1, Q's continued fraction by Lentz's method above, as in Numerical Recipes §6.2),
inverted by bisection to the last float. It agrees with ``scipy.stats.chi2.ppf`` to about 1e-14
(test_chi_square).
"""

import math

_EPS = 2.0 ** -52  # float64 machine epsilon
_TINY = 1e-300


def _incomplete_gamma(a, x):
    """Regularized incomplete gammas (P(a, x), Q(a, x) = 1 - P), for a > 0 and x >= 0.

    P is summed directly below x = a + 1 and Q above; the other is 1 minus it, so only the
    one summed is accurate relative to its own size when it is small.
    """
    if x <= 0.0:
        return 0.0, 1.0
    log_front = -x + a * math.log(x) - math.lgamma(a)
    if x < a + 1.0:  # the series for P converges fast here
        term = total = 1.0 / a
        n = a
        while abs(term) > abs(total) * _EPS:
            n += 1.0
            term *= x / n
            total += term
        p = total * math.exp(log_front)
        return p, 1.0 - p
    b = x + 1.0 - a  # modified Lentz for the continued fraction of Q
    c = 1.0 / _TINY
    d = 1.0 / b
    h = d
    i = 0
    while True:
        i += 1
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = _TINY if abs(d) < _TINY else d
        c = b + an / c
        c = _TINY if abs(c) < _TINY else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) <= _EPS or i > 10000:
            q = h * math.exp(log_front)
            return 1.0 - q, q


def quantile(probability, dof):
    """Return x with P(χ²_dof <= x) = ``probability``; inf at probability 1."""
    if not 0.0 <= probability <= 1.0:
        raise ValueError(f'probability must be in [0, 1], got {probability!r}')
    if not dof > 0:
        raise ValueError(f'dof must be > 0, got {dof!r}')
    if probability == 1.0:
        return math.inf
    if probability == 0.0:
        return 0.0
    a, tail = 0.5 * dof, 1.0 - probability

    def below(x):  # is x below the quantile? Judged on the smaller of P and Q, for accuracy
        p, q = _incomplete_gamma(a, 0.5 * x)
        return p < probability if probability < 0.5 else q > tail

    lo, hi = 0.0, max(1.0, float(dof))
    while below(hi):
        lo, hi = hi, 2.0 * hi
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            return hi
        if below(mid):
            lo = mid
        else:
            hi = mid
