//! The co-simulation loop of DESIGN.md ("Co-simulation order"): at each communication point t the
//! reference and plant outputs go to the controller, its `p_cmd` goes to the plant and is held
//! over [t, t + h) while every FMU steps. Every loop has a controller: the suites require all
//! six FMUs (see [`packed_fmus`](crate::packed_fmus)).

use crate::description::{Causality, Description};
use crate::importer::{Fmu, Instance};
use crate::{OK, status_name};

/// The recorded signals at every communication point, compared bit for bit.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Plant contraction y \[m\] at t_k.
    pub y: Vec<f64>,
    /// Plant velocity v [m/s] at t_k.
    pub v: Vec<f64>,
    /// Commanded pressure held over [t_k, t_k+1) \[Pa\].
    pub p_cmd: Vec<f64>,
}

impl Trajectory {
    /// `Ok` when both are identical bit for bit, else the first sample that differs.
    pub fn bitwise_eq(&self, other: &Trajectory) -> Result<(), String> {
        for (name, a, b) in [
            ("y", &self.y, &other.y),
            ("v", &self.v, &other.v),
            ("p_cmd", &self.p_cmd, &other.p_cmd),
        ] {
            if a.len() != b.len() {
                return Err(format!("{name}: {} samples against {}", a.len(), b.len()));
            }
            if let Some(k) = a
                .iter()
                .zip(b)
                .position(|(x, y)| x.to_bits() != y.to_bits())
            {
                return Err(format!("{name}[{k}]: {:e} against {:e}", a[k], b[k]));
            }
        }
        Ok(())
    }
}

fn vr(d: &Description, name: &str) -> u32 {
    d.vr(name)
        .unwrap_or_else(|| panic!("{} has no variable {name}", d.model_identifier))
}

/// Whether this FMU has the controller interface of DESIGN.md ("Signals").
pub fn is_controller(d: &Description) -> bool {
    d.has(Causality::Input, &["y_ref", "v_ref", "a_ref", "y", "v"])
        && d.has(Causality::Output, &["p_cmd"])
}

/// Reference, plant and controller instances wired as in DESIGN.md.
pub struct Loop<'a> {
    reference: Instance<'a>,
    plant: Instance<'a>,
    controller: Instance<'a>,
}

fn check(what: &str, inst: &Instance<'_>, status: u32) {
    assert_eq!(
        status,
        OK,
        "{} {what}: {}: {:?}",
        inst.fmu.id(),
        status_name(status),
        inst.capture().take()
    );
}

impl<'a> Loop<'a> {
    /// Instantiates and initializes the three FMUs; `tag` makes the instance names unique.
    pub fn new(reference: &'a Fmu, plant: &'a Fmu, controller: &'a Fmu, tag: &str) -> Self {
        assert!(
            is_controller(&controller.description),
            "{} is not a controller",
            controller.id()
        );
        Loop {
            reference: reference.initialized(&format!("reference{tag}")),
            plant: plant.initialized(&format!("plant{tag}")),
            controller: controller.initialized(&format!("controller{tag}")),
        }
    }

    /// `fmi2Reset` of every instance, then initialization again, as a master repeating a run.
    pub fn restart(&self) {
        for inst in [&self.reference, &self.plant, &self.controller] {
            check("fmi2Reset", inst, inst.reset());
            check(
                "fmi2SetupExperiment",
                inst,
                inst.setup(inst.fmu.description.default_experiment.0, None),
            );
            check("fmi2EnterInitializationMode", inst, inst.enter());
            check("fmi2ExitInitializationMode", inst, inst.exit());
        }
    }

    /// Runs `steps` communication steps of size `h` from t = 0 (t_k = k h, as pamsim computes it).
    pub fn run(&self, steps: usize, h: f64) -> Trajectory {
        let rd = &self.reference.fmu.description;
        let pd = &self.plant.fmu.description;
        let ref_vrs = [vr(rd, "y_ref"), vr(rd, "v_ref"), vr(rd, "a_ref")];
        let plant_out = [vr(pd, "y"), vr(pd, "v")];
        let plant_p = vr(pd, "p_cmd");
        let c = &self.controller;
        let cd = &c.fmu.description;
        let inputs = ["y_ref", "v_ref", "a_ref", "y", "v"].map(|n| vr(cd, n));
        let out = vr(cd, "p_cmd");
        let mut traj = Trajectory {
            y: Vec::with_capacity(steps),
            v: Vec::with_capacity(steps),
            p_cmd: Vec::with_capacity(steps),
        };
        let mut r = [0.0; 3];
        let mut yv = [0.0; 2];
        for k in 0..steps {
            let t = k as f64 * h;
            check(
                "fmi2GetReal",
                &self.reference,
                self.reference.get_reals(&ref_vrs, &mut r),
            );
            check(
                "fmi2GetReal",
                &self.plant,
                self.plant.get_reals(&plant_out, &mut yv),
            );
            check(
                "fmi2SetReal",
                c,
                c.set_reals(&inputs, &[r[0], r[1], r[2], yv[0], yv[1]]),
            );
            let p = c.get_real(out);
            check("fmi2GetReal", c, p.err().unwrap_or(OK));
            let p_cmd = p.unwrap_or(f64::NAN);
            check(
                "fmi2SetReal",
                &self.plant,
                self.plant.set_real(plant_p, p_cmd),
            );
            traj.y.push(yv[0]);
            traj.v.push(yv[1]);
            traj.p_cmd.push(p_cmd);
            check("fmi2DoStep", &self.reference, self.reference.step(t, h));
            check("fmi2DoStep", c, c.step(t, h));
            check("fmi2DoStep", &self.plant, self.plant.step(t, h));
        }
        traj
    }
}
