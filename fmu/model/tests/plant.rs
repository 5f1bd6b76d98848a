//! Behaviour of the plant against closed-form references: holding pressures (docs/paper-reading.md), the
//! constant-pressure motion (modal solutions written here), the pressure lag, saturation, the
//! switch-model numbering, both damping rules, and robustness.

mod common;

use common::{Rk4Plant, aggressive_profile};
use pam_model::{DampingRule, Plant, PlantParams, PlantState};

fn plant_at(prm: PlantParams, y: f64, v: f64, p: f64) -> Plant {
    let mut plant = Plant::new(prm, y, v);
    plant.set_state(PlantState {
        y,
        v,
        p,
        inflating: v >= 0.0,
    });
    plant
}

/// Runs `n` steps of `h` with the command and force held.
fn run(plant: &mut Plant, p_cmd: f64, h: f64, n: usize) {
    for _ in 0..n {
        plant.step(p_cmd, 0.0, h);
    }
}

#[test]
fn holding_pressures_match_the_paper_reading() {
    let prm = PlantParams::default();
    // docs/paper-reading.md, "Plant", initial state: 30 304.29 Pa at y = 0 and 177 023.05 Pa at 25 mm, M = 1 kg.
    assert!((prm.holding_pressure(0.0) - 30_304.29).abs() < 0.01);
    assert!((prm.holding_pressure(0.025) - 177_023.05).abs() < 0.01);
    assert_eq!(Plant::new(prm, 0.025, 0.0).p(), prm.holding_pressure(0.025));
}

#[test]
fn holding_pressure_takes_the_high_branch_above_p0() {
    let prm = PlantParams::default();
    let y = 0.2;
    let low = (prm.k20 * y - prm.f0 + prm.g) / (prm.f1 - prm.k21 * y);
    assert!(
        low > prm.p0,
        "y = 0.2 m needs more than p0 on the low branch"
    );
    let p = prm.holding_pressure(y);
    assert!(p > prm.p0);
    // Static balance on the high branch, to rounding.
    let residual = (prm.k10 + prm.k11 * p) * y - (prm.f0 + prm.f1 * p - prm.mass() * prm.g);
    assert!(residual.abs() < 1e-9, "{residual}");
    // Beyond p_max the plant starts saturated.
    assert_eq!(Plant::new(prm, y, 0.0).p(), prm.p_max);
}

#[test]
fn static_equilibrium_stays_put() {
    for m0 in [1.0, 3.5, 0.05] {
        for tau_p in [0.0, 0.03] {
            for y0 in [0.0, 0.025] {
                let prm = PlantParams {
                    m0,
                    tau_p,
                    ..PlantParams::default()
                };
                let p_hold = prm.holding_pressure(y0);
                for (h, n) in [(1e-2, 100), (1e-5, 1000)] {
                    let mut plant = Plant::new(prm, y0, 0.0);
                    run(&mut plant, p_hold, h, n);
                    // Rounding of the equilibrium y_eq = F/K is ~1e-17 m.
                    assert!(
                        (plant.y() - y0).abs() < 1e-15,
                        "{m0} {tau_p} {y0} {h}: {}",
                        plant.y()
                    );
                    assert!(plant.v().abs() < 1e-13);
                    assert_eq!(plant.p(), p_hold);
                }
            }
        }
    }
}

/// Overdamped modal solution of `M y'' + B y' + K y = F` from `(y0, v0)`:
/// `y = y_eq + c1 e^(l1 t) + c2 e^(l2 t)`. Returns `(y(t), v(t))`.
fn modal(m: f64, b: f64, k: f64, force: f64, y0: f64, v0: f64, t: f64) -> (f64, f64) {
    let root = (b * b - 4.0 * m * k).sqrt();
    let l2 = (-b - root) / (2.0 * m);
    let l1 = k / (m * l2); // Vieta: l1 l2 = k / m
    let z0 = y0 - force / k;
    let c1 = (v0 - l2 * z0) / (l1 - l2);
    let c2 = z0 - c1;
    let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
    (force / k + c1 * e1 + c2 * e2, l1 * c1 * e1 + l2 * c2 * e2)
}

