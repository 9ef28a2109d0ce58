"""The Python package against the command line and against itself.

Run by CTest (tests/python/run.sh: POLMC_LIBRARY names the build's
libpolmc.so, POLMC_CLI its polmc).  Fixed seeds; every comparison is exact
(the same library computes both sides) except the arrays against the
command's JSON, which prints 15-16 significant digits."""

import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import polmc

CLI = os.environ.get("POLMC_CLI", "polmc")
VALUES = ["E_pol", "E_sca", "delta", "E_direct", "E_images", "E_diffuse", "S_Q", "S_U", "S_V"]
JSON_KEY = {"delta": "rel_diff"}   # the JSON's name of Δ


def cli_json(tmp_path, *args):
    out = tmp_path / "cli.json"
    subprocess.run([CLI, "run", *args, "--quiet", "--json", str(out)], check=True,
                   stderr=subprocess.DEVNULL)
    return json.loads(out.read_text())


def cli_error(*args):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    assert p.returncode != 0
    line = p.stderr.strip().splitlines()[0]
    assert line.startswith("polmc: ")
    return line[len("polmc: "):]


@pytest.mark.parametrize("engine", ["opencl", "reference"])
def test_paper_room_bitwise_as_the_cli(tmp_path, engine):
    n = 3000 if engine == "opencl" else 1000
    doc = cli_json(tmp_path, "--engine", engine, "--photons", str(n), "--seed", "5",
                   "--set", "materials.paper.specular_fraction=0.3")
    s = polmc.Scene.default().set("materials.paper.specular_fraction", 0.3)
    r = polmc.run(s, photons=n, seed=5, engine=engine, progress=False)
    assert r.summary["photons"] == n and not r.partial
    assert r.detectors.names == [d["name"] for d in doc["detectors"]]
    # the arrays are the numbers the JSON prints (to its 15-16 digits)
    for k in VALUES:
        j = JSON_KEY.get(k, k)
        for suffix in ("", "_se"):
            cli = np.array([d[j + suffix] if d[j + suffix] is not None else np.nan
                            for d in doc["detectors"]], dtype=float)
            np.testing.assert_allclose(getattr(r.detectors, k + suffix), cli, rtol=1e-15, atol=0,
                                       err_msg=k + suffix)
    # and the whole document is the command's, number for number, but for the clock
    mine = json.loads(r.to_json())
    for d in (mine, doc):
        for k in ("seconds", "setup_seconds", "histories_per_second", "figure_of_merit"):
            d.pop(k, None)
        for det in d["detectors"]:
            det.pop("figure_of_merit", None)
            det.get("checks", {}).get("E_pol", {}).pop("fom", None)
    assert mine["detectors"] == doc["detectors"]
    assert mine["faces"] == doc["faces"]
    faces = {f["name"]: f for f in doc["faces"]}
    for i, name in enumerate(r.faces.names):
        assert r.faces.E_avg_pol[i] == pytest.approx(faces[name]["E_avg"], rel=1e-15)


def test_scene_errors_are_the_clis(tmp_path):
    s = polmc.Scene.default()
    with pytest.raises(polmc.SceneError) as e:
        s.set("materials.paper.specular_fractio", 0.3)
    assert str(e.value) == cli_error("run", "--set", "materials.paper.specular_fractio=0.3")
    assert e.value.path == "materials.paper.specular_fractio"
    assert isinstance(e.value, ValueError)
    # a bad value is refused when the scene is used, as by the command
    s.set("materials.paper.ior", 0.5)
    with pytest.raises(polmc.SceneError) as e:
        polmc.run(s, photons=10, progress=False)
    assert str(e.value) == cli_error("run", "--photons", "10", "--set", "materials.paper.ior=0.5")
    assert e.value.path == "materials.paper.ior"
    with pytest.raises(polmc.SceneError) as e:
        s.validate()
    # a scene file, and a dict
    bad = tmp_path / "bad.json"
    bad.write_text('{"room": 1}')
    with pytest.raises(polmc.SceneError) as e:
        polmc.Scene.from_dict({"room": 1})
    assert str(e.value).split(": ", 1)[1] == cli_error("run", str(bad)).split(": ", 1)[1]
    with pytest.raises(polmc.SceneError) as e:
        polmc.Scene.from_file(tmp_path / "missing.json")
    assert "missing.json" in str(e.value)


