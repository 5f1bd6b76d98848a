//! The sensor FMU: fmi2 call sequences and fmi2DeSerializeFMUstate on fuzzed bytes (see `pamsim_fuzz::fmu`).
#![no_main]
pamsim_fuzz::fmu_target!(pam_sensor::PamSensor);
