//! pamsim's SSP reader on a fuzzed package: a `.ssp` archive, or the documents of an unpacked
//! SSP beside real FMUs (see `pamsim_fuzz::pamsim_side`).
#![no_main]

static FIXTURE: std::sync::OnceLock<pamsim_fuzz::pamsim_side::Fixture> = std::sync::OnceLock::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let fixture = FIXTURE.get_or_init(|| {
        pamsim_fuzz::pamsim_side::tolerate_schema_panics();
        pamsim_fuzz::pamsim_side::Fixture::new()
    });
    fixture.ssp(data);
});
