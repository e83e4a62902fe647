"""Measured irregularity CSV: format, units, located errors, resampling and band limiting."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtsafety.errors import ConfigError
from vtsafety.irregularity.measured import read_measured_csv

HEADER = "mileage [m], vertical [mm], alignment [mm], cross_level [mm], gauge [mm]\n"


def _write(tmp_path, text, name="irr.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_reads_mm_header_any_column_order_and_comments(tmp_path):
    text = (
        "# measured 2023, detrended\n"
        "\n"
        "gauge [mm], mileage [km], Vertical [mm], cross-level [mm], alignment [mm]\n"
        "0.4, 1.000, 1.0, 2.0, 3.0\n"
        "# a comment inside the data\n"
        "0.8, 1.00025, -1.0, -2.0, -3.0\n"
    )
    m = read_measured_csv(_write(tmp_path, text))
    np.testing.assert_allclose(m.mileage, [1000.0, 1000.25])
    np.testing.assert_allclose(m.irregularity[:, 0], [1e-3, 3e-3, 2e-3, 0.4e-3])  # COMPONENTS order
    np.testing.assert_allclose(m.irregularity[:, 1], [-1e-3, -3e-3, -2e-3, 0.8e-3])
    assert m.irregularity.shape == (4, 2)


def test_units_option_applies_to_columns_without_unit(tmp_path):
    text = "mileage, vertical, alignment, cross_level, gage\n0, 1, 2, 3, 4\n1, 5, 6, 7, 8\n"
    p = _write(tmp_path, text)
    m = read_measured_csv(p, units="mm")
    np.testing.assert_allclose(m.irregularity[:, 1], [5e-3, 6e-3, 7e-3, 8e-3])
    # read as metres, 8 "m" of gauge is not an irregularity: the error suggests millimetres
    with pytest.raises(ConfigError, match=r"irr\.csv:2: .*millimetres"):
        read_measured_csv(p)
    small = _write(tmp_path, "mileage, vertical, alignment, cross_level, gauge\n0, 1e-3, 0, 0, 0\n1, 0, 0, 0, 0\n", "m.csv")
    assert read_measured_csv(small).irregularity[0, 0] == 1e-3
    with pytest.raises(ConfigError):
        read_measured_csv(p, units="inch")


@pytest.mark.parametrize(
    "body, where, match",
    [
        (HEADER + "0, 1, 2, 3\n", 2, "expected 5 fields"),
        (HEADER + "0, 1, 2, 3, 4\n0.25, 1, x, 3, 4\n", 3, "'x' is not a number"),
        (HEADER + "0, 1, 2, 3, 4\n0.25, 1, nan, 3, 4\n", 3, "non-finite"),
        (HEADER + "0, 1, 2, 3, 4\n0.25, 1, 2, 3, 4\n0.25, 1, 2, 3, 4\n", 4, "does not increase"),
        (HEADER + "0, 1, 2, 3, 4\n# gap\n0.5, 1, 2, 3, 4\n0.4, 1, 2, 3, 4\n", 5, "does not increase"),
        ("mileage [m], vertical [mm], alignment [mm], cross_level [mm]\n0,1,2,3\n", 1, "lacks column"),
        ("mileage [m], vertical [mm], vertical [mm], cross_level [mm], gauge\n", 1, "appears twice"),
        ("mileage [m], twist [mm], alignment [mm], cross_level [mm], gauge\n", 1, "unknown column 'twist'"),
        ("mileage [ft], vertical, alignment, cross_level, gauge\n", 1, r"mileage unit \[ft\]"),
        ("mileage, vertical [cm], alignment, cross_level, gauge\n", 1, r"unit \[cm\]"),
        ("mileage, vertical (mm), alignment, cross_level, gauge\n", 1, "cannot read header"),
    ],
)
def test_located_errors(tmp_path, body, where, match):
    p = _write(tmp_path, body)
    with pytest.raises(ConfigError, match=match) as exc:
        read_measured_csv(p)
    assert f"{p}:{where}:" in str(exc.value)


def test_file_level_errors(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        read_measured_csv(tmp_path / "missing.csv")
    with pytest.raises(ConfigError, match="no header"):
        read_measured_csv(_write(tmp_path, "# only comments\n"))
    with pytest.raises(ConfigError, match="at least two data rows"):
        read_measured_csv(_write(tmp_path, HEADER + "0, 1, 2, 3, 4\n"))


def test_resample_is_linear_and_refuses_extrapolation(tmp_path):
    x = np.array([0.0, 1.0, 3.0])
    rows = "\n".join(f"{xi}, {2 * xi}, {-xi}, {xi ** 2}, 1" for xi in x)
    m = read_measured_csv(_write(tmp_path, HEADER + rows + "\n"))
    out = m.resample([0.5, 2.0, 3.0])
    np.testing.assert_allclose(out[0], [1e-3, 4e-3, 6e-3])
    np.testing.assert_allclose(out[2], [0.5e-3, 5e-3, 9e-3])  # linear between nodes, not x²
    np.testing.assert_allclose(out[3], 1e-3)
    with pytest.raises(ConfigError, match="outside the measured mileage"):
        m.resample([-0.1, 1.0])
    with pytest.raises(ConfigError, match="outside"):
        m.resample([3.5])


def test_low_pass_to_band(tmp_path):
    # 50 m wave (inside the 2-120 m band) + 1 m wave (outside).  Zero-phase 4th-order
    # Butterworth applied twice: |H|² = 1/(1 + (f/f_c)^8) per pass -> gain at 1/50 m⁻¹:
    # 1 - 4e-12; at 1 m⁻¹ with f_c = 0.5: 1/257.  Checked away from the ends (filter transients).
    x = np.arange(0.0, 1000.0, 0.25)
    long_wave = 2.0 * np.sin(2 * math.pi * x / 50.0)
    short_wave = 0.5 * np.sin(2 * math.pi * x / 1.0 + 0.3)
    very_long = 1.0 * np.sin(2 * math.pi * x / 300.0)
    v = long_wave + short_wave + very_long
    rows = "\n".join(f"{a:.6f}, {b:.9f}, 0, 0, 0" for a, b in zip(x, v))
    m = read_measured_csv(_write(tmp_path, HEADER + rows + "\n"))
    x_new = np.arange(100.0, 900.0, 0.1)
    out = m.resample(x_new, wavelength_min=2.0)[0]
    kept = 2e-3 * np.sin(2 * math.pi * x_new / 50.0) + 1e-3 * np.sin(2 * math.pi * x_new / 300.0)
    residual = out - kept
    assert np.max(np.abs(residual)) < 0.5e-3 / 257 * 1.5 + 2e-8  # filtered short wave + rounding in the file
    raw = m.resample(x_new)[0]
    assert np.max(np.abs(raw - kept)) > 0.3e-3  # without: short wave stays
    # Band-pass 2-120 m also removes the 300 m wave: the analog band-pass response
    # |H|² = 1/(1 + ((f² − f0²)/(f B))^8), f0² = f1 f2, B = f2 − f1, gives 5.8e-4 per pass at
    # 300 m and 1 − 4.6e-4 at 50 m, so ≤ 2 µm of error; checked 300 m from the ends, where
    # the high-pass start-up transient (it decays over a few 120 m wavelengths) has gone.
    mid = np.arange(300.0, 700.0, 0.1)
    band = m.resample(mid, wavelength_min=2.0, wavelength_max=120.0)[0]
    assert np.max(np.abs(band - 2e-3 * np.sin(2 * math.pi * mid / 50.0))) < 5e-6
    with pytest.raises(ConfigError, match="twice the sampling interval"):
        m.resample(x_new, wavelength_min=0.4)


def test_a_wrong_file_is_not_copied_into_the_error(tmp_path):
    # pointed at someone's key file by mistake: the message locates the problem and quotes at
    # most QUOTE_CHARS printable characters of it
    secret = "-----BEGIN PRIVATE KEY-----MIIEvQIBADANBgkqhkiG9w0BAQEFAASCBKcwggSjAgEAAoIBAQC7" + "\x1b[31m"
    p = _write(tmp_path, secret + "\nMIIEvQIBADANBgkqhkiG9w0BAQEFAASC\n", "id_rsa")
    with pytest.raises(ConfigError) as exc:
        read_measured_csv(p)
    message = str(exc.value)
    assert f"{p}:1:" in message
    assert "MIIEvQIBADANBgkqhkiG9w0" not in message and "\x1b" not in message
    assert "'-----BEGIN PRIVATE KEY--...'" in message  # 24 characters, then an ellipsis