#[test]
fn constant_pressure_step_matches_modal_solution() {
    // From rest at 0 under 200 kPa held: overdamped rise on the inflation branch, no reversal.
    let prm = PlantParams::default();
    let p = 200e3;
    let (k, b, force) = (
        prm.k20 + prm.k21 * p,
        prm.b10 + prm.b11 * p,
        prm.f0 + prm.f1 * p - prm.g,
    );
    for (h, n) in [(1e-5, 100), (1e-3, 7), (1e-2, 30), (0.3, 1)] {
        let mut plant = Plant::new(prm, 0.0, 0.0);
        run(&mut plant, p, h, n);
        let (y, v) = modal(1.0, b, k, force, 0.0, 0.0, h * n as f64);
        // Relative agreement ~1e-13: the test's own l1 loses ~3 digits to cancellation.
        assert!(
            (plant.y() - y).abs() < 1e-14,
            "h = {h}: {} vs {y}",
            plant.y()
        );
        assert!(
            (plant.v() - v).abs() < 1e-12,
            "h = {h}: {} vs {v}",
            plant.v()
        );
        assert_eq!(plant.subsystem(), 2);
    }
}

#[test]
fn velocity_reversal_matches_piecewise_modal_solution() {
    // Falling at 0.2 m/s from 30 mm under 200 kPa: deflation until v = 0, then inflation.
    let prm = PlantParams::default();
    let p = 200e3;
    let (k, force) = (prm.k20 + prm.k21 * p, prm.f0 + prm.f1 * p - prm.g);
    let (b_up, b_down) = (prm.b10 + prm.b11 * p, prm.b20 + prm.b21 * p);
    let (y0, v0) = (0.03, -0.2);
    // Reversal time of the deflation phase from its modal form: l1 c1 e^(l1 t) = -l2 c2 e^(l2 t).
    let root = (b_down * b_down - 4.0 * k).sqrt();
    let l2 = (-b_down - root) / 2.0;
    let l1 = k / l2;
    let z0 = y0 - force / k;
    let c1 = (v0 - l2 * z0) / (l1 - l2);
    let c2 = z0 - c1;
    let t_rev = (-(l2 * c2) / (l1 * c1)).ln() / (l1 - l2);
    assert!(t_rev > 0.0 && t_rev < 1e-3);
    let (y_rev, _) = modal(1.0, b_down, k, force, y0, v0, t_rev);
    let expected = |t: f64| {
        if t <= t_rev {
            modal(1.0, b_down, k, force, y0, v0, t).0
        } else {
            modal(1.0, b_up, k, force, y_rev, 0.0, t - t_rev).0
        }
    };
    for (h, n) in [(1e-2, 1), (1e-3, 10), (1e-5, 1000), (7e-4, 3)] {
        let mut plant = plant_at(prm, y0, v0, p);
        run(&mut plant, p, h, n);
        let t = h * n as f64;
        // Both sides are closed forms of the same motion: agreement to rounding of y ~ 3 cm.
        assert!(
            (plant.y() - expected(t)).abs() < 1e-14,
            "h = {h}: {} vs {}",
            plant.y(),
            expected(t)
        );
        assert!(plant.v() > 0.0);
        assert_eq!(plant.subsystem(), 2);
    }
}

#[test]
fn underdamped_plant_reverses_many_times_in_one_step() {
    // Light damping (B = 20 N s/m inflating, 60 deflating), M = 1 kg: from rest each half swing
    // lasts pi/omega and ends at rest, shrunk by e^(-pi b / (2 omega)) (b = B/M).
    let prm = PlantParams {
        b10: 20.0,
        b11: 0.0,
        b20: 60.0,
        b21: 0.0,
        ..PlantParams::default()
    };
    assert!(prm.validate().is_ok());
    let p = 100e3;
    let k = prm.k20 + prm.k21 * p;
    let y_eq = (prm.f0 + prm.f1 * p - prm.g) / k;
    let y0 = y_eq - 0.01;
    let exact = |t_end: f64| {
        let (mut t, mut z) = (0.0, y0 - y_eq);
        loop {
            // Below the equilibrium it accelerates upward: inflation.
            let b = if z < 0.0 { prm.b10 } else { prm.b20 };
            let (a, omega) = (0.5 * b, (k - 0.25 * b * b).sqrt());
            let half = core::f64::consts::PI / omega;
            if t + half > t_end {
                let s = t_end - t;
                return y_eq
                    + z * (-a * s).exp() * ((omega * s).cos() + a / omega * (omega * s).sin());
            }
            z *= -(-a * half).exp();
            t += half;
        }
    };
    // Period ~24 ms: a 50 ms step holds four reversals.
    for (h, n) in [(0.05, 2), (1e-2, 10), (1e-4, 1000)] {
        let mut plant = plant_at(prm, y0, 0.0, p);
        run(&mut plant, p, h, n);
        let y = exact(h * n as f64);
        // Rounding only, over ~8 half swings of a 1 cm amplitude.
        assert!(
            (plant.y() - y).abs() < 1e-13,
            "h = {h}: {} vs {y}",
            plant.y()
        );
    }
}

