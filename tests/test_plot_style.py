"""Readable figures: coinciding frequency markers share one label, line spectra are stems at the lines,
a mean that dwarfs the dynamic part is detected, time plots name the part of the window they show."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mbs.post.plot_style import line_peaks, mark_frequencies, mean_dwarfs, merged_marks, stem_spectrum, window_note  # noqa: E402
from mbs.post.results import amplitude_spectrum  # noqa: E402

FREQS = {"f1": 1944.4, "f2": 538.3, "fH": 2.5756, "fp": 20.69, "fr1": 8.491, "fs2": 5.915, "fm": 9.124, "fr2": 2.5756}


def test_coinciding_markers_share_a_label():
    groups = {tuple(names): pos for pos, names, _ in merged_marks(FREQS, list(FREQS), 0.5, 3000)}
    assert ("fH", "fr2") in groups and ("fr1", "fm") in groups and ("f1",) in groups
    fig, ax = plt.subplots()
    ax.set_xscale("log")
    ax.set_xlim(0.5, 3000)
    mark_frequencies(ax, FREQS, list(FREQS), 0.5, 3000)
    labels = sorted(t.get_text() for t in ax.texts)
    assert labels == sorted(["fH = fr2", "fr1 / fm", "fs2", "fp", "f2", "f1"])
    plt.close(fig)


def test_line_spectrum_stems_sit_on_the_lines():
    dt = 1e-4
    t = np.arange(20000) * dt
    x = 3.0 * np.cos(2 * np.pi * 500 * t) + 0.01 * np.cos(2 * np.pi * 37 * t)
    f, a = amplitude_spectrum(x, dt)
    k = line_peaks(f, a)
    assert np.allclose(sorted(f[k]), [37, 500], atol=1.0) and np.isclose(a[k].max(), 3.0, rtol=2e-2)
    fig, ax = plt.subplots()
    stem_spectrum(ax, f, a, 1.0, 2000.0)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log" and len(ax.collections) == 1
    assert len(ax.collections[0].get_segments()) == 2          # one stem per line, no connected curve
    plt.close(fig)


def test_mean_dwarfing_the_dynamic_part_and_window_note():
    t = np.linspace(0, 0.1, 1000, endpoint=False)
    planet = np.vstack([50 * np.sin(400 * t), -58e3 + 800 * np.sin(3000 * t)])
    journal = np.vstack([1000 * np.sin(400 * t), -2000 + 500 * np.sin(3000 * t)])
    assert mean_dwarfs(planet) and not mean_dwarfs(journal)
    assert window_note(t, 0.02) == "first 20.0 ms of the 100.0 ms window (t = 0.0 ms at its start)"
    assert window_note(t, 1.0) == "the whole 100.0 ms window"
