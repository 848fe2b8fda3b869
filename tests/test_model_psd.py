"""The PSD type (susp_cli/model/psd.py): reading, validation, moments and the equivalent bidisperse mixture."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.errors import InputError
from susp_cli.model.psd import PSD, lognormal_psd, normal_psd, read_psd_csv


def write(tmp_path, text, name="p.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# --- the equivalent bidisperse mixture --------------------------------------------------------

psds = st.integers(2, 30).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.01, 1000.0), min_size=n, max_size=n, unique=True),
    st.lists(st.floats(1e-3, 1.0), min_size=n, max_size=n)))


@settings(max_examples=150, deadline=None)
@given(psds)
def test_equivalent_bidisperse_matches_number_moments_0_to_3(data):
    radius, w = (np.array(v) for v in data)
    psd = PSD.from_classes(radius, w / w.sum())
    b = psd.equivalent_bidisperse()
    assert psd.radius[0] * (1 - 1e-9) <= b.a_s < b.a_l <= psd.radius[-1] * (1 + 1e-9)
    # n_s may round to 1 when the fines are very many; n_l is kept on its own
    assert b.n_s > 0 and b.n_l > 0 and b.n_s + b.n_l == pytest.approx(1.0, rel=1e-12)
    assert 0 < b.alpha < 1 and b.delta > 1
    for k in range(4):
        assert b.number_moment(k) == pytest.approx(psd.number_moment(k), rel=1e-7), k


@settings(max_examples=200, deadline=None)
@given(st.floats(0.01, 100.0), st.floats(1.0001, 50.0), st.floats(0.001, 0.999))
def test_an_exactly_bidisperse_psd_maps_to_itself(a_s, delta, alpha):
    psd = PSD.from_classes([a_s, a_s * delta], [alpha, 1 - alpha])
    b = psd.equivalent_bidisperse()
    assert b.a_s == pytest.approx(a_s, rel=1e-9)
    assert b.delta == pytest.approx(delta, rel=1e-9)
    assert b.alpha == pytest.approx(alpha, rel=1e-9, abs=1e-12)


def test_moments_by_hand():
    # two classes, radius 1 and 2, half the volume each: number fractions 8/9 and 1/9
    psd = PSD.from_classes([1.0, 2.0], [0.5, 0.5])
    np.testing.assert_allclose(psd.number_fraction, [8 / 9, 1 / 9])
    assert psd.number_moment(0) == pytest.approx(1.0)
    assert psd.number_moment(1) == pytest.approx(10 / 9)
    assert psd.number_moment(3) == pytest.approx(16 / 9)
    assert psd.volume_mean_radius == pytest.approx(1.5)
    assert psd.volume_moment(2) == pytest.approx(2.5)


def test_unit_conversion_keeps_delta_and_alpha():
    psd = lognormal_psd(10.0, 0.4)
    b, bn = psd.equivalent_bidisperse(), psd.in_unit("nm").equivalent_bidisperse()
    assert bn.a_s == pytest.approx(1000 * b.a_s) and bn.delta == pytest.approx(b.delta)
    assert bn.alpha == pytest.approx(b.alpha)


# --- parametric PSDs ------------------------------------------------------------------------

def test_lognormal_has_its_median_and_width():
    psd = lognormal_psd(20.0, 0.3, n_classes=200)
    ln_d = np.log(2 * psd.radius)
    mean = float(np.sum(psd.x * ln_d))
    sd = math.sqrt(float(np.sum(psd.x * (ln_d - mean) ** 2)))
    assert math.exp(mean) == pytest.approx(20.0, rel=1e-9)  # symmetric in ln d
    assert sd == pytest.approx(0.3, rel=0.01)  # truncation at 4 sigma and binning
    # the volume-weighted mean diameter of a log-normal: D50 exp(sigma^2/2)
    assert 2 * psd.volume_mean_radius == pytest.approx(20.0 * math.exp(0.045), rel=1e-3)


def test_truncated_normal_is_truncated_at_zero():
    psd = normal_psd(10.0, 5.0, n_classes=100)
    assert psd.radius.min() > 0 and np.all(np.diff(psd.radius) > 0)
    assert 2 * psd.volume_mean_radius > 10.0  # the cut-off left tail moves the mean up
    narrow = normal_psd(10.0, 1.0)
    assert 2 * narrow.volume_mean_radius == pytest.approx(10.0, rel=1e-6)


@pytest.mark.parametrize("sigma_ln", [0.1, 0.3, 0.8])
def test_instrument_diameters_of_a_lognormal(sigma_ln):
    """Log-normal in volume: Dv_q = D50 exp(z_q sigma), D[4,3] = D50 exp(sigma^2/2), D[3,2] = D50 exp(-sigma^2/2)."""
    from scipy.stats import norm

    psd = lognormal_psd(10.0, sigma_ln, n_classes=200)
    for q in (0.1, 0.5, 0.9):
        assert psd.percentile_diameter(q) == pytest.approx(10.0 * math.exp(norm.ppf(q) * sigma_ln), rel=2e-3)
    assert psd.de_brouckere_diameter == pytest.approx(10.0 * math.exp(sigma_ln**2 / 2), rel=1e-3)
    assert psd.sauter_diameter == pytest.approx(10.0 * math.exp(-sigma_ln**2 / 2), rel=1e-3)


def test_instrument_diameters_by_hand():
    psd = PSD.from_classes([1.0, 4.0], [0.25, 0.75], "um")  # diameters 2 and 8
    assert psd.sauter_diameter == pytest.approx(2.0 / (0.25 / 1.0 + 0.75 / 4.0))
    assert psd.de_brouckere_diameter == pytest.approx(2.0 * (0.25 + 3.0))
    # cumulative 0.125 at d = 2 and 0.625 at d = 8, linear in ln d between
    assert psd.percentile_diameter(0.5) == pytest.approx(2.0 * 4.0 ** 0.75)
    assert psd.percentile_diameter(0.1) == pytest.approx(2.0) and psd.percentile_diameter(0.9) == pytest.approx(8.0)


# --- CSV --------------------------------------------------------------------------------------

def test_csv_volume_percent_diameter(tmp_path):
    path = write(tmp_path, "# a comment\ndiameter_um,volume_percent\n2,25\n4,50\n8,25\n")
    psd = read_psd_csv(path)
    assert psd.length_unit == "um"
    np.testing.assert_allclose(psd.radius, [1, 2, 4])
    np.testing.assert_allclose(psd.x, [0.25, 0.5, 0.25])


def test_csv_cumulative_gives_class_differences(tmp_path):
    path = write(tmp_path, "diameter (µm),cumulative_percent\n1,0\n4,40\n16,100\n")
    psd = read_psd_csv(path)
    np.testing.assert_allclose(psd.radius, [1.0, 4.0])  # geometric centres of [0.5, 2] and [2, 8]
    np.testing.assert_allclose(psd.x, [0.4, 0.6])


def test_csv_radius_with_size_unit_option(tmp_path):
    path = write(tmp_path, "radius,volume_fraction\n0.5,0.3\n2.0,0.7\n")
    psd = read_psd_csv(path, size_unit="mm")
    assert psd.length_unit == "mm"
    np.testing.assert_allclose(psd.radius, [0.5, 2.0])


# --- instrument exports: the same powder however it is written ------------------------------------

@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.05, 500.0), min_size=n, max_size=n, unique=True),
    st.lists(st.integers(1, 1000), min_size=n, max_size=n))))
def test_export_spellings_read_as_the_plain_csv(tmp_path_factory, data):
    """Per-class and cumulative data, comma or ';'/tab with decimal commas, instrument headers,
    passing or retained: each spelling of one powder reads as the plain CSV does."""
    sizes, weights = data
    d = np.sort(np.round(np.asarray(sizes), 4))
    if np.any(np.diff(d) <= 0):
        return
    pct = 100.0 * np.asarray(weights, float) / np.sum(weights)
    tmp = tmp_path_factory.mktemp("export")

    def rows(a, b, sep=",", dec="."):
        return "".join(f"{float(x)!r}{sep}{float(y)!r}\n".replace(".", dec) for x, y in zip(a, b))

    plain = read_psd_csv(write(tmp, "diameter_um,volume_percent\n" + rows(d, pct), "plain.csv"))
    euro = read_psd_csv(write(tmp, "Size Classes (µm);Volume In %;\n"
                              + rows(d, pct, ";", ",").replace("\n", ";\n"), "euro.csv"))
    tab = read_psd_csv(write(tmp, "Diameter (um)\tVolume (%)\n" + rows(d, pct, "\t", ","), "tab.txt"))
    for other in (euro, tab):
        assert other.length_unit == "um"
        np.testing.assert_allclose(other.radius, plain.radius, rtol=1e-12)
        np.testing.assert_allclose(other.x, plain.x, rtol=1e-12)
    passing = np.cumsum(pct)
    passing[-1] = 100.0
    cum = read_psd_csv(write(tmp, "diameter_um,cumulative_percent\n" + rows(d, passing), "cum.csv"))
    under = read_psd_csv(write(tmp, "Diameter (µm);Undersize (%)\n" + rows(d, passing, ";", ","), "under.csv"))
    over = read_psd_csv(write(tmp, "Size (um)\tOversize (%)\n" + rows(d, 100.0 - passing, "\t"), "over.txt"))
    coarse_first = read_psd_csv(write(tmp, "Size (um),Passing (%)\n" + rows(d[::-1], passing[::-1]), "desc.csv"))
    # words in another order, and ISO 9276's cumulative Q3
    reordered = read_psd_csv(write(tmp, "Diameter (um),Cumulative % passing\n" + rows(d, passing), "words.csv"))
    q3 = read_psd_csv(write(tmp, "Size (um)\tQ3 [%]\n" + rows(d, passing, "\t"), "q3.txt"))
    # a sieve analysis (aggregates, sand): aperture sizes, coarsest sieve first, percent passing
    sieve = read_psd_csv(write(tmp, "Sieve size (um);% passing\n" + rows(d[::-1], passing[::-1], ";", ","),
                               "sieve.csv"))
    aperture = read_psd_csv(write(tmp, "Aperture (um),Passing (%)\n" + rows(d, passing), "aperture.csv"))
    for other in (under, over, coarse_first, reordered, q3, sieve, aperture):
        np.testing.assert_allclose(other.radius, cum.radius, rtol=1e-12)
        np.testing.assert_allclose(other.x, cum.x, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("encoding", ["utf-8", "utf-8-sig", "utf-16", "cp1252"])
def test_exports_in_windows_encodings(tmp_path, encoding):
    """Instrument software on Windows writes 'µm' in Windows-1252, spreadsheets' 'Unicode text' in UTF-16."""
    path = tmp_path / "export.txt"
    path.write_bytes("Size Classes (µm)\tVolume In %\n2\t25\n4\t50\n8\t25\n".encode(encoding))
    psd = read_psd_csv(str(path))
    assert psd.length_unit == "um"
    np.testing.assert_allclose(psd.radius, [1, 2, 4])
    np.testing.assert_allclose(psd.x, [0.25, 0.5, 0.25])


