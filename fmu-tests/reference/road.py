"""ISO 8608 random road for the HPIS reference model (pure Python, independent of the FMU).

The road is a spatial Ornstein-Uhlenbeck (OU) profile on a grid of spacing ``ds``:

    sigma_z^2 = pi * n0^2 * Gd / (2 * n00),   phi = exp(-2 pi n00 ds),   sd = sigma_z sqrt(1 - phi^2)
    z_0 = sigma_z * xi_0,                     z_j = phi * z_{j-1} + sd * xi_j

which is the time-domain, ISO-exact shaping filter of docs/MODEL.md §6 ``zr' = -alpha zr + beta w``
(alpha = 2 pi n00 u, beta = sqrt(2) pi n0 sqrt(Gd u)) discretised exactly with time step
``ds / u``: exp(-alpha ds/u) = phi and beta^2 (1 - phi^2) / (2 alpha) = sd^2 (see
:func:`time_domain_filter`).  Between grid points the road is linear in position, hence
piecewise linear in time at constant speed.

Normals: xoshiro256+ seeded by four successive splitmix64 outputs, uniforms (next >> 11) * 2^-53,
Marsaglia's polar method returning u*f and caching v*f; bit-for-bit the generator of the FMU and
of the optional C kernel ``hpis_ck.c`` (see test_reference.py).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

__all__ = [
    "ISO_GD", "GOLDEN", "iso_gd", "Xoshiro256Plus", "NormalStream", "standard_normals",
    "ou_params", "time_domain_filter", "ou_sequence", "Road",
]

_MASK = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
_TWO_M53 = 2.0 ** -53

#: Gd(n0) [m^3] of the ISO 8608 classes, n0 = 0.1 1/m
ISO_GD = {c: v * 1e-6 for c, v in zip("ABCDEFGH", (16, 64, 256, 1024, 4096, 16384, 65536, 262144))}


def iso_gd(road_class: str) -> float:
    """Gd(n0) [m^3] of an ISO 8608 class letter A..H."""
    try:
        return ISO_GD[road_class.upper()]
    except (KeyError, AttributeError):
        raise ValueError(f"unknown ISO road class {road_class!r} (expected one of A..H)") from None


# ------------------------------------------------------------------------------------ RNG ----
def _splitmix64(x: int) -> tuple[int, int]:
    """One splitmix64 step: returns (new state, output)."""
    x = (x + GOLDEN) & _MASK
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return x, z ^ (z >> 31)


class Xoshiro256Plus:
    """xoshiro256+ seeded with four successive splitmix64 outputs of the u64 ``seed``."""

    def __init__(self, seed: int):
        x = int(seed) & _MASK
        s = []
        for _ in range(4):
            x, out = _splitmix64(x)
            s.append(out)
        self.s = s

    def next_u64(self) -> int:
        s0, s1, s2, s3 = self.s
        res = (s0 + s3) & _MASK
        t = (s1 << 17) & _MASK
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = ((s3 << 45) | (s3 >> 19)) & _MASK
        self.s = [s0, s1, s2, s3]
        return res

    def uniform(self) -> float:
        """Uniform on [0, 1): the top 53 bits."""
        return float(self.next_u64() >> 11) * _TWO_M53


class NormalStream:
    """Standard normals by Marsaglia's polar method, exactly as ``rng_n`` in hpis_ck.c.

    The generated values are kept in ``self.values`` so that prefixes can be reused (cache)."""

    def __init__(self, seed: int):
        self.rng = Xoshiro256Plus(seed)
        self.spare = None
        self.values: list[float] = []

    def extend(self, n: int) -> None:
        """Make sure at least ``n`` normals have been generated (inlined generator for speed)."""
        need = n - len(self.values)
        if need <= 0:
            return
        out = self.values
        s0, s1, s2, s3 = self.rng.s
        M = _MASK
        sqrt, log = math.sqrt, math.log
        if self.spare is not None and need > 0:
            out.append(self.spare)
            self.spare = None
            need -= 1
        while need > 0:
            while True:
                # u
                res = (s0 + s3) & M
                t = (s1 << 17) & M
                s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3; s2 ^= t
                s3 = ((s3 << 45) | (s3 >> 19)) & M
                u = 2.0 * (float(res >> 11) * _TWO_M53) - 1.0
                # v
                res = (s0 + s3) & M
                t = (s1 << 17) & M
                s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3; s2 ^= t
                s3 = ((s3 << 45) | (s3 >> 19)) & M
                v = 2.0 * (float(res >> 11) * _TWO_M53) - 1.0
                q = u * u + v * v
                if not (q >= 1.0 or q == 0.0):
                    break
            f = sqrt(-2.0 * log(q) / q)
            out.append(u * f)
            need -= 1
            if need > 0:
                out.append(v * f)
                need -= 1
            else:
                self.spare = v * f
        self.rng.s = [s0, s1, s2, s3]


_STREAMS: dict[int, NormalStream] = {}


def standard_normals(seed: int, n: int) -> np.ndarray:
    """The first ``n`` standard normals xi_0 .. xi_{n-1} of the stream of ``seed`` (cached)."""
    seed = int(seed) & _MASK
    st = _STREAMS.get(seed)
    if st is None:
        st = _STREAMS[seed] = NormalStream(seed)
    st.extend(n)
    return np.array(st.values[:n], dtype=float)


# ------------------------------------------------------------------------------------ OU -----
def ou_params(Gd: float, n0: float, n00: float, ds: float) -> tuple[float, float, float]:
    """(sigma_z, phi, sd) of the spatial OU road on a grid of spacing ``ds``."""
    sigma_z = math.sqrt(math.pi * n0 * n0 * Gd / (2.0 * n00))
    phi = math.exp(-2.0 * math.pi * n00 * ds)
    sd = sigma_z * math.sqrt(1.0 - phi * phi)
    return sigma_z, phi, sd


def time_domain_filter(Gd: float, n0: float, n00: float, speed: float) -> tuple[float, float]:
    """(alpha, beta) of the ISO-exact shaping filter (docs/MODEL.md §6) zr' = -alpha zr + beta w at speed u."""
    alpha = 2.0 * math.pi * n00 * speed
    beta = math.sqrt(2.0) * math.pi * n0 * math.sqrt(Gd * speed)
    return alpha, beta


