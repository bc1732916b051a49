#!/usr/bin/env python3
"""Checks talus's band-pass against scipy's (test-only; tests/unit/test_compare.cpp).

Reads a CSV of x (noise) and y (talus's zero-phase 4th-order Butterworth band-pass of x over
periods 30-140 s at a 1 s step) and filters x with scipy.signal.butter(..., output="sos") and
sosfiltfilt. Exit 0 when they agree to 1e-9 of the output's scale, 1 when not, 77 when scipy is
not installed (the test skips then).
"""
import sys

try:
    import numpy as np
    from scipy import signal
except ImportError as e:
    print(f"scipy is not available: {e}")
    sys.exit(77)

data = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
x, y = data[:, 0], data[:, 1]
sos = signal.butter(4, [1 / 140, 1 / 30], btype="bandpass", fs=1.0, output="sos")
ref = signal.sosfiltfilt(sos, x)
err = np.max(np.abs(ref - y)) / np.max(np.abs(ref))
print(f"max |talus - scipy| / max |scipy| = {err:.3g} over {len(x)} samples")
sys.exit(0 if err < 1e-9 else 1)