def test_retained_is_the_complement_of_passing(tmp_path):
    over = read_psd_csv(write(tmp_path, "diameter_mm,Oversize (%)\n0.1,100\n0.2,70\n0.4,10\n0.8,0\n"))
    np.testing.assert_allclose(over.x, [0.3, 0.6, 0.1])
    np.testing.assert_allclose(over.radius, np.sqrt([0.05 * 0.1, 0.1 * 0.2, 0.2 * 0.4]))


BAD = [
    ("Size (um);Volume (%)\n1,5;50\n3;50\n", None),  # decimal comma in one row only: read
    ("diameter_um,Oversize (%)\n1,100\n2,40\n3,60\n4,0\n", "(percent retained) rises from 40 to 60"),
    ("diameter_um,Oversize (%)\n1,100\n2,40\n4,1\n", "must start <= 100 and end at 0"),
    ("diameter_um,Volume density (%)\n1,50\n2,50\n", "'Volume density (%)' is a volume density (q3"),
    ("diameter_um,q3 (%)\n1,50\n2,50\n", "'q3 (%)' is a volume density (q3"),
    ("diameter_um,q3lg\n1,50\n2,50\n", "'q3lg' is a volume density (q3"),
    ("diameter_um;volume_percent\n1;50\n2;40\n", "sum to 0.9"),
    ("diameter_um,volume_fraction\n-1,0.5\n2,0.5\n", "sizes must be positive"),
    ("diameter_um,volume_fraction\n0,0.5\n2,0.5\n", "sizes must be positive"),
    ("diameter_um,volume_fraction\n1,0.5\n2,0.4\n", "sum to 0.9"),
    ("diameter_um,volume_fraction\n1,0.5000001\n2,0.5000001\n", None),  # 2e-7 off: allowed
    ("diameter_um,volume_fraction\n1,0.500001\n2,0.500001\n", "must sum to 1 within 1e-06"),
    ("diameter_um,volume_fraction\n1,1\n", "at least 2"),
    ("diameter_um,volume_fraction\n1,1\n2,0\n", "a single size class"),
    ("diameter_um,cumulative_percent\n1,10\n2,60\n3,50\n4,100\n", "must not decrease"),
    ("diameter_um,cumulative_percent\n1,10\n2,60\n4,99\n", "end at 100"),
    ("diameter_um,cumulative_percent\n2,10\n1,100\n", "must not decrease"),  # coarse first: read so
    ("diameter_um,cumulative_percent\n1,10\n3,60\n2,100\n", "increase (or decrease) strictly"),
    ("diameter,volume_fraction\n1,0.5\n2,0.5\n", "states no unit"),
    ("diameter_furlong,volume_fraction\n1,0.5\n2,0.5\n", "unknown length unit"),
    ("diameter_um,mass_fraction\n1,0.5\n2,0.5\n", "unknown column 'mass_fraction'"),
    ("diameter_um,volume_fraction\n1,abc\n2,0.5\n", "not a number"),
    ("diameter_um,volume_fraction\n1,0.5\n1,0.5\n", "appears twice"),
    ("", "not a readable CSV"),
]


