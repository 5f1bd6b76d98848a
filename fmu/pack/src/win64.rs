//! The `win64` binaries: the same crates cross-built for 64-bit Windows on this Debian machine.
//!
//! The toolchain is Debian's Rust with its standard library's sources (packages `rustc-web`,
//! `cargo-web`, `rust-web-src`, installed beside rustup's as `/usr/bin/cargo` and `/usr/bin/rustc`)
//! and the MinGW-w64 cross compilers (`gcc-mingw-w64-x86-64`, `gfortran-mingw-w64-x86-64`);
//! `bash tests/setup.sh --windows` installs them. The standard library is built from those sources
//! (`-Zbuild-std`, allowed on a stable compiler by `RUSTC_BOOTSTRAP=1`) for the target
//! `x86_64-win7-windows-gnu`: its std needs only DLLs that every Windows from 7 on has (and Wine
//! has), where `x86_64-pc-windows-gnu` would need `bcryptprimitives.dll` and the `api-ms-win-*`
//! sets. The netlib LAPACK of the SDP solver (its real-number part) is compiled by the MinGW
//! Fortran compiler and linked statically with its runtime, as Debian's LAPACK is on Linux (see
//! `fmu/control/build.rs` and `.cargo/config.toml`).
//!
//! Everything goes into its own target folder, `target/win64`, beside the host build.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{Result, Workspace};

/// FMI 2.0 platform folder of these binaries.
pub const FOLDER: &str = "win64";

/// Rust target of the binaries.
pub const TARGET: &str = "x86_64-win7-windows-gnu";

/// Debian's cargo and rustc (rustup's have no standard library sources for this target).
const CARGO: &str = "/usr/bin/cargo";
const RUSTC: &str = "/usr/bin/rustc";
/// Standard library sources that `-Zbuild-std` compiles, as `rust-web-src` installs them.
const STD_SOURCES: &str = "/usr/lib/rustlib/src/rust/library";
/// The MinGW-w64 C and Fortran cross compilers (the C compiler also links).
const MINGW: &str = "x86_64-w64-mingw32";
const CC: &str = "x86_64-w64-mingw32-gcc";
const AR: &str = "x86_64-w64-mingw32-ar";
const FC: &str = "x86_64-w64-mingw32-gfortran";

/// The DLLs a win64 binary may import: Windows system libraries present on every Windows from 7
/// on and in Wine. Anything else (`libgcc_s_seh-1.dll`, `libgfortran-5.dll`,
/// `libwinpthread-1.dll`, an `api-ms-win-*` set) would have to ship with the FMU, and is refused.
pub const SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "advapi32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
];

/// The target folder of the win64 build.
pub fn target_dir(ws: &Workspace) -> PathBuf {
    ws.target.join(FOLDER)
}

/// Where the win64 build puts the DLL of the library crate `lib_name` (underscores).
pub fn library(ws: &Workspace, lib_name: &str) -> PathBuf {
    target_dir(ws)
        .join(TARGET)
        .join("release")
        .join(format!("{lib_name}.dll"))
}

/// Debian's cargo running `subcommand` (`build`, `test`, `rustc`, ...) in release mode for the
/// win64 target, into [`target_dir`], with the cross compilers set; the caller adds the rest
/// (`-p CRATE`, `--lib`, ...).
pub fn cargo(ws: &Workspace, subcommand: &str) -> Result<Command> {
    for (path, package) in [
        (CARGO, "cargo-web"),
        (RUSTC, "rustc-web"),
        (STD_SOURCES, "rust-web-src"),
    ] {
        if !Path::new(path).exists() {
            return Err(format!(
                "{path} is missing: the win64 build needs Debian's {package} (bash tests/setup.sh --windows)"
            )
            .into());
        }
    }
    let triple = TARGET.replace('-', "_");
    let toolchain = lapack_toolchain(ws)?;
    let mut cmd = Command::new(CARGO);
    cmd.current_dir(&ws.root)
        .arg("-Zbuild-std=std,panic_unwind")
        .arg(subcommand)
        .args(["--release", "--target", TARGET, "--target-dir"])
        .arg(target_dir(ws))
        // What rustup's cargo passes to the packager must not reach Debian's.
        .env_remove("RUSTC_WRAPPER")
        .env_remove("RUSTUP_TOOLCHAIN")
        .env_remove("CARGO_TARGET_DIR")
        .env("RUSTC", RUSTC)
        .env("RUSTDOC", "/usr/bin/rustdoc")
        .env("RUSTC_BOOTSTRAP", "1")
        .env(format!("CARGO_TARGET_{}_LINKER", triple.to_uppercase()), CC)
        .env(format!("CC_{triple}"), CC)
        .env(format!("AR_{triple}"), AR)
        // LAPACK 3.9's CMake declares LAPACKE's complex numbers structs on Windows, which one of
        // its sources does not compile with; C99 complex numbers have the same layout (and the
        // solver calls LAPACK, not LAPACKE).
        .env(format!("CFLAGS_{triple}"), "-ULAPACK_COMPLEX_STRUCTURE")
        .env(format!("CMAKE_TOOLCHAIN_FILE_{triple}"), &toolchain)
        .env(
            format!("BINDGEN_EXTRA_CLANG_ARGS_{triple}"),
            bindgen_args()?,
        )
        // Read by CMake for netlib's LAPACK and by fmu/control/build.rs for its static runtime;
        // only target crates build Fortran, so the host's build scripts never see it.
        .env("FC", FC);
    Ok(cmd)
}

