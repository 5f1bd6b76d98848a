//! Makes the LAPACK of Clarabel's SDP cone (Debian's on Linux, see `.cargo/config.toml`; netlib's
//! sources built by `netlib-src` for win64) and its Fortran runtime link statically, so that an FMU
//! binary needs nothing beyond the C runtime.
//!
//! First, `csrc/xerbla.c` replaces LAPACK's error handler (the reference one prints with Fortran
//! I/O and calls STOP, ending the host process). It is linked as a whole archive so that it is in
//! place before the LAPACK archives are searched and their own `xerbla.o` is never pulled in.
//!
//! The LAPACK link asks for `-lgfortran` as a shared library. This script puts a directory first on
//! the linker's search path holding `libgfortran.a`: a linker script that names the compiler's
//! static `libgfortran.a` and `libquadmath.a` (both built position-independent on Debian). The
//! linker finds it before the compiler's `libgfortran.so`, so the runtime is linked in and no
//! `NEEDED libgfortran.so.5` entry appears. The build needs gfortran (`FC` overrides its name).

use std::env;
use std::fs;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=csrc/xerbla.c");
    cc::Build::new()
        .file("csrc/xerbla.c")
        .pic(true)
        .warnings_into_errors(true)
        .link_lib_modifier("+whole-archive")
        .compile("pam_xerbla");

    println!("cargo:rerun-if-env-changed=FC");
    let compiler = env::var("FC").unwrap_or_else(|_| "gfortran".to_owned());
    let archives = ["libgfortran.a", "libquadmath.a"].map(|name| locate(&compiler, name));
    let out_dir = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dir = out_dir.join("fortran-static");
    fs::create_dir_all(&dir).expect("create the static Fortran runtime directory");
    let script = format!(
        "/* Static Fortran runtime for the netlib LAPACK, see fmu/control/build.rs. */\n\
         GROUP ( {} {} )\n",
        archives[0].display(),
        archives[1].display()
    );
    fs::write(dir.join("libgfortran.a"), script).expect("write the linker script");
    println!("cargo:rustc-link-search=native={}", dir.display());
}

/// The absolute path of a runtime archive as the Fortran compiler reports it.
fn locate(compiler: &str, name: &str) -> PathBuf {
    let output = Command::new(compiler)
        .arg(format!("-print-file-name={name}"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {compiler} (install gfortran): {e}"));
    let path = PathBuf::from(String::from_utf8_lossy(&output.stdout).trim());
    // The compiler echoes the bare name when it has no such file.
    assert!(
        path.is_absolute() && path.exists(),
        "{compiler} has no {name}; install the gfortran package"
    );
    path
}