@pytest.mark.parametrize("text, needle", BAD)
def test_csv_validation(tmp_path, text, needle):
    path = write(tmp_path, text)
    if needle is None:
        read_psd_csv(path)
        return
    with pytest.raises(InputError) as exc:
        read_psd_csv(path)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg and path in msg or "--size-unit" in msg, msg


def test_csv_more_than_200_classes(tmp_path):
    rows = "".join(f"{1 + i},{1 / 201}\n" for i in range(201))
    with pytest.raises(InputError, match="at most 200"):
        read_psd_csv(write(tmp_path, "diameter_um,volume_fraction\n" + rows))
    ok = "".join(f"{1 + i},{1 / 200}\n" for i in range(200))
    assert read_psd_csv(write(tmp_path, "diameter_um,volume_fraction\n" + ok, "ok.csv")).n_classes == 200


def test_csv_missing_and_binary(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_psd_csv(str(tmp_path / "nope.csv"))
    (tmp_path / "b.csv").write_bytes(bytes(range(128, 256)))
    with pytest.raises(InputError, match="not a readable text file"):
        read_psd_csv(str(tmp_path / "b.csv"))
    (tmp_path / "z.csv").write_bytes(b"diameter_um,volume_fraction\n1,0.5\x00\n2,0.5\n")
    with pytest.raises(InputError, match="not a readable text file"):
        read_psd_csv(str(tmp_path / "z.csv"))


def test_size_unit_disagreeing_with_header(tmp_path):
    with pytest.raises(InputError, match="--size-unit = nm"):
        read_psd_csv(write(tmp_path, "diameter_um,volume_fraction\n1,0.5\n2,0.5\n"), size_unit="nm")


def test_mixing_two_powders():
    a = PSD.from_classes([1.0, 2.0], [0.5, 0.5], "um")
    b = PSD.from_classes([0.1, 1.0], [0.5, 0.5], "mm")  # 100 and 1000 um
    m = a.mixed_with(b, 0.2)
    np.testing.assert_allclose(m.radius, [1, 2, 100, 1000])
    np.testing.assert_allclose(m.x, [0.4, 0.4, 0.1, 0.1])
    assert a.mixed_with(a, 0.3).x == pytest.approx(a.x)  # equal sizes merge
