"""PamSensor through fmpy: the FMU state carries the noise generator and the delay line (a restored
state continues bit for bit), equal seeds give equal noise and other seeds other noise, the noise
statistics, the quantization and the delay hold at the FMU's boundary as the sensor's own tests
(fmu/model/tests/sensor.rs) check them on the math."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import fmu_file

H = 1e-4


class Sensor:
    """One PamSensor instance, initialized with `parameters` (name -> value)."""

    def __init__(self, **parameters):
        path = fmu_file("PamSensor")
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.unzipdir = extract(str(path))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier="PamSensor", instanceName="sensor")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        for name, value in parameters.items():
            if isinstance(value, int):
                self.slave.setInteger([self.vr[name]], [value])
            else:
                self.slave.setReal([self.vr[name]], [value])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self.k = 0

    def run(self, y, count: int) -> list[tuple[float, float]]:
        """(y_meas, v_est) at `count` communication points from the current one on, the input
        there being `y(t)`."""
        out = []
        for _ in range(count):
            t = self.k * H
            self.slave.setReal([self.vr["y"]], [y(t)])
            out.append(tuple(self.slave.getReal([self.vr["y_meas"], self.vr["v_est"]])))
            self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            self.k += 1
        return out

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)


def stroke(t: float) -> float:
    """The paper's reference as the true position."""
    return 0.0125 - 0.0125 * math.cos(math.pi * t / 2)


def test_a_restored_state_continues_bit_for_bit_noise_and_delay_included():
    sensor = Sensor(noise_sd=2e-6, delay=3e-4, seed=9)
    try:
        sensor.run(stroke, 200)
        k = sensor.k
        blob = sensor.slave.serializeFMUstate(sensor.slave.getFMUstate())
        first = sensor.run(stroke, 300)
        sensor.slave.setFMUstate(sensor.slave.deSerializeFMUstate(blob))
        sensor.k = k
        second = sensor.run(stroke, 300)
        assert first == second
        assert len({v for _, v in first}) > 100, "the noise and the filter change the outputs"
    finally:
        sensor.close()


def test_equal_seeds_give_equal_noise_and_other_seeds_other_noise():
    runs = []
    for seed in (4, 4, 5):
        sensor = Sensor(noise_sd=1e-5, resolution=0.0, seed=seed)
        try:
            runs.append([y for y, _ in sensor.run(lambda t: 0.0, 500)])
        finally:
            sensor.close()
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]
    assert sum(a == b for a, b in zip(runs[0], runs[2])) == 0, "independent streams never agree"


def test_noise_mean_and_standard_deviation_within_three_standard_errors(report):
    # 10^5 samples: the standard error of the mean is sd / sqrt(n), that of the standard
    # deviation sd / sqrt(2 (n - 1)) for normal noise.
    n, sd = 100_000, 1e-5
    sensor = Sensor(noise_sd=sd, resolution=0.0, seed=21)
    try:
        noise = np.array([y for y, _ in sensor.run(lambda t: 0.0, n)])
    finally:
        sensor.close()
    mean, std = noise.mean(), noise.std(ddof=1)
    assert abs(mean) <= 3 * sd / math.sqrt(n), mean
    assert abs(std - sd) <= 3 * sd / math.sqrt(2 * (n - 1)), std
    report("PamSensor noise through fmpy (1e5 samples, sd 1e-5 m)",
           f"mean {mean:.2e} m, sd {std:.4e} m")


def rust_round(x: float) -> float:
    """f64::round: half away from zero (Python's round() rounds half to even)."""
    return math.copysign(math.floor(abs(x) + 0.5), x)


def test_quantization_and_delay_are_exact_to_the_step():
    # 5 communication steps of delay, a 10 µm step: y_meas(t_k) = 10 µm round(y(t_(k-5)) / 10 µm),
    # the position at rest at the start before the first five samples.
    step, lag = 1e-5, 5
    sensor = Sensor(resolution=step, delay=lag * H)
    try:
        out = sensor.run(stroke, 2000)
    finally:
        sensor.close()
    for k, (y_meas, _) in enumerate(out):
        delayed = stroke(max(k - lag, 0) * H)
        assert y_meas == rust_round(delayed / step) * step, k
        assert abs(y_meas - delayed) <= step / 2 * (1 + 1e-12), k


def test_the_encoder_defaults_are_documented_in_the_description():
    md = read_model_description(str(fmu_file("PamSensor")))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    # SensorParams::ENCODER: 1 µm, no noise, seed 1, no delay, a second-order 50 Hz filter.
    assert {k: float(v) for k, v in start.items()} == {
        "resolution": 1e-6, "noise_sd": 0.0, "seed": 1.0, "delay": 0.0, "cutoff": 50.0, "order": 2.0}
    with pytest.raises(Exception):
        Sensor(cutoff=0.0)