def test_option_errors_are_the_clis():
    """Each bad option says what the command says of its --option (the
    keyword's name for the option's)."""
    s = polmc.Scene.default()
    cases = [({"photons": -5}, ["--photons", "-5"]), ({"photons": 0}, ["--photons", "0"]),
             ({"photons": 10 ** 20}, ["--photons", "100000000000000000000"]),
             ({"engine": "cuda"}, ["--engine", "cuda"]), ({"precision": "half"}, ["--precision", "half"]),
             ({"target_rse": -1}, ["--target-rse", "-1"]), ({"time_limit": -2}, ["--time-limit", "-2"]),
             ({"target_delta_se": -1}, ["--target-delta-se", "-1"])]
    for kw, args in cases:
        with pytest.raises(polmc.OptionError) as e:
            polmc.run(s, progress=False, **({"photons": 10} if "photons" not in kw else {}), **kw)
        name = next(iter(kw))
        want = cli_error("run", "--quiet", *args).replace(args[0], name, 1)
        want = want.replace("--target-rse", "target_rse").replace("--time-limit", "time_limit")
        assert str(e.value) == want, (kw, str(e.value), want)
        assert isinstance(e.value, ValueError)
    for kw in [{"photons": 1.5}, {"seed": -1}, {"time_limit": float("nan")}]:
        with pytest.raises(polmc.OptionError) as e:
            polmc.run(s, progress=False, **kw)
        assert str(e.value).startswith(next(iter(kw)) + ": ")
    with pytest.raises(polmc.OptionError):
        polmc.run({"room": {}}, photons=10)


def test_two_threads_as_one_after_the_other():
    s = polmc.Scene.default()
    seeds = [11, 12]
    alone = [polmc.run(s, photons=4000, seed=k, progress=False).detectors.E_pol for k in seeds]
    got = {}

    def go(k):
        got[k] = polmc.run(s, photons=4000, seed=k, progress=False).detectors.E_pol

    ts = [threading.Thread(target=go, args=(k,)) for k in seeds]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for k, a in zip(seeds, alone):
        np.testing.assert_array_equal(got[k], a)


def test_interrupted_run_returns_partial_result():
    s = polmc.Scene.default()
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.time()
    r = polmc.run(s, photons=10 ** 12, engine="reference", progress=False)
    timer.join()
    assert r.partial and r.summary["stop_reason"] == "interrupted"
    assert 0 < r.summary["photons"] < 10 ** 12 and time.time() - t0 < 60
    assert np.all(np.isfinite(r.detectors.E_pol))
    # the interpreter goes on: another run, whole
    r2 = polmc.run(s, photons=1000, progress=False)
    assert not r2.partial and r2.summary["photons"] == 1000


def test_grid_arrays_in_the_planes_axes():
    d = polmc.Scene.default().to_dict()
    d.pop("detectors", None)
    d["grids"] = [{"name": "g", "plane": {"axis": "z", "offset": 0}, "count": [5, 3]},
                  {"name": "w", "plane": {"axis": "x", "offset": 0.3}, "count": [2, 4]}]
    r = polmc.run(polmc.Scene.from_dict(d), photons=2000, seed=3, progress=False)
    g = r.grids["g"]
    assert g.E_pol.shape == (3, 5) and g.u.shape == (5,) and g.v.shape == (3,)
    assert (g.axis, g.u_axis, g.v_axis) == (2, 0, 1)
    det = r.detectors
    for j in range(3):
        for i in range(5):
            k = det.index("g[%d,%d]" % (i, j))
            assert g.E_pol[j, i] == det.E_pol[k] and g.delta_se[j, i] == det.delta_se[k]
            assert det.position[k][0] == pytest.approx(g.u[i]) and det.position[k][1] == pytest.approx(g.v[j])
    # the coordinates: cell centres of the floor, x along u, y along v
    np.testing.assert_allclose(g.u, (np.arange(5) + 0.5) / 5)
    np.testing.assert_allclose(g.v, (np.arange(3) + 0.5) / 3)
    # light falls off toward the walls along x (u): the middle column is brighter
    assert g.E_pol[1, 2] > g.E_pol[1, 0] and g.E_pol[1, 2] > g.E_pol[1, 4]
    w = r.grids["w"]
    assert w.E_pol.shape == (4, 2) and (w.u_axis, w.v_axis) == (1, 2) and w.offset == 0.3
    assert np.isfinite(g.E_avg) and g.E_avg_se > 0


def test_scene_round_trip_and_check():
    s = polmc.Scene.default()
    d = s.to_dict()
    assert d["materials"]["paper"]["specular_fraction"] == 0.6
    assert polmc.Scene.from_dict(d).to_dict() == d
    rep = polmc.check(s, photons=2000)
    assert rep.agree and len(rep.detectors) == 9 and "agree" in rep.text


def test_progress_through_tqdm_when_installed(monkeypatch):
    """progress=True drives a tqdm bar (a stand-in module here: the test must
    not depend on tqdm being installed) up to the histories traced; without
    tqdm the run is silent."""
    import sys
    import types
    seen = {"n": [], "closed": False}

    class Bar:
        def __init__(self, **kw):
            self.total, self.n = None, 0

        def refresh(self):
            seen["n"].append(self.n)

        def close(self):
            seen["closed"] = True

    monkeypatch.setitem(sys.modules, "tqdm", types.SimpleNamespace(tqdm=Bar))
    r = polmc.run(polmc.Scene.default(), photons=20000, seed=2, progress=True)
    assert seen["closed"] and seen["n"] and seen["n"][-1] == r.summary["photons"] == 20000
    assert seen["n"] == sorted(seen["n"])
    monkeypatch.setitem(sys.modules, "tqdm", None)   # import tqdm fails: silent
    assert not polmc.run(polmc.Scene.default(), photons=1000, progress=True).partial
