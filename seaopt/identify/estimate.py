"""A frequency response from one record of a broadband input: band-averaged H1 with its scatter.

:func:`band_frf` takes the discrete Fourier transforms of the whole input ``r`` and output ``y``
(no window: a chirp starts at zero and its record holds every frequency of its band), and in
log-spaced bands of :data:`PER_DECADE` per decade forms

    H = sum_k Y_k conj(R_k) / sum_k |R_k|^2,      std = sqrt(sum_k |R_k|^2 |Y_k / R_k - H|^2
                                                             / sum_k |R_k|^2 / (n - 1))

over the ``n`` bins ``k`` of a band (the weighted mean of the bins' ratios and its standard error),
at the bins' ``|R|^2``-weighted mean frequency. Against Welch's averaged H1 of short segments this
keeps the record's whole resolution (``1 / T``) where a chirp sweeps slowly, which is where a free
load's response changes fastest.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ValidationError

__all__ = ["band_frf", "PER_DECADE", "MIN_BINS"]

#: bands per decade of frequency
PER_DECADE = 100
#: bins a band needs (a band with fewer is merged into the next)
MIN_BINS = 4


def band_frf(r: np.ndarray, y: np.ndarray, Ts: float, band_hz: tuple[float, float],
             per_decade: int = PER_DECADE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Band-averaged frequency response of ``r -> y`` (module docstring).

    Parameters
    ----------
    r, y : numpy.ndarray
        Input and output samples, one record.
    Ts : float
        Sample time [s].
    band_hz : (float, float)
        Frequencies kept [Hz] (the input's band).
    per_decade : int
        Bands per decade.

    Returns
    -------
    omega : numpy.ndarray
        Band frequencies [rad/s].
    H : numpy.ndarray
        Complex response per band.
    std : numpy.ndarray
        Standard error of ``H`` per band (its scatter over the band's bins).
    """
    if r.shape != y.shape or r.ndim != 1 or r.size < 16:
        raise ValidationError("`band_frf` needs input and output records of one length, at least 16 "
                              "samples")
    R, Y = np.fft.rfft(r), np.fft.rfft(y)
    f = np.fft.rfftfreq(r.size, Ts)
    keep = (f >= band_hz[0]) & (f <= band_hz[1]) & (np.abs(R) > 0.0)
    f, R, Y = f[keep], R[keep], Y[keep]
    bands = max(2, math.ceil(per_decade * math.log10(band_hz[1] / band_hz[0])))
    edges = np.geomspace(band_hz[0], band_hz[1], bands + 1)
    which = np.clip(np.searchsorted(edges, f, side="right") - 1, 0, edges.size - 2)
    omega, H, std = [], [], []
    start = 0
    for b in range(edges.size - 1):
        members = np.flatnonzero((which >= start) & (which <= b))
        if members.size < MIN_BINS and b < edges.size - 2:
            continue  # too few bins yet: merge with the next band
        start = b + 1
        if members.size < 2:
            continue
        w = np.abs(R[members]) ** 2
        ratio = Y[members] / R[members]
        h = np.sum(Y[members] * np.conj(R[members])) / np.sum(w)
        spread = np.sum(w * np.abs(ratio - h) ** 2) / np.sum(w) / (members.size - 1)
        omega.append(2.0 * math.pi * float(np.sum(w * f[members]) / np.sum(w)))
        H.append(h)
        std.append(max(math.sqrt(float(spread)), 1e-9 * abs(h)))  # noise-free data: a floor, not 0
    return np.array(omega), np.array(H), np.array(std)