/// One 1e-2 s step against 1000 steps of 1e-5 s with the same held command, across a p0 crossing
/// and a velocity reversal. Exact for tau_p = 0 (rounding only); with the lag the Magnus sub-steps
/// differ, each good to ~1e-11 m.
#[test]
fn one_long_step_equals_many_short_ones() {
    for (tau_p, p_start, p_cmd, bound) in [(0.0, 100e3, 400e3, 1e-14), (0.03, 300e3, 400e3, 1e-11)]
    {
        let prm = PlantParams {
            tau_p,
            ..PlantParams::default()
        };
        let (y0, v0) = (0.03, -0.2);
        let mut long = plant_at(prm, y0, v0, p_start);
        let mut short = long.clone();
        long.step(p_cmd, 0.0, 1e-2);
        let mut reversed = false;
        for _ in 0..1000 {
            let v = short.v();
            short.step(p_cmd, 0.0, 1e-5);
            reversed |= v < 0.0 && short.v() >= 0.0;
        }
        assert!(reversed, "the velocity must reverse inside the step");
        assert!(
            long.p() > prm.p0 && p_start < prm.p0,
            "p must cross p0 inside the step"
        );
        let diff = (long.y() - short.y()).abs();
        println!("tau_p = {tau_p}: |y_long - y_short| = {diff:.3e} m");
        assert!(diff < bound, "tau_p = {tau_p}: {diff:e}");
        assert!((long.p() - short.p()).abs() < 1e-8);
    }
}

#[test]
fn pressure_lag_follows_its_exact_solution() {
    let prm = PlantParams {
        tau_p: 0.03,
        ..PlantParams::default()
    };
    let (p_start, p_cmd) = (30e3, 400e3);
    for (h, n) in [(1e-4, 1500), (1e-2, 15), (0.15, 1)] {
        let mut plant = plant_at(prm, 0.0, 0.0, p_start);
        for i in 1..=n {
            plant.step(p_cmd, 0.0, h);
            let exact = p_cmd + (p_start - p_cmd) * (-(i as f64) * h / prm.tau_p).exp();
            // Chained exponentials: rounding grows by ~1e-16 relative per step.
            assert!(
                (plant.p() - exact).abs() < 1e-7,
                "h = {h}, step {i}: {} vs {exact}",
                plant.p()
            );
        }
    }
}

#[test]
fn command_is_saturated() {
    let prm = PlantParams {
        p_min: 10e3,
        p_max: 500e3,
        ..PlantParams::default()
    };
    let mut plant = Plant::new(prm, 0.0, 0.0);
    plant.step(1e9, 0.0, 1e-4);
    assert_eq!(plant.p(), 500e3);
    plant.step(-1e5, 0.0, 1e-4);
    assert_eq!(plant.p(), 10e3);
    plant.step(f64::NAN, 0.0, 1e-4);
    assert_eq!(plant.p(), 10e3);
    // With the lag the pressure approaches the limit and never passes it.
    let mut lagged = Plant::new(PlantParams { tau_p: 0.03, ..prm }, 0.0, 0.0);
    for _ in 0..2000 {
        lagged.step(1e9, 0.0, 1e-3);
        assert!(lagged.p() <= 500e3);
    }
    assert!((lagged.p() - 500e3).abs() < 1e-6);
}

