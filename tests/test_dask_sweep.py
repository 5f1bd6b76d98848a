"""examples/dask_sweep.py on a LocalCluster of two worker processes gives pamsim's results.

A small sweep (5 samples x PID, TS and NDOTS, 0.3 s loops, metric from 0.1 s; seed 7 draws once
a load the plant refuses) runs twice: with ``pamsim sweep`` and with the Dask example on pamsim's
draws (``--draws-only``). Reference: pamsim's CSV. Bound: 1e-12 m on the max and RMS errors
(two masters running the same FMUs with the same step order differ only in the last bits
of the accumulated metric); the command's total variation to 1e-9 relative; the same runs fail. Each worker
unpacks every FMU once and reuses its instances (fmi2Reset) from loop to loop.
"""

from __future__ import annotations

import csv
import importlib.util
import pathlib
import subprocess
import sys

import pytest
from distributed import Client, LocalCluster

from closed_loop import CONTROLLERS
from conftest import REPO

PAMSIM = REPO / "target" / "release" / "pamsim"
#: Equality bound between pamsim and the Dask example [m]: the same FMUs stepped in the same order
#: agree bit for bit; 1e-12 m leaves room for summing the RMS in another order.
SAME_ERROR = 1e-12


def _example():
    spec = importlib.util.spec_from_file_location("dask_sweep", REPO / "examples" / "dask_sweep.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["dask_sweep"] = module
    spec.loader.exec_module(module)
    return module


def _read(path: pathlib.Path) -> dict[tuple[int, str], dict[str, str]]:
    with open(path, newline="") as f:
        return {(int(r["sample"]), r["controller"]): r for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory: pytest.TempPathFactory, fmu_dir: pathlib.Path) -> pathlib.Path:
    if not PAMSIM.is_file():
        pytest.fail(f"{PAMSIM} is missing: cargo build --release -p pamsim", pytrace=False)
    folder = tmp_path_factory.mktemp("dask_sweep")
    scenario = (REPO / "examples" / "paper.toml").read_text()
    scenario = scenario.replace("../target/fmu", str(fmu_dir)).replace("from = 0.5", "from = 0.1")
    (folder / "loop.toml").write_text(scenario)
    controllers = ", ".join(f'"{fmu_dir / c}.fmu"' for c in CONTROLLERS)
    path = folder / "sweep.toml"
    path.write_text(f"""
scenario = "loop.toml"
samples = 5
seed = 7
stop = 0.3
controllers = [{controllers}]
[parameters]
"plant.load" = {{ list = [0.0, 2.5, -1.0] }}
"plant.F0" = {{ uniform = [0.8, 1.2], relative = true }}
"plant.K20" = {{ normal = [1.0, 0.05], relative = true }}
"plant.damping_rule" = {{ list = [0, 1] }}
""")
    return path


def test_the_dask_example_gives_pamsims_results(sweep_file: pathlib.Path, report) -> None:
    folder = sweep_file.parent
    pamsim_csv, draws_csv, dask_csv = (folder / n for n in ("pamsim.csv", "draws.csv", "dask.csv"))
    subprocess.run([str(PAMSIM), "--log", "off", "sweep", str(sweep_file), "--threads", "2",
                    "--out", str(pamsim_csv), "--out-dir", str(folder), "--no-figures"],
                   check=True, capture_output=True)
    subprocess.run([str(PAMSIM), "sweep", str(sweep_file), "--draws-only", "--out", str(draws_csv)],
                   check=True, capture_output=True)

    example = _example()
    sweep = example.load_sweep(sweep_file)
    plans = example.read_draws(draws_csv, sweep)
    assert len(plans) == 5 * len(CONTROLLERS)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        rows = example.run_on_cluster(client, sweep, plans)
        counters = client.run(example.worker_counters)
    example.write_rows(dask_csv, sweep["parameters"], rows)

    ours, theirs = _read(pamsim_csv), _read(dask_csv)
    assert ours.keys() == theirs.keys()
    failed = [k for k, r in ours.items() if r["failed"] == "1"]
    assert len(failed) == len(CONTROLLERS), "seed 7 draws the negative load once"
    worst = 0.0
    for key, p in ours.items():
        d = theirs[key]
        assert d["failed"] == p["failed"], f"{key}: {d['message']} / {p['message']}"
        for name in sweep["parameters"]:
            assert float(d[name]) == float(p[name]), f"{key} {name}: the same draws"
        if p["failed"] == "1":
            assert "load" in d["message"], d["message"]
            continue
        for name in ("max_error", "rms_error"):
            diff = abs(float(d[name]) - float(p[name]))
            worst = max(worst, diff)
            assert diff <= SAME_ERROR, f"{key} {name}: {d[name]} vs {p[name]}"
        for name in ("command_tv", "command_tv_rate", "command_tv_peak"):
            assert float(d[name]) == pytest.approx(float(p[name]), rel=1e-9, abs=0.0), (key, name)
        assert d["chattered"] == p["chattered"], key
        assert 0.0 < float(p["max_error"]) < 5e-3, f"{key}: the loop tracks"
    report("dask example vs pamsim sweep, max |error difference|", f"{worst:.1e} m")

    assert len(counters) == 2, "two workers"
    assert sum(c["loops"] for c in counters.values()) == len(plans)
    for address, c in counters.items():
        assert c["loads"] == len(sweep["files"]), f"{address} unpacks each FMU once: {c}"
    # A worker instantiates the three components of a controller at its first loop and after a
    # failed one; every other loop resets them. 2 workers x 3 controllers + 3 failed loops = 9
    # fresh starts at most, so 6 of the 15 loops at least run on reset instances.
    instantiations = sum(c["instantiations"] for c in counters.values())
    resets = sum(c["resets"] for c in counters.values())
    assert instantiations <= 3 * (2 * len(CONTROLLERS) + len(failed)), counters
    assert resets + instantiations == 3 * len(plans), "every loop starts its three components"
    assert resets >= 3 * (len(plans) - 2 * len(CONTROLLERS) - len(failed)), counters
    report("dask example: instances reused (fmi2Reset) / instantiated",
           f"{resets} / {instantiations} over {len(plans)} loops on 2 workers")
