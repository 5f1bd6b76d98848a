//! The ts FMU through FMI 3.0: fmi3 call sequences and fmi3DeserializeFMUState on fuzzed bytes (see `pamsim_fuzz::fmu3`).
#![no_main]
pamsim_fuzz::fmu3_target!(ts_controller::TsController);
