//! `pamsim sweep`: Monte Carlo robustness sweeps of a scenario over drawn parameters and a list
//! of controllers.
//!
//! # Sweep file (TOML)
//!
//! ```toml
//! scenario = "paper.toml"        # the closed loop, relative to this file
//! samples = 1000                 # parameter draws; every controller runs every draw
//! seed = 2026                    # of the ChaCha8 generator: the same file gives the same draws
//! controllers = ["../target/fmu/PidController.fmu", "../target/fmu/NdotsController.fmu"]
//! controller = "controller"      # component whose FMU is swapped (default "controller")
//! command = "controller.p_cmd"   # the command whose total variation is measured (default)
//! metric = "tracking error"      # which metric of the scenario (default: its first)
//! chatter_tv_rate = 1e6          # Pa/s, see below (default DEFAULT_CHATTER_TV_RATE)
//! chatter_window = 0.1           # s, see below (default DEFAULT_CHATTER_WINDOW)
//! stop = 20.0                    # s, overrides the scenario's stop time (optional)
//! x_axis = "plant.load"          # abscissa of the scatter figure (default: plant.load if
//!                                # drawn, else the first drawn parameter)
//! invalid = "redraw"             # a draw the FMUs refuse: "fail" (default) or "redraw"
//! max_redraws = 1000             # under "redraw", invalid draws in a row before giving up
//!
//! [parameters]                   # "component.variable" = distribution
//! "plant.load" = { uniform = [0.0, 5.0] }            # kg, uniform on [low, high]
//! "plant.F0" = { uniform = [0.8, 1.2], relative = true }   # nominal x U(0.8, 1.2)
//! "plant.K10" = { normal = [1.0, 0.1], relative = true, group = "K" }  # one draw for group K
//! "plant.K20" = { normal = [1.0, 0.1], relative = true, group = "K" }
//! "plant.damping_rule" = { list = [0, 1] }            # one of the values, equally likely
//! ```
//!
//! `relative = true` multiplies the nominal value: the one the scenario sets, else the FMU's
//! start value (for the swapped controller component, that of each controller's own FMU).
//! Draws are made sample by sample, the parameters of a sample in the order of their names,
//! from `ChaCha8Rng::seed_from_u64(seed)` (rand_distr's `Uniform::new_inclusive` and `Normal`),
//! so the draws depend on the seed and the Cargo.lock versions only, never on the threads. Every
//! controller runs the same draws (common random numbers), so controllers compare sample by
//! sample. A drawn parameter of the swapped component must exist in every controller.
//!
//! **Groups.** Parameters with the same `group` share one draw per sample, drawn at the group's
//! first member in name order (the others draw nothing from the generator), so for example all
//! spring coefficients scale by one factor. Members must have the same distribution and
//! `relative`.
//!
//! **Invalid draws.** With `invalid = "fail"` (the default) a draw that an FMU refuses runs like
//! any other and its rows are recorded as failed with the FMU's message. With `invalid =
//! "redraw"` each sample's draw is first tried on the components with drawn parameters other
//! than the swapped controller ([`Sweep::accepts`]: each alone, initialised and stepped once),
//! and drawn again while one refuses it (rejection sampling: the accepted draws follow the file's
//! distributions restricted to the valid plants). The rows and the summary count the rejected
//! draws per sample (`rejections`); the draws stay sequential in sample order, so they never
//! depend on the threads.
//!
//! # What a row holds
//!
//! Per (sample, controller): the applied parameter values, then the scenario metric's max and
//! RMS of `|reference - signal|` \[m\], and over the same window (communication points
//! `n >= n_from` of the metric, `N` the last) the command's total variation
//! `TV = sum_(n > n_from) |u_n - u_(n-1)|` \[Pa\], its mean rate `TV / ((N - n_from) h)` [Pa/s]
//! and its peak rate: the largest TV of consecutive windows of `chatter_window` (rounded to
//! whole steps) from `n_from` on, divided by the window's length [Pa/s]; a metric window
//! shorter than one chatter window gives its mean rate.
//!
//! **Chattered** means a peak TV rate above `chatter_tv_rate`. Chatter in these loops comes in
//! bursts (the fuzzy blend turning damping negative near a subsystem's edge: a 40 kPa, 20 Hz
//! oscillation for a few tenths of a second each period), which a mean over 20 s dilutes and a
//! 0.1 s window does not. Measured on the paper's loop (nominal plant, 20 s): PID 0.16, TS 0.28,
//! NDOTS 0.28 MPa/s; with `sigma_frac` 0.22 (the boundary width at which the paper's loop chatters, see docs/paper-reading.md, Controllers) TS 1.87 and NDOTS
//! 1.88 MPa/s, with 0.18 1.39 and 1.40 MPa/s. The default threshold, 1 MPa/s, lies between.
//!
//! A sample whose run fails (an FMU returns fmi2Error, a parameter is refused) is recorded as
//! failed with the error message and the sweep goes on; the swapped controller's failures are
//! always recorded so, since they are the controller's result. Workers own their FMU instances and
//! reuse them from sample to sample with `fmi2Reset` ([`fmi_cosim::master::System::run_reusing`]).

//!
//! # Modules
//!
//! [`schema`] reads the sweep file and makes the draws, [`run`] runs the closed loops on all
//! cores, [`tables`] computes the statistics and writes the CSV, text and Markdown tables, and
//! [`figures()`] draws the box plot and the scatter figure with the figure code of
//! [`crate::plot`].

pub mod figures;
pub mod run;
pub mod schema;
pub mod tables;

pub use figures::figures;
pub use run::{Metrics, Outcome, Row};
pub use schema::{
    DEFAULT_CHATTER_TV_RATE, DEFAULT_CHATTER_WINDOW, DEFAULT_MAX_REDRAWS, Distribution, Invalid,
    Parameter, Plan, Sweep,
};
pub use tables::{
    HIGH_QUANTILE, Stats, Summary, draws_csv, markdown, quantile, rows_csv, summarize, table,
    write_draws, write_rows,
};