@lru_cache(maxsize=32)
def _ou_cached(seed: int, n: int, Gd: float, n0: float, n00: float, ds: float) -> np.ndarray:
    xi = standard_normals(seed, n)
    sigma_z, phi, sd = ou_params(Gd, n0, n00, ds)
    z = [0.0] * n
    zj = sigma_z * float(xi[0])
    z[0] = zj
    xl = xi.tolist()
    for j in range(1, n):
        zj = phi * zj + sd * xl[j]
        z[j] = zj
    a = np.array(z)
    a.setflags(write=False)
    return a


def ou_sequence(seed: int, n: int, Gd: float, n0: float = 0.1, n00: float = 0.011,
                ds: float = 0.025) -> np.ndarray:
    """z_0 .. z_{n-1} of the spatial OU road (read-only array, cached)."""
    return _ou_cached(int(seed) & _MASK, int(n), float(Gd), float(n0), float(n00), float(ds))


# ---------------------------------------------------------------------------------- Road -----
_SNAP = 1e-9


class Road:
    """Front and rear road heights zr1(t), zr2(t), piecewise linear in time.

    Track geometry: L = wheelbase, nd = floor(L/ds + 1e-9), npre = nd + 2.  The front wheel reads
    fractional sample position p_f = npre + u t / ds; ``rear_track``:

    * ``'delayed'``: p_r = p_f - L/ds in the same sequence (L/ds within 1e-9 of an integer is
      snapped to it, as the C kernel does);
    * ``'same'``: rear = front;
    * ``'independent'``: rear reads p_f in a second sequence seeded with seed ^ 0x9E3779B97F4A7C15.

    Fractional positions within 1e-9 of an integer are snapped to it, so the values at the grid
    times t = k ds/u are exactly the grid samples (bit-for-bit the C kernel's zf, zb).
    """

    def __init__(self, *, road_class: str = "B", Gd: float | None = None, n0: float = 0.1,
                 n00: float = 0.011, ds: float = 0.025, speed: float = 10.0, seed: int = 1,
                 rear_track: str = "delayed", wheelbase: float = 3.6, t_end: float = 0.0):
        if speed <= 0:
            raise ValueError("speed must be > 0")
        if ds <= 0:
            raise ValueError("road_ds must be > 0")
        if rear_track not in ("delayed", "same", "independent"):
            raise ValueError(f"rear_track must be 'delayed', 'same' or 'independent', not {rear_track!r}")
        self.Gd = float(iso_gd(road_class) if Gd is None else Gd)
        self.n0, self.n00, self.ds, self.speed = float(n0), float(n00), float(ds), float(speed)
        self.seed = int(seed) & _MASK
        self.rear_track = rear_track
        self.L = float(wheelbase)
        D = self.L / self.ds
        self.nd = int(math.floor(D + _SNAP))
        fr = D - self.nd
        self.fr = 0.0 if abs(fr) < _SNAP else fr          # fractional part of the delay, samples
        self.npre = self.nd + 2
        self.sigma_z, self.phi, self.sd = ou_params(self.Gd, self.n0, self.n00, self.ds)
        self.rate = self.speed / self.ds                  # samples per second
        self._n = 0
        self.zf = self.zr = None
        self.ensure(t_end)

    # -- storage -----------------------------------------------------------------------------
    def ensure(self, t_end: float) -> None:
        """Generate enough samples for 0 <= t <= t_end (plus margin)."""
        n = self.npre + int(math.ceil(self.rate * max(t_end, 0.0))) + 4
        if n <= self._n:
            return
        n = max(n, int(self._n * 1.5))
        self.zf = ou_sequence(self.seed, n, self.Gd, self.n0, self.n00, self.ds)
        if self.rear_track == "independent":
            self.zr = ou_sequence(self.seed ^ GOLDEN, n, self.Gd, self.n0, self.n00, self.ds)
        else:
            self.zr = self.zf
        self._n = n

    # -- positions ---------------------------------------------------------------------------
    def _split(self, s):
        """Integer and fractional part of the (non-negative) position s, snapped near integers."""
        i = np.floor(s)
        f = s - i
        up = f > 1.0 - _SNAP
        i = np.where(up, i + 1.0, i)
        f = np.where(up | (f < _SNAP), 0.0, f)
        return i.astype(np.int64), f

    def indices(self, t):
        """(i_f, f_f, i_r, f_r, seq_r): base index and fraction of front and rear positions."""
        t = np.asarray(t, dtype=float)
        s = self.rate * t
        i_s, f = self._split(s)
        i_f = self.npre + i_s
        if self.rear_track == "delayed":
            fr = f - self.fr
            neg = fr < 0.0
            i_r = i_f - self.nd - neg.astype(np.int64)
            f_r = np.where(neg, fr + 1.0, fr)
            # re-snap (f - fr could land within 1e-9 of an integer)
            up = f_r > 1.0 - _SNAP
            i_r = np.where(up, i_r + 1, i_r)
            f_r = np.where(up | (f_r < _SNAP), 0.0, f_r)
        else:
            i_r, f_r = i_f, f
        return i_f, f, i_r, f_r

    def __call__(self, t):
        """(zr1, zr2) at time(s) t (scalars or arrays), linear interpolation."""
        tt = np.asarray(t, dtype=float)
        if tt.size and tt.min() < 0:
            raise ValueError("road is defined for t >= 0")
        self.ensure(float(tt.max()) if tt.size else 0.0)
        i_f, f_f, i_r, f_r = self.indices(tt)
        zf, zr = self.zf, self.zr
        a, b = zf[i_f], zf[i_f + 1]
        z1 = np.where(f_f == 0.0, a, a + f_f * (b - a))
        a, b = zr[i_r], zr[i_r + 1]
        z2 = np.where(f_r == 0.0, a, a + f_r * (b - a))
        if tt.ndim == 0:
            return float(z1), float(z2)
        return z1, z2

    def slopes(self, t):
        """(zr1', zr2') [m/s]: slope of the linear piece starting at or before t (right derivative)."""
        tt = np.asarray(t, dtype=float)
        self.ensure(float(tt.max()) if tt.size else 0.0)
        i_f, _, i_r, _ = self.indices(tt)
        d1 = (self.zf[i_f + 1] - self.zf[i_f]) * self.rate
        d2 = (self.zr[i_r + 1] - self.zr[i_r]) * self.rate
        if tt.ndim == 0:
            return float(d1), float(d2)
        return d1, d2

    def breakpoints(self, t0: float, t1: float) -> np.ndarray:
        """Sorted times in [t0, t1] where zr1 or zr2 has a kink, with t0 and t1 included."""
        dt = 1.0 / self.rate
        k0, k1 = math.floor(t0 * self.rate) - 1, math.ceil(t1 * self.rate) + 1
        k = np.arange(k0, k1 + 1, dtype=float)
        pts = [k * dt]
        if self.rear_track == "delayed" and self.fr != 0.0:
            # rear position s - nd - fr is integer at s = m + fr
            pts.append((k + self.fr) * dt)
        tb = np.concatenate(pts + [np.array([t0, t1])])
        tb = np.unique(tb[(tb >= t0) & (tb <= t1)])
        # merge points closer than 1e-9 of a sample (snapping tolerance)
        keep = np.concatenate(([True], np.diff(tb) > 1e-9 * dt))
        tb = tb[keep]
        tb[-1] = t1
        return tb

    def segment(self, ta: float, tb: float):
        """Linear pieces on [ta, tb] (no kink inside): returns (t_ref, z1, dz1, z2, dz2) such that
        zr_i(t) = z_i + dz_i (t - t_ref_i), dz in m/s."""
        tm = 0.5 * (ta + tb)
        self.ensure(tb)
        i_f, _, i_r, _ = self.indices(tm)
        i_f, i_r = int(i_f), int(i_r)
        dt = 1.0 / self.rate
        t_f = (i_f - self.npre) * dt
        if self.rear_track == "delayed":
            t_r = (i_r - self.npre + self.nd + self.fr) * dt
        else:
            t_r = t_f
        z1, z2 = float(self.zf[i_f]), float(self.zr[i_r])
        dz1 = (float(self.zf[i_f + 1]) - z1) * self.rate
        dz2 = (float(self.zr[i_r + 1]) - z2) * self.rate
        return t_f, z1, dz1, t_r, z2, dz2