#[test]
fn subsystems_are_numbered_as_in_the_switch_model() {
    let prm = PlantParams::default();
    // 1: p > p0, contracting. 2: p <= p0, contracting.
    let mut plant = Plant::new(prm, 0.0, 0.0);
    plant.step(400e3, 0.0, 1e-3);
    assert!(plant.v() > 0.0);
    assert_eq!(plant.subsystem(), 1);
    let mut plant = Plant::new(prm, 0.0, 0.0);
    plant.step(200e3, 0.0, 1e-3);
    assert_eq!(plant.subsystem(), 2);
    // 3: p > p0 but too little to hold 0.1 m: lengthening.
    let mut plant = plant_at(prm, 0.1, 0.0, 330e3);
    plant.step(330e3, 0.0, 1e-3);
    assert!(plant.v() < 0.0);
    assert_eq!(plant.subsystem(), 3);
    // 4: vented from 20 mm. p = p0 exactly belongs to the low branch (eq 7).
    let mut plant = Plant::new(prm, 0.02, 0.0);
    plant.step(0.0, 0.0, 1e-3);
    assert_eq!(plant.subsystem(), 4);
    let mut plant = Plant::new(prm, 0.02, 0.0);
    plant.step(prm.p0, 0.0, 1e-3);
    assert_eq!(plant.subsystem(), 2);
}

#[test]
fn pressure_rate_rule_follows_dp_dt() {
    let prm = PlantParams {
        damping_rule: DampingRule::PressureRate,
        ..PlantParams::default()
    };
    // Falling fast while the pressure rises: inflation branch nonetheless.
    let mut plant = plant_at(prm, 0.03, -0.2, 100e3);
    plant.step(150e3, 0.0, 1e-4);
    assert!(plant.v() < 0.0);
    assert!(plant.state().inflating);
    // Steady pressure keeps the branch; a falling one switches to deflation.
    plant.step(150e3, 0.0, 1e-4);
    assert!(plant.state().inflating);
    plant.step(140e3, 0.0, 1e-4);
    assert!(!plant.state().inflating);
    plant.step(140e3, 0.0, 1e-4);
    assert!(!plant.state().inflating);
    // With a lag dp/dt keeps the sign of p_cmd - p for the whole step.
    let lagged = PlantParams { tau_p: 0.03, ..prm };
    let mut plant = plant_at(lagged, 0.03, 0.0, 100e3);
    plant.step(50e3, 0.0, 1e-3);
    assert!(!plant.state().inflating && plant.p() > 50e3);
    plant.step(plant.p() + 1.0, 0.0, 1e-3);
    assert!(plant.state().inflating);
}

#[test]
fn the_two_rules_differ_only_in_the_damping_branch() {
    // Same start, same commands: moving down under a rising pressure the rules pick different B.
    let velocity = PlantParams::default();
    let rate = PlantParams {
        damping_rule: DampingRule::PressureRate,
        ..velocity
    };
    let mut a = plant_at(velocity, 0.03, -0.2, 100e3);
    let mut b = plant_at(rate, 0.03, -0.2, 100e3);
    a.step(150e3, 0.0, 1e-4);
    b.step(150e3, 0.0, 1e-4);
    assert!(!a.state().inflating && b.state().inflating);
    // Deflation damping (B20 ~ 15 kN s/m) brakes the fall harder than inflation's (~11.6 kN s/m).
    assert!(a.v() > b.v());
}

#[test]
fn tiny_mass_stays_stable_and_accurate() {
    // 0.05 kg: B/M up to 5e5 1/s, where explicit schemes need steps below ~5e-6 s (docs/paper-reading.md).
    for tau_p in [0.0, 0.03] {
        let prm = PlantParams {
            m0: 0.05,
            tau_p,
            ..PlantParams::default()
        };
        let mut plant = Plant::new(prm, 0.0, 0.0);
        // RK4 at 2e-7 s: B/M dt <= 0.1, well inside its stability region, local error ~1e-7 relative.
        let mut reference = Rk4Plant::new(prm, 0.0, 0.0, plant.p(), 2e-7);
        let h = 1e-2;
        let mut worst = 0.0_f64;
        for i in 0..200 {
            let u = aggressive_profile(i as f64 * h);
            plant.step(u, 0.0, h);
            reference.step(u, 0.0, h);
            assert!(plant.y().is_finite() && plant.y().abs() < 0.2);
            worst = worst.max((plant.y() - reference.y).abs());
        }
        println!("0.05 kg, tau_p = {tau_p}: max |dy| = {worst:.3e} m");
        assert!(worst < 1e-10, "tau_p = {tau_p}: {worst:e}");
    }
}

