"""The Python package against the command line on the bundled campaign:
simulate -> coarse -> fine -> verify -> guide/display, equal to 1e-9 (the
CLI's CSVs carry 9 decimals), and the same error messages.

Run by CTest (python.pytest) with PYTHONPATH=build/<preset>/python,
TCAL_CLI=the tcal executable, TCAL_EXAMPLES=examples/."""
import csv
import json
import re
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import tcal

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "examples"))
import workflow  # noqa: E402

TCAL = os.environ.get("TCAL_CLI", "tcal")
EXAMPLES = os.environ.get("TCAL_EXAMPLES", os.path.join(os.path.dirname(__file__), "../../examples"))
CONFIG = os.path.join(EXAMPLES, "campaign", "config.json")


def run(*args, expect=0):
    p = subprocess.run([TCAL, *map(str, args)], capture_output=True, text=True)
    assert p.returncode == expect, p.stderr
    return p


def read_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    header, data = rows[0], rows[1:]
    return {h: [r[i] for r in data] for i, h in enumerate(header)}


def floats(col):
    return np.array([float(x) for x in col])


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """The CLI's whole workflow on the bundled campaign's config."""
    d = tmp_path_factory.mktemp("campaign")
    run("simulate", "--config", CONFIG, "-o", d)
    with open(d / "level.args") as f:
        level = f.read().split()
    run("coarse", *level, "-o", d / "coarse.json")
    run("fine", d / "sightings.csv", "--coarse", d / "coarse.json", "-o", d / "fine.json",
        "--residuals", d / "res.csv")
    run("verify", "-c", d / "fine.json", d / "verify.csv", "--csv", d / "table.csv")
    run("guide", "-c", d / "fine.json", d / "verify.csv", "-o", d / "guide.csv")
    run("display", "-c", d / "fine.json", d / "verify.csv", "-o", d / "display.csv")
    return d


def test_simulate_matches_the_cli(campaign):
    s = tcal.simulate(CONFIG)
    with open(campaign / "level.args") as f:
        assert s["level_args"] == f.read().strip()
    for drive, name in (("calibration", "sightings.csv"), ("verification", "verify.csv")):
        cli = read_csv(campaign / name)
        py = s[drive]
        assert py["id"] == cli["id"]
        # The CLI rounds to 6 decimals (attitude, encoders) and 9 (positions).
        for col, dec in (("ins_heading_deg", 6), ("ins_pitch_deg", 6), ("ins_roll_deg", 6),
                         ("encoder_az_deg", 6), ("encoder_el_deg", 6), ("vehicle_lat_deg", 9),
                         ("target_lon_deg", 9), ("target_h_m", 3)):
            np.testing.assert_allclose(np.round(py[col], dec), floats(cli[col]), rtol=0, atol=1e-12)
    truth = json.load(open(campaign / "truth.json"))
    np.testing.assert_allclose(s["truth"].T_i_t, np.array(truth["T_i_t"]), rtol=0, atol=1e-15)