/// The SDP solver calls LAPACK for real numbers only (double precision, and single precision in
/// the generic code that Clarabel's own library links); complex numbers and LAPACKE's C interface
/// in every precision are more than half of netlib's sources.
const LAPACK_PARTS_OFF: &[&str] = &[
    "BUILD_COMPLEX",
    "BUILD_COMPLEX16",
    "LAPACKE_BUILD_SINGLE",
    "LAPACKE_BUILD_COMPLEX",
    "LAPACKE_BUILD_COMPLEX16",
];

/// Writes the CMake toolchain file of netlib's LAPACK (which `netlib-src` builds with the `cmake`
/// crate) into the target folder and returns its path. Given a toolchain file, the `cmake` crate
/// leaves the system and the compilers to it; the file also leaves out what the solver never
/// calls, which takes the first win64 build minutes less. (netlib-src's build script does not
/// run again when the file changes: a build made before a change keeps its LAPACK until
/// `target/win64` is removed.)
fn lapack_toolchain(ws: &Workspace) -> Result<PathBuf> {
    let mut text = format!(
        "# Written by fmu-pack (fmu/pack/src/win64.rs) for netlib's LAPACK in the win64 build.\n\
         set(CMAKE_SYSTEM_NAME Windows)\n\
         set(CMAKE_SYSTEM_PROCESSOR AMD64)\n\
         set(CMAKE_C_COMPILER {CC})\n\
         set(CMAKE_Fortran_COMPILER {FC})\n\
         set(CMAKE_RC_COMPILER {MINGW}-windres)\n"
    );
    for option in LAPACK_PARTS_OFF {
        text.push_str(&format!(
            "set({option} OFF CACHE BOOL \"real numbers only\" FORCE)\n"
        ));
    }
    let dir = target_dir(ws);
    fs::create_dir_all(&dir)?;
    let path = dir.join("lapack-toolchain.cmake");
    if fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
        fs::write(&path, text)?;
    }
    Ok(path)
}

/// Arguments for libclang (bindgen, for fmi-sys's headers): the MinGW C compiler's own header
/// search list, in its order. libclang finds no builtin headers of its own for this target, and
/// would search the host's `/usr/include`.
fn bindgen_args() -> Result<String> {
    let out = Command::new(CC)
        .args(["-xc", "-E", "-v", "-"])
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|e| {
            format!("{CC}: {e} (install gcc-mingw-w64-x86-64: bash tests/setup.sh --windows)")
        })?;
    let text = String::from_utf8_lossy(&out.stderr);
    let dirs: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("#include <...> search starts here:"))
        .skip(1)
        .take_while(|l| !l.starts_with("End of search list."))
        .map(str::trim)
        .collect();
    if dirs.is_empty() {
        return Err(format!("{CC} -E -v printed no header search list").into());
    }
    let mut args = format!("--target={MINGW} -nostdinc");
    for dir in dirs {
        args.push_str(&format!(" -isystem {dir}"));
    }
    Ok(args)
}

/// The package of `pamsim.exe`, which the Wine step of the test command runs.
const PAMSIM: &str = "pamsim";

/// Where the win64 build puts `pamsim.exe`.
pub fn pamsim_exe(ws: &Workspace) -> PathBuf {
    target_dir(ws)
        .join(TARGET)
        .join("release")
        .join("pamsim.exe")
}

/// Builds the win64 DLLs of the library crates `packages` (package names), each landing at
/// [`library`], and in the same cargo run [`pamsim_exe`]. Cargo resolves dependency features per
/// selection: built on its own, pamsim would compile its dependencies again with other features,
/// netlib's LAPACK among them (minutes).
pub fn build(ws: &Workspace, packages: &[&str]) -> Result<()> {
    let mut cmd = cargo(ws, "build")?;
    cmd.args(["--lib", "--bins"]);
    for p in packages.iter().chain(&[PAMSIM]) {
        cmd.args(["-p", p]);
    }
    if !cmd.status().map_err(|e| format!("{CARGO}: {e}"))?.success() {
        return Err(format!("the win64 build ({CARGO} build --target {TARGET}) failed").into());
    }
    Ok(())
}

/// The DLL names a PE binary imports, directly or delay-loaded, in table order.
pub fn imports(data: &[u8]) -> Result<Vec<String>> {
    use object::LittleEndian as LE;
    use object::read::pe::PeFile64;
    let pe = PeFile64::parse(data)?;
    let header = pe.nt_headers().file_header;
    if header.machine.get(LE) != object::pe::IMAGE_FILE_MACHINE_AMD64 {
        return Err("not an x86-64 binary".into());
    }
    if header.characteristics.get(LE) & object::pe::IMAGE_FILE_DLL == 0 {
        return Err("not a DLL".into());
    }
    let mut names = Vec::new();
    if let Some(table) = pe.import_table()? {
        for descriptor in table.descriptors()? {
            names.push(String::from_utf8_lossy(table.name(descriptor?.name.get(LE))?).into_owned());
        }
    }
    let sections = pe.section_table();
    if let Some(table) = pe
        .data_directories()
        .delay_load_import_table(data, &sections)?
    {
        for descriptor in table.descriptors()? {
            names.push(
                String::from_utf8_lossy(table.name(descriptor?.dll_name_rva.get(LE))?).into_owned(),
            );
        }
    }
    Ok(names)
}

/// Refuses a DLL that imports anything but [`SYSTEM_DLLS`].
pub fn check_imports(dll: &Path, data: &[u8]) -> Result<()> {
    let names = imports(data).map_err(|e| format!("{}: {e}", dll.display()))?;
    if let Some(name) = names
        .iter()
        .find(|n| !SYSTEM_DLLS.contains(&n.to_ascii_lowercase().as_str()))
    {
        return Err(format!(
            "{} imports {name}, which Windows does not have; link it statically",
            dll.display()
        )
        .into());
    }
    Ok(())
}