#[test]
fn external_force_adds_to_the_muscle_force() {
    // Both rise from rest on the inflation branch, so by superposition their difference is the
    // response of the same linear system to F_ext alone, from rest.
    let prm = PlantParams::default();
    let p = 150e3;
    let (k, b) = (prm.k20 + prm.k21 * p, prm.b10 + prm.b11 * p);
    let mut free = Plant::new(prm, 0.0, 0.0);
    let mut pushed = Plant::new(prm, 0.0, 0.0);
    for i in 1..=100 {
        free.step(p, 0.0, 1e-2);
        pushed.step(p, 50.0, 1e-2);
        let (dy, _) = modal(1.0, b, k, 50.0, 0.0, 0.0, i as f64 * 1e-2);
        assert!((pushed.y() - free.y() - dy).abs() < 1e-15, "step {i}");
    }
}

#[test]
fn restoring_a_state_reproduces_the_trajectory_bit_for_bit() {
    for prm in [
        PlantParams::default(),
        PlantParams {
            tau_p: 0.03,
            m0: 3.5,
            ..PlantParams::default()
        },
        PlantParams {
            damping_rule: DampingRule::PressureRate,
            ..PlantParams::default()
        },
    ] {
        let h = 1e-3;
        let mut plant = Plant::new(prm, 0.0, 0.0);
        for i in 0..1000 {
            plant.step(aggressive_profile(i as f64 * h), 0.0, h);
        }
        let snapshot = plant.state();
        let mut twin = Plant::new(prm, 0.01, 0.3);
        twin.set_state(snapshot);
        for i in 1000..2000 {
            let u = aggressive_profile(i as f64 * h);
            plant.step(u, 1.0, h);
            twin.step(u, 1.0, h);
            assert_eq!(plant.state(), twin.state());
        }
    }
}

#[test]
fn degenerate_steps_and_extreme_inputs_do_not_panic() {
    for rule in [DampingRule::VelocitySign, DampingRule::PressureRate] {
        for tau_p in [0.0, 0.03] {
            let prm = PlantParams {
                tau_p,
                damping_rule: rule,
                ..PlantParams::default()
            };
            let mut plant = Plant::new(prm, 0.0, 0.0);
            let before = plant.state();
            for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
                plant.step(200e3, 0.0, h);
                assert_eq!(plant.state(), before, "h = {h} must change nothing");
            }
            for h in [1e-300, 1e-12, 1e3] {
                for p_cmd in [-1e300, 0.0, 1e300] {
                    for f_ext in [-1e12, 0.0, 1e12] {
                        let mut p = Plant::new(prm, 0.0, 0.0);
                        p.step(p_cmd, f_ext, h);
                        p.step(p_cmd, -f_ext, h);
                        assert!(p.p().is_finite());
                    }
                }
            }
        }
    }
}

#[test]
fn validate_rejects_what_has_no_physical_meaning() {
    let ok = PlantParams::default();
    assert_eq!(ok.validate(), Ok(()));
    let cases: [(PlantParams, &str); 14] = [
        (PlantParams { f1: 0.0, ..ok }, "F1"),
        (PlantParams { f0: f64::NAN, ..ok }, "F0"),
        (PlantParams { m0: 0.0, ..ok }, "m0"),
        (PlantParams { load: -1.0, ..ok }, "load"),
        (PlantParams { g: -9.81, ..ok }, "g"),
        (PlantParams { tau_p: -0.01, ..ok }, "tau_p"),
        (PlantParams { p_min: -1.0, ..ok }, "p_min"),
        (
            PlantParams {
                p_max: f64::INFINITY,
                ..ok
            },
            "p_max",
        ),
        (
            PlantParams {
                p_min: 500e3,
                p_max: 400e3,
                ..ok
            },
            "p_max",
        ),
        (PlantParams { p0: -1.0, ..ok }, "p0"),
        (PlantParams { k21: -0.3, ..ok }, "K21"),
        (PlantParams { k10: -1.0, ..ok }, "K10"),
        (PlantParams { b21: -0.1, ..ok }, "B21"),
        (PlantParams { b10: -1.0, ..ok }, "B10"),
    ];
    for (prm, name) in cases {
        let err = prm.validate().unwrap_err();
        assert_eq!(err.name, name, "{err}");
        assert!(err.to_string().starts_with(&format!("parameter {name} = ")));
    }
    // K21 is harmless when p_max keeps the pressure low.
    assert_eq!(
        PlantParams {
            k21: -0.3,
            p_max: 200e3,
            ..ok
        }
        .validate(),
        Ok(())
    );
}