def test_fine_equals_the_cli(campaign):
    r = tcal.fine(str(campaign / "sightings.csv"), coarse=str(campaign / "coarse.json"))
    cli = json.load(open(campaign / "fine.json"))
    np.testing.assert_allclose(r.calibration.T_i_t, np.array(cli["T_i_t"]), rtol=0, atol=1e-12)
    assert r.parameter_names == cli["covariance"]["parameters"]
    np.testing.assert_allclose(r.covariance, np.array(cli["covariance"]["matrix"]), rtol=1e-9, atol=0)
    np.testing.assert_allclose(r.correlation, np.array(cli["correlation"]["matrix"]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.calibration.angles_deg,
                               [cli["angles_deg"][k] for k in ("alpha", "beta", "gamma")],
                               rtol=0, atol=1e-12)
    # The whole file, but for the time it was made.
    mine = json.loads(r.calibration.to_json())
    for j in (mine, cli):
        del j["provenance"]["time_utc"]
    assert mine == cli
    res = read_csv(campaign / "res.csv")
    assert r.residuals["id"] == res["id"]
    for col in ("residual_az_deg", "residual_el_deg", "residual_deg"):
        np.testing.assert_allclose(r.residuals[col], floats(res[col]), rtol=0, atol=1e-9)
    assert list(r.residuals["outlier"]) == [x == "1" for x in res["outlier"]]
    assert r.converged and r.used == len(res["id"])
    assert r.termination == cli["fit"]["status"]["termination"] == "convergence"
    assert r.solver_message == cli["fit"]["status"]["message"]
    # Written by the package, the residuals CSV is the CLI's byte for byte.
    r.write_residuals(campaign / "py_res.csv")
    assert open(campaign / "py_res.csv").read() == open(campaign / "res.csv").read()


def test_fine_on_columns_equals_fine_on_the_file(campaign):
    cols = read_csv(campaign / "sightings.csv")
    numeric = {k: (v if k == "id" else [float(x) for x in v]) for k, v in cols.items()}
    a = tcal.fine(str(campaign / "sightings.csv"), terms="none", method="svd")
    b = tcal.fine(numeric, terms="none", method="svd")
    np.testing.assert_allclose(a.calibration.T_i_t, b.calibration.T_i_t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.covariance, b.covariance, rtol=1e-12, atol=0)
    # The CLI's options change the result as they do at the command line.
    c = tcal.fine(str(campaign / "sightings.csv"), method="svd", terms="none", given_noise=True,
                  sigma_heading=0.05)
    run("fine", campaign / "sightings.csv", "--method", "svd", "--terms", "none", "--given-noise",
        "--sigma-heading", "0.05", "-o", campaign / "svd.json")
    cli = json.load(open(campaign / "svd.json"))
    np.testing.assert_allclose(c.calibration.T_i_t, np.array(cli["T_i_t"]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.covariance, np.array(cli["covariance"]["matrix"]), rtol=1e-9)
    assert not np.allclose(c.covariance, a.covariance, rtol=1e-3)


def test_verify_equals_the_cli(campaign):
    cal = tcal.load_calibration(campaign / "fine.json")
    v = tcal.verify(cal, campaign / "verify.csv")
    t = read_csv(campaign / "table.csv")
    assert v["id"] == t["id"]
    for col in ("display_az_deg", "display_el_deg", "target_az_deg", "target_el_deg",
                "error_az_deg", "error_el_deg", "error_deg"):
        np.testing.assert_allclose(v[col], floats(t[col]), rtol=0, atol=1e-9)
    assert list(v["pass"]) == [x == "1" for x in t["pass"]]
    assert list(v["in_fov"]) == [x == "1" for x in t["in_fov"]]
    out = run("verify", "-c", campaign / "fine.json", campaign / "verify.csv").stdout
    assert f"RMS error {v['rms_error_deg']:.4f}°" in out
    assert ("PASS" if v["ok"] else "FAIL") in out


def test_guide_and_display_equal_the_cli_vectorised(campaign):
    cal = tcal.load_calibration(str(campaign / "fine.json"))
    g, d = read_csv(campaign / "guide.csv"), read_csv(campaign / "display.csv")
    h, p, r = (floats(g[c]) for c in ("ins_heading_deg", "ins_pitch_deg", "ins_roll_deg"))
    v = tcal.verify(cal, campaign / "verify.csv")
    az, el = cal.guide(h, p, r, v["target_az_deg"], v["target_el_deg"])
    np.testing.assert_allclose(az, floats(g["command_az_deg"]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(el, floats(g["command_el_deg"]), rtol=0, atol=1e-9)
    daz, del_ = cal.display(h, p, r, floats(d["encoder_az_deg"]), floats(d["encoder_el_deg"]))
    np.testing.assert_allclose(daz, floats(d["display_az_deg"]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(del_, floats(d["display_el_deg"]), rtol=0, atol=1e-9)
    # Independent of the CLI: the display of the guidance command is the target.
    baz, bel = cal.display(h, p, r, az, el)
    err = (baz - v["target_az_deg"] + 180) % 360 - 180
    assert np.max(np.abs(err)) < 1e-9 and np.max(np.abs(bel - v["target_el_deg"])) < 1e-9
    # Shapes broadcast as in numpy; scalars give floats.
    a2, e2 = cal.display(h.reshape(4, 5), 0.0, 0.0, 100.0, np.zeros((1, 5)))
    assert a2.shape == (4, 5) and e2.shape == (4, 5)
    s = cal.display(h[0], p[0], r[0], 100.0, 1.0)
    assert isinstance(s[0], float)


def test_guide_applies_latency_with_rates():
    cal = tcal.parse_calibration(
        '{"format":"tcal-calibration","version":1,"kind":"fine",'
        '"T_i_t":[[1,0,0],[0,1,0],[0,0,1]],"time":{"latency_s":0.05}}')
    # Attitude + rate × latency: heading 10 + 10 deg/s × 0.05 s = 10.5.
    a = cal.guide(10, 1, -2, 40, 5, rates=(10, -2, 4))
    b = cal.guide(10.5, 0.9, -1.8, 40, 5)
    assert a == pytest.approx(b, abs=1e-12)
    assert abs(cal.guide(10, 1, -2, 40, 5)[0] - a[0]) > 0.4


def test_target_equals_the_cli():
    out = run("target", "--from", "43.88,125.35,220", "--to", "43.83,125.25,200").stdout.splitlines()
    cli = [float(x) for x in out[1].split(",")]
    az, el, rg = tcal.target((43.88, 125.35, 220), (43.83, 125.25, 200))
    assert [az, el] == pytest.approx(cli[:2], abs=1e-9)
    assert rg == pytest.approx(cli[2], abs=5.1e-5)  # the CLI prints 4 decimals of metres
    # Vectorised: 10 km due east on the equator (≈ 0.0898315° of longitude).
    az, el, rg = tcal.target((0.0, 0.0, 0.0), (np.zeros(3), np.array([0.0898315] * 3), np.zeros(3)))
    assert az.shape == (3,) and np.allclose(az, 90, atol=1e-6) and np.allclose(rg, 10000, atol=1)


def test_errors_have_the_cli_messages(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format":"tcal-calibration",\n "version":1, "kind":"fine",\n "T_i_t": x}\n')
    with pytest.raises(tcal.InputError) as e:
        tcal.load_calibration(bad)
    cli = run("verify", "-c", bad, os.path.join(EXAMPLES, "campaign", "verify.csv"), expect=2)
    assert cli.stderr.strip() == f"tcal: error: {e.value}"
    assert str(e.value).startswith(f"{bad}:3:")
    sightings = tmp_path / "s.csv"
    sightings.write_text("ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,"
                         "target_az_deg,target_el_deg\n1,2,3,4,5,6,x\n")
    with pytest.raises(tcal.InputError) as e:
        tcal.fine(sightings)
    cli = run("fine", sightings, "-o", tmp_path / "f.json", expect=2)
    assert cli.stderr.strip() == f"tcal: error: {e.value}"
    one = tmp_path / "one.csv"
    one.write_text("ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,"
                   "target_az_deg,target_el_deg\n1,2,3,4,5,6,7\n")
    with pytest.raises(tcal.ModelError) as e:
        tcal.fine(one)
    cli = run("fine", one, "-o", tmp_path / "f.json", expect=2)
    assert cli.stderr.strip() == f"tcal: error: {e.value}"
    assert isinstance(e.value, tcal.Error) and isinstance(e.value, RuntimeError)
    with pytest.raises(tcal.InputError, match="terms"):
        tcal.fine(one, terms="NOPE")
    with pytest.raises(tcal.InputError, match="'b' has 1"):
        tcal.fine({"a": [1, 2], "b": [1]})


def test_docstrings():
    for f in (tcal.fine, tcal.verify, tcal.simulate, tcal.target, tcal.load_calibration,
              tcal.Calibration.guide, tcal.Calibration.display):
        assert f.__doc__ and len(f.__doc__) > 60, f
    assert "PYTHONPATH" in tcal.__doc__


def test_python_workflow_equals_the_cli(campaign, tmp_path):
    """simulate -> fine -> verify -> plot in Python, against the CLI's files."""
    fit, check = workflow.run(CONFIG, tmp_path)
    assert (tmp_path / "workflow.png").stat().st_size > 10000
    run("fine", campaign / "sightings.csv", "-o", campaign / "plain.json", "--residuals",
        campaign / "plain_res.csv")
    run("verify", "-c", campaign / "plain.json", campaign / "verify.csv", "--csv",
        campaign / "plain_table.csv")
    cli = json.load(open(campaign / "plain.json"))
    np.testing.assert_allclose(fit.calibration.T_i_t, np.array(cli["T_i_t"]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(fit.covariance, np.array(cli["covariance"]["matrix"]), rtol=1e-9)
    res = read_csv(campaign / "plain_res.csv")
    for col in ("residual_az_deg", "residual_el_deg", "residual_deg"):
        np.testing.assert_allclose(fit.residuals[col], floats(res[col]), rtol=0, atol=1e-9)
    t = read_csv(campaign / "plain_table.csv")
    for col in ("display_az_deg", "display_el_deg", "error_az_deg", "error_el_deg", "error_deg"):
        np.testing.assert_allclose(check[col], floats(t[col]), rtol=0, atol=1e-9)
    assert check["ok"] == all(x == "1" for x in t["pass"])
    # The columns as written are the CLI's CSV, number for number.
    s = tcal.simulate(CONFIG, as_written=True)
    cols = read_csv(campaign / "sightings.csv")
    assert sorted(s["calibration"]) == sorted(cols)
    for k, v in cols.items():
        if k != "id":
            assert list(s["calibration"][k]) == [float(x) for x in v], k


def test_fine_latency_and_lever_arm_options_equal_the_cli(tmp_path):
    """The drive logs' latency, estimated and fixed, as `tcal fine` finds it."""
    run("simulate", "-o", tmp_path, "--logs", "novatel", "--latency", "0.03")
    drive = tmp_path / "drive.csv"
    run("sightings", "--ins", tmp_path / "drive_ins.log", "--turntable",
        tmp_path / "drive_turntable.csv", "--rate-window", "0.1", "-o", drive)
    for flags, kw in (([], {}), (["--latency", "0.025"], {"latency": 0.025})):
        run("fine", drive, "--terms", "none", *flags, "-o", tmp_path / "cli.json")
        cli = json.load(open(tmp_path / "cli.json"))
        r = tcal.fine(str(drive), terms="none", **kw)
        assert r.calibration.latency_s == pytest.approx(cli["time"]["latency_s"], abs=1e-12)
        np.testing.assert_allclose(r.calibration.T_i_t, np.array(cli["T_i_t"]), rtol=0, atol=1e-12)
    assert cli["time"]["latency_s"] == 0.025
    # One target 23 km away: the arm is estimated, and said to be undetermined.
    r = tcal.fine(str(drive), terms="none", estimate_lever_arm=True, lever_arm=(0.5, 0, 0))
    run("fine", drive, "--terms", "none", "--estimate-lever-arm", "--lever-arm", "0.5,0,0",
        "-o", tmp_path / "cli.json")
    cli = json.load(open(tmp_path / "cli.json"))
    np.testing.assert_allclose(r.calibration.lever_arm_i_m, cli["lever_arm_i_m"], rtol=0, atol=1e-9)
    assert any("lever arm is determined only" in w for w in r.warnings)


def cli_error(*args):
    """The message of a refused command line, without 'tcal: error: '."""
    return run(*args, expect=2).stderr.splitlines()[0].removeprefix("tcal: error: ")


def test_values_the_cli_refuses_raise_value_error_with_its_message(tmp_path):
    # Issue 25: the CLI refuses these; Python returned numbers or NaN.
    ident = tmp_path / "ident.json"
    ident.write_text('{"format":"tcal-calibration","version":1,"kind":"fine",'
                     '"T_i_t":[[1,0,0],[0,1,0],[0,0,1]]}')
    cal = tcal.load_calibration(ident)
    head = "ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg\n"
    rows = {"encoder_el": ("10,1,1,20,100", cal.display, (10, 1, 1, 20, 100)),
            "pitch": ("10,100,1,20,5", cal.display, (10, 100, 1, 20, 5)),
            "heading": ("1e300,1,1,20,5", cal.display, (1e300, 1, 1, 20, 5))}
    for name, (row, f, args) in rows.items():
        csv_file = tmp_path / f"{name}.csv"
        csv_file.write_text(head + row + "\n")
        cli = cli_error("display", "-c", ident, csv_file, "-o", tmp_path / "d.csv")
        # "FILE:2:COL: column 'encoder_el_deg': 100.000000 is outside [-90, 90]"
        problem = cli.split("': ", 1)[1]
        with pytest.raises(ValueError) as e:
            f(*args)
        assert str(e.value).endswith(": " + problem), (name, str(e.value), cli)
        assert isinstance(e.value, tcal.InputError)
    # The guide's target angles are held to the same ranges.
    with pytest.raises(ValueError, match=r"target_el: 100.000000 is outside \[-90, 90\]"):
        cal.guide(10, 1, 1, 20, 100)
    # Flags: the CLI's check of the flag, the same words from Python.
    verify_csv = os.path.join(EXAMPLES, "campaign", "verify.csv")
    for kw, flag in (("refraction_k", "--refraction-k"), ("threshold", "--threshold"),
                     ("wavelength_um", "--wavelength-um")):
        cli = cli_error("verify", "-c", ident, verify_csv, flag, "nan")
        assert cli == f"{flag}: 'nan' is not finite"
        with pytest.raises(ValueError, match=f"^{kw}: nan is not finite$"):
            tcal.verify(cal, verify_csv, **{kw: math.nan})
    cli = cli_error("verify", "-c", ident, verify_csv, "--refraction-k", "2")
    assert cli == "--refraction-k: 2 is outside [-1, 1]"
    with pytest.raises(ValueError, match=r"^refraction_k: 2 is outside \[-1, 1\]$"):
        tcal.verify(cal, verify_csv, refraction_k=2)
    with pytest.raises(ValueError, match="^wavelength_um: nan is not finite$"):
        tcal.fine(os.path.join(EXAMPLES, "campaign", "sightings.csv"), wavelength_um=math.nan)
    with pytest.raises(ValueError, match="^refraction_k: nan is not finite$"):
        tcal.target((43.88, 125.35, 220), (43.83, 125.25, 200), refraction_k=math.nan)


def test_a_bad_value_gets_one_message_through_cli_config_and_python(campaign, tmp_path):
    # Issue 30: the flags and the keywords go through one check
    # (fine_setup), which says what a configuration's noise block says.
    sightings = campaign / "sightings.csv"
    config = json.load(open(os.path.join(EXAMPLES, "campaign", "config.json")))
    for flag, kw, field, bad in (("--sigma-heading", "sigma_heading", "heading_deg", -1),
                                 ("--sigma-position", "sigma_position", "position_m", 200000),
                                 ("--sigma-tracking", "sigma_tracking", "tracking_deg", 95)):
        body = f"{bad:g} is outside [0, {100000 if field == 'position_m' else 90}]"
        assert cli_error("fine", sightings, flag, bad, "-o", tmp_path / "c.json") == f"{flag}: {body}"
        assert not (tmp_path / "c.json").exists()
        with pytest.raises(ValueError, match=f"^{kw}: {re.escape(body)}$"):
            tcal.fine(str(sightings), **{kw: bad})
        with pytest.raises(ValueError, match=f"^noise: '{field}': {re.escape(body)}$"):
            tcal.fine(str(sightings), noise={field: bad})
        bad_config = dict(config, noise=dict(config["noise"], **{field: bad}))
        (tmp_path / "bad.json").write_text(json.dumps(bad_config))
        message = cli_error("simulate", "--config", tmp_path / "bad.json", "-o", tmp_path / "sim")
        assert re.fullmatch(rf".*bad\.json:\d+:\d+: '{field}': {re.escape(body)}", message), message
    # Each option's own words, the same from both faces.
    for flag, kw, bad, body in (("--latency", "latency", 11, "11 is outside [-10, 10]"),
                                ("--method", "method", "best", "expected paper, svd or ml, got 'best'"),
                                ("--format", "format", "xls", "expected csv or tpoint, got 'xls'")):
        assert cli_error("fine", sightings, flag, bad) == f"{flag}: {body}"
        with pytest.raises(ValueError, match=f"^{kw}: {re.escape(body)}$"):
            tcal.fine(str(sightings), **{kw: bad})


def test_fine_term_prior_equals_the_cli(campaign, tmp_path):
    # term_prior is --term-prior: the same posterior, the same file, the same refusals.
    r = tcal.fine(str(campaign / "sightings.csv"), terms="IE,NPAE", term_prior={"NPAE": 0.001})
    run("fine", campaign / "sightings.csv", "--terms", "IE,NPAE", "--term-prior", "NPAE=0.001",
        "-o", tmp_path / "p.json")
    cli = json.load(open(tmp_path / "p.json"))
    mine = json.loads(r.calibration.to_json())
    for j in (mine, cli):
        del j["provenance"]["time_utc"]
    assert mine == cli
    assert cli["fit"]["term_priors"]["NPAE"]["sigma_deg"] == 0.001
    for bad, message in (({"NPAE": 0}, "term_prior: the prior sigma of NPAE must be"),
                         ({"NPAE": float("nan")}, "term_prior: the prior sigma of NPAE must be"),
                         ({"XX": 1}, "term_prior: expected TERM=DEG"),
                         ({"CA": 1}, "term_prior: CA is not fitted")):
        with pytest.raises(ValueError, match=message):
            tcal.fine(str(campaign / "sightings.csv"), terms="IE,NPAE", term_prior=bad)


def _json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def test_check_and_compare_equal_the_cli(campaign):
    cal = tcal.load_calibration(campaign / "fine.json")
    d = tcal.check(cal, campaign / "verify.csv")
    cli = json.loads(run("check", "-c", campaign / "fine.json", campaign / "verify.csv", "--json",
                         expect=d["exit_status"]).stdout)
    assert d["verdict"] == cli["verdict"] and d["test"]["dof"] == cli["test"]["dof"]
    assert math.isclose(d["test"]["chi2"], cli["test"]["chi2"], rel_tol=1e-12)
    assert [p["name"] for p in d["correction"]] == [p["name"] for p in cli["correction"]]
    for a, b in zip(d["correction"], cli["correction"]):
        assert math.isclose(a["moved"], b["moved"], rel_tol=1e-9, abs_tol=1e-15), (a, b)
    c = tcal.compare(cal, cal)
    cli = json.loads(run("compare", campaign / "fine.json", campaign / "fine.json", "--json").stdout)
    assert c == cli
    assert c["test"]["chi2"] == 0 and all(p["diff"] == 0 and p["z"] in (0, None) for p in c["parameters"])


def test_monitor_equals_the_cli_fed_in_pieces(campaign):
    cal = tcal.load_calibration(campaign / "fine.json")
    cli = _json_lines(run("monitor", "-c", campaign / "fine.json", campaign / "verify.csv",
                          "--every", "5", "--window", "10").stdout)
    m = tcal.Monitor(cal, every=5, window=10)
    cols = read_csv(campaign / "verify.csv")
    n = len(cols["id"])
    events = []
    for a in range(0, n, 7):  # arrays of a few rows at a time
        events += m.feed({k: v[a:a + 7] for k, v in cols.items()})
    assert events == cli[:-1]
    assert m.summary() == cli[-1]
    assert m.count == n and m.window_size == min(n, 10) and m.threshold > 10
    # A file, and the per-sighting events on request.
    r = tcal.Monitor(cal, residuals=True).feed(campaign / "verify.csv")
    assert [e["event"] for e in r] == ["sighting"] * n
    assert all(e["normalized2"] >= 0 and e["score"] >= 0 for e in r)


def test_check_compare_monitor_bad_values_raise_value_error(campaign):
    cal = tcal.load_calibration(campaign / "fine.json")
    coarse = tcal.load_calibration(campaign / "coarse.json")
    with pytest.raises(ValueError, match="a coarse calibration has no covariance"):
        tcal.check(coarse, campaign / "verify.csv")
    with pytest.raises(ValueError, match="a coarse calibration has no covariance"):
        tcal.compare(cal, coarse)
    with pytest.raises(ValueError, match="window: 2 is outside"):
        tcal.Monitor(cal, window=2)
    with pytest.raises(ValueError, match="arl: "):
        tcal.Monitor(cal, arl=1)
    with pytest.raises(ValueError, match="k: "):
        tcal.Monitor(cal, k=-1)
    cols = read_csv(campaign / "verify.csv")
    with pytest.raises(ValueError, match="3 sightings|2 sightings; check needs at least 3"):
        tcal.check(cal, {k: v[:2] for k, v in cols.items()})
    for f in (tcal.check, tcal.compare, tcal.Monitor.feed, tcal.Monitor.summary):
        assert f.__doc__ and len(f.__doc__) > 30, f
