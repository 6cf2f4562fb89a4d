"""Identification from measured frequency responses: the CSV format, the fit, what the data determine.

Noise-free data of the model must be fitted to 1e-6; the simulator's chirp data (200 s, the default
noise, no Coulomb friction) must give k_b, I_m and d_m within 2 % with standard errors that cover
the truth (3 standard errors); a load-locked response alone must be reported underdetermined with
the direction it cannot see; data the model cannot explain (three-body data, Coulomb friction) must
be reported as a misfit, never as identified values.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from seaopt.errors import ProblemFileError, ValidationError
from seaopt.identify.fit import identify
from seaopt.identify.model import plant_values, response
from seaopt.identify.simulated import chirp_frf, quiet_spec
from seaopt.loop.frf_data import FRFData, from_frd, parse_source, read_frf_csv, write_frf_csv
from seaopt.loop.model import TABLE1

I_G = 0.07885
OMEGA = np.geomspace(0.6, 1300.0, 300)
#: a start far from the truth (every parameter off by 30 % to a factor 2)
START = dataclasses.replace(TABLE1, k_b=4000.0, I_m=0.5, d_m=1.0, d_mg=50.0, k_g=2e4)
FIVE = ("k_b", "I_m", "d_m", "d_mg", "k_g")


def exact(I_l: float | None, model: str = "lumped") -> FRFData:
    p = response(plant_values(TABLE1, I_G), OMEGA, I_l, model=model)
    return FRFData(OMEGA, np.asarray(p.re).ravel() + 1j * np.asarray(p.im).ravel(), I_l, name="exact")


def truth(name: str) -> float:
    return I_G if name == "I_g" else getattr(TABLE1, name)


# ------------------------------------------------------------------------------------------ CSV
def _csv(tmp_path, text: str):
    path = tmp_path / "data.csv"
    path.write_text(text)
    return path


GOOD_ROWS = "\n".join(f"{w},{-0.1 * k},{-5.0 * k}" for k, w in enumerate(np.geomspace(1, 100, 10), 1))


@pytest.mark.parametrize(("text", "column"), [
    ("frequency,mag_db,phase_deg\n" + GOOD_ROWS, "omega"),
    ("omega,mag_db\n" + GOOD_ROWS.replace(",-5", ";"), "mag_db and phase_deg, or re and im"),
    ("omega,mag_db,phase_deg\n" + GOOD_ROWS.replace("1.0,", "-1.0,", 1), "omega"),
    ("omega,mag_db,phase_deg\n" + GOOD_ROWS.replace("1.0,", "200.0,", 1), "omega"),
    ("omega,mag_db,phase_deg\n" + GOOD_ROWS.replace("-0.1,", "nan,", 1), "response"),
    ("omega,mag_db,phase_deg\n" + "\n".join(GOOD_ROWS.splitlines()[:5]), "omega"),
    ("omega,mag_db,phase_deg,extra\n" + GOOD_ROWS, "extra"),
    ("omega,mag_db,phase_deg\n" + GOOD_ROWS.replace("-0.1,", "x,", 1), "mag_db"),
    ("omega,re,im,coherence\n" + "\n".join(f"{ln},1.5" for ln in GOOD_ROWS.splitlines()), "coherence"),
    ("omega,re,im,std\n" + "\n".join(f"{ln},0" for ln in GOOD_ROWS.splitlines()), "std"),
    ("omega,re,im,std,coherence\n" + "\n".join(f"{ln},1,1" for ln in GOOD_ROWS.splitlines()), "coherence"),
])
def test_a_bad_file_is_one_line_naming_the_column(tmp_path, text, column):
    with pytest.raises(ProblemFileError) as err:
        read_frf_csv(_csv(tmp_path, text))
    message = str(err.value)
    assert "\n" not in message and f"`{column}`" in message


def test_mag_phase_and_re_im_read_the_same(tmp_path):
    rows = [(float(w), 20 * math.log10(abs(h)), math.degrees(float(np.angle(h))))
            for w, h in zip(OMEGA, exact(None).response, strict=True)]
    a = read_frf_csv(_csv(tmp_path, "# a comment\nomega,mag_db,phase_deg\n"
                          + "\n".join(",".join(repr(v) for v in r) for r in rows)))
    b = read_frf_csv(write_frf_csv(exact(0.3), tmp_path / "b.csv", "written\nby a test"), 0.3)
    assert_allclose(a.response, exact(None).response, rtol=1e-13)
    assert_allclose(b.response, exact(0.3).response, rtol=0.0)  # repr round-trips exactly
    assert (a.I_l, b.I_l) == (None, 0.3)


def test_sources_name_the_load():
    assert parse_source("bench.csv") == ("bench.csv", None)
    assert parse_source("dir/bench@x.csv@0.3") == ("dir/bench@x.csv", 0.3)
    with pytest.raises(ProblemFileError, match="number"):
        parse_source("bench.csv@heavy")


def test_a_frequency_response_data_object_is_accepted():
    import control

    d = exact(0.3)
    frd = control.FrequencyResponseData(d.response, d.omega)
    assert_allclose(from_frd(frd, 0.3).response, d.response, rtol=1e-15)


# ------------------------------------------------------------------------------------------ fits
@pytest.mark.parametrize(("data", "fixed"), [
    ([0.3], {}),                     # one known load fixes every parameter
    ([None, 2.0], {}),               # locked and a known load
    ([None], {"k_g": 1e4}),          # locked, with k_g known
])
def test_noise_free_data_are_fitted_to_1e_6(data, fixed):
    fit = identify([exact(x) for x in data], START, fixed=fixed, starts=8)
    assert fit.status == "identified", fit.message
    for name in FIVE:
        assert_allclose(fit.value(name), truth(name), rtol=1e-6, err_msg=name)
    assert fit.misfit_db < 1e-9


def test_the_three_body_model_is_fitted_to_1e_6():
    fit = identify([exact(0.3, "three_body")], START, model="three_body", starts=8)
    assert fit.status == "identified", fit.message
    for name in (*FIVE, "I_g"):
        assert_allclose(fit.value(name), truth(name), rtol=1e-6, err_msg=name)


def test_a_locked_response_alone_is_underdetermined():
    fit = identify([exact(None)], START, starts=8)
    assert fit.status == "underdetermined" and fit.plant is None
    # P_n is unchanged when every parameter is scaled alike: the one direction it cannot see
    (direction,) = fit.unseen
    assert_allclose(np.abs([direction[n] for n in FIVE]), 1.0 / math.sqrt(5.0), rtol=1e-6)
    assert all(math.isnan(e.value) for e in fit.estimates if not e.fixed)
    assert "--fix" in fit.message and "FILE@I_l" in fit.message


@pytest.mark.parametrize(("fixed", "message"), [({"k_x": 1.0}, "k_x"), ({"k_g": -1.0}, "fix.k_g")])
def test_bad_fixed_values_are_refused(fixed, message):
    with pytest.raises(ValidationError, match=message):
        identify([exact(0.3)], START, fixed=fixed)


# ------------------------------------------------------------------------------------------ simulated data
@pytest.fixture(scope="module")
def chirp_at_load():
    return chirp_frf(TABLE1, 0.3, spec=quiet_spec())


@pytest.mark.parametrize("fixed", [{}, {"k_g": 1e4}])
def test_simulated_chirp_data_recover_the_plant(chirp_at_load, fixed):
    fit = identify([chirp_at_load], START, fixed=fixed, hold_s=quiet_spec().Ts)
    assert fit.status == "identified", fit.message
    for name in ("k_b", "I_m", "d_m"):
        e = next(x for x in fit.estimates if x.name == name)
        assert abs(e.value / truth(name) - 1.0) < 0.02, name
        assert abs(e.value - truth(name)) <= 3.0 * e.std_error, name  # the standard errors cover the truth


def test_a_lumped_fit_of_three_body_data_is_a_misfit():
    spec = dataclasses.replace(quiet_spec(), plant_model="three_body", I_g=I_G)
    data = chirp_frf(TABLE1, 0.3, spec=spec)
    lumped = identify([data], START, hold_s=spec.Ts, starts=8)
    gear = identify([data], START, model="three_body", hold_s=spec.Ts, starts=8)
    assert lumped.status == "misfit" and lumped.plant is None and "three_body" in lumped.message
    assert gear.status == "identified", gear.message
    assert gear.misfit_db < 0.05 * lumped.misfit_db
    assert abs(gear.I_g / I_G - 1.0) < 0.01


def test_coulomb_friction_is_not_reported_as_a_linear_plant():
    spec = quiet_spec(coulomb=True)
    fit = identify([chirp_frf(TABLE1, 0.3, spec=spec)], START, hold_s=spec.Ts, starts=8)
    assert fit.status == "misfit" and fit.scale > 10.0