#[test]
fn damping_rule_indices_round_trip() {
    for rule in [DampingRule::VelocitySign, DampingRule::PressureRate] {
        assert_eq!(DampingRule::from_index(rule.index()), Some(rule));
    }
    assert_eq!(DampingRule::VelocitySign.index(), 0);
    assert_eq!(DampingRule::from_index(2), None);
    assert_eq!(DampingRule::from_index(-1), None);
}

#[test]
fn edge_of_range_parameters_terminate() {
    // A lag far below any valve's and a mass whose rates overflow: no hang, no panic.
    let tiny_lag = PlantParams {
        tau_p: 5e-324,
        ..PlantParams::default()
    };
    assert_eq!(tiny_lag.validate(), Ok(()));
    let mut plant = Plant::new(tiny_lag, 0.0, 0.0);
    plant.step(400e3, 0.0, 1e-3);
    assert_eq!(plant.p(), 400e3);
    let feather = PlantParams {
        m0: 1e-320,
        ..PlantParams::default()
    };
    assert_eq!(feather.validate().unwrap_err().name, "m0");
}

#[test]
fn steps_whose_stiffness_bound_asks_for_too_many_substeps_end_and_are_told_apart() {
    // The fmu_plant fuzz target's slowest input: tau_p, K20 and the command at f64::MAX, then a
    // step of f64::MAX. Its lagged piece asked for more Magnus sub-steps than MAX_SUBSTEPS, which
    // were then cut to a millionth of what was left at each, about 1.4 s per step; now each piece
    // takes about MAX_SUBSTEPS at most (the unit test of the sub-steps counts them).
    let wild = PlantParams {
        tau_p: f64::MAX,
        k20: f64::MAX,
        ..PlantParams::default()
    };
    assert_eq!(wild.validate(), Ok(()));
    let mut plant = Plant::new(wild, 0.0, 0.0);
    assert!(plant.check_step(f64::MAX, f64::MAX).is_err());
    plant.step(f64::MAX, 0.0, f64::MAX);
    assert!(plant.p().is_finite());

    // A microgram on the rig's 30 ms lag: its damping rate per mass, about 1.5e13 1/s, bounds
    // the sub-steps to 0.05 sqrt(tau_p M / B) = 2.2e-9 s, so the 1.2 s the pressure takes to
    // settle would need about 5e8. Capped at 1e6, a 1 s step ends kilometres away, beyond the
    // static equilibrium at p_max that bounds every contraction from rest. check_step refuses it
    // and names the longest step that keeps to the bound; four such steps agree with sixteen
    // shorter ones to 1e-9 m.
    let microgram = PlantParams {
        m0: 1e-9,
        load: 0.0,
        tau_p: 0.03,
        ..PlantParams::default()
    };
    assert_eq!(microgram.validate(), Ok(()));
    let p_cmd = 300e3;
    let plant = Plant::new(microgram, 0.0, 0.0);
    let err = plant.check_step(p_cmd, 1.0).unwrap_err();
    assert!(err.wanted > 1e8 && err.wanted < 1e9, "{err}");
    assert!(err.longest > 1e-3 && err.longest < 1e-2, "{err}");
    assert!(err.to_string().contains("take steps of at most"), "{err}");
    let mut capped = plant.clone();
    capped.step(p_cmd, 0.0, 1.0);
    let p = microgram.p_max;
    let y_max = (microgram.force(p) - microgram.mass() * microgram.g) / microgram.spring(p);
    assert!(capped.y().abs() > 1e3 * y_max, "{}", capped.y());
    let steps = |n: usize| {
        let mut run = plant.clone();
        let h = 4.0 * err.longest / n as f64;
        for _ in 0..n {
            assert_eq!(run.check_step(p_cmd, h), Ok(()));
            run.step(p_cmd, 0.0, h);
        }
        run.y()
    };
    let (long, short) = (steps(4), steps(16));
    assert!((long - short).abs() < 1e-9, "{long} against {short}");
}
