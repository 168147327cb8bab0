"""Spectra of signals and the frequencies the track produces (docs/model.md §14.14).

Pure functions of sampled signals: a Welch power spectral density, the RMS of a band, the largest peaks,
and the passing frequencies of a track of ``n`` elements and its grousers at a track speed. Used by
``benchmarks/spectra.py`` (h-convergence of the ripple) and by the report's fidelity section
(:mod:`bunker.steps.fidelity`).
"""

from __future__ import annotations

import math

import numpy as np


def passing_frequencies(
    v_track: float, track_length: float, n_elements: int, grouser_pitch: float
) -> dict[str, float]:
    """Frequencies the track produces at the track speed ``v_track`` relative to the chassis [Hz].

    Args:
        v_track: track speed along the loop [m/s] (sprocket speed x pitch radius); its sign is ignored.
        track_length: loop length [m].
        n_elements: elements per track [-].
        grouser_pitch: distance between grousers along the track [m].

    Returns:
        ``element``: v / (track_length / n_elements), the element (bushing) passing frequency at every
        roller and at the sprocket (the polygon of the elements wrapping around it); ``grouser``:
        v / grouser_pitch, the grouser passing frequency, which is also the tooth frequency of a
        sprocket engaging one tooth per grouser pitch (the model's sprocket is a smooth no-slip
        cylinder, docs/model.md §7: it has no teeth of its own); ``element_pair``: half the element
        frequency (a grouser pitch is about two element pitches, 38 grousers on 80 elements: the
        grouser pieces ride on element pairs); ``loop``: v / track_length, one revolution of the loop.
    """
    v = abs(float(v_track))
    return {
        "element": v * n_elements / track_length,
        "element_pair": v * n_elements / (2.0 * track_length),
        "grouser": v / grouser_pitch,
        "loop": v / track_length,
    }


def spectrum(x: np.ndarray, dt: float, segment_s: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density (linear detrend, Hann segments, half overlap).

    Args:
        x: the samples, equally spaced [unit].
        dt: their spacing [s].
        segment_s: segment length [s] (shortened to the signal; at least 8 samples).

    Returns:
        frequencies [Hz] and PSD [unit^2/Hz].
    """
    from scipy.signal import welch

    x = np.asarray(x, dtype=float)
    nper = min(len(x), max(8, int(round(segment_s / dt))))
    return welch(x, fs=1.0 / dt, nperseg=nper, detrend="linear", scaling="density")


def band_rms(f: np.ndarray, psd: np.ndarray, lo: float, hi: float) -> float:
    """RMS of the part of a signal in [lo, hi] Hz from its one-sided PSD (rectangle rule) [unit].

    Args:
        f: frequencies [Hz] (equally spaced).
        psd: one-sided PSD at ``f`` [unit^2/Hz].
        lo: lower band edge [Hz].
        hi: upper band edge [Hz].
    """
    sel = (f >= lo) & (f <= hi)
    if not np.any(sel) or len(f) < 2:
        return 0.0
    df = float(f[1] - f[0])
    return float(math.sqrt(np.sum(psd[sel]) * df))


def peaks(f: np.ndarray, psd: np.ndarray, lo: float, hi: float, n: int = 3) -> list[tuple[float, float]]:
    """The ``n`` largest local maxima of a PSD in [lo, hi] Hz, largest first.

    Args:
        f: frequencies [Hz] (equally spaced).
        psd: one-sided PSD at ``f`` [unit^2/Hz].
        lo: lower band edge [Hz].
        hi: upper band edge [Hz].
        n: how many.

    Returns:
        (frequency [Hz], amplitude sqrt(psd df) [unit]) pairs.
    """
    if len(f) < 3:
        return []
    df = float(f[1] - f[0])
    idx = [
        i
        for i in range(1, len(f) - 1)
        if lo <= f[i] <= hi and psd[i] >= psd[i - 1] and psd[i] >= psd[i + 1] and psd[i] > 0
    ]
    idx.sort(key=lambda i: -psd[i])
    return [(float(f[i]), float(math.sqrt(psd[i] * df))) for i in idx[:n]]


def nearest_line(
    frequency: float, lines: dict[str, float], tolerance: float, harmonics: int = 4
) -> str | None:
    """The name of the vehicle line (or its harmonic) nearest to ``frequency``, within ``tolerance``.

    Args:
        frequency: a peak's frequency [Hz].
        lines: name -> fundamental frequency [Hz] (e.g. :func:`passing_frequencies` of each track).
        tolerance: the largest distance that counts [Hz] (e.g. 1.5 frequency bins).
        harmonics: harmonics k = 1 ... ``harmonics`` of every line are tried.

    Returns:
        ``"<name>"`` for the fundamental, ``"<k> x <name>"`` for a harmonic, or None.
    """
    best, best_d = None, float(tolerance) * (1.0 + 1e-9)
    for name, f0 in lines.items():
        for k in range(1, harmonics + 1):
            d = abs(k * f0 - frequency)
            if f0 > 0 and d < best_d:
                best, best_d = (name if k == 1 else f"{k} x {name}"), d
    return best
