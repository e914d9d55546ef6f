//! System packages the build needs and a fresh machine may lack.

use crate::Result;
use std::path::Path;
use std::process::Command;

/// fmi-sys generates its FMI bindings with bindgen, which loads libclang at build time.
/// If it is missing and Debian's apt is available, installs libclang-dev (as root, or
/// through sudo); otherwise says what to install.
pub fn ensure_build_prerequisites() -> Result<()> {
    if libclang_present() {
        return Ok(());
    }
    let apt = Path::new("/usr/bin/apt-get").exists();
    if !apt {
        return Err(
            "libclang is missing (bindgen needs it to build fmi-sys): install clang/libclang, or set LIBCLANG_PATH"
                .into(),
        );
    }
    eprintln!("xtask: libclang not found; installing Debian's libclang-dev (needed by bindgen for fmi-sys)");
    apt_install("libclang-dev")?;
    if libclang_present() {
        Ok(())
    } else {
        Err("libclang-dev was installed but libclang is still not found; set LIBCLANG_PATH".into())
    }
}

fn libclang_present() -> bool {
    if let Some(dir) = std::env::var_os("LIBCLANG_PATH") {
        return has_libclang(Path::new(&dir));
    }
    let mut dirs: Vec<std::path::PathBuf> =
        ["/usr/lib", "/usr/lib64", "/usr/local/lib", "/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu"]
            .iter()
            .map(Into::into)
            .collect();
    if let Ok(entries) = std::fs::read_dir("/usr/lib") {
        dirs.extend(entries.flatten().map(|e| e.path().join("lib")).filter(|p| p.to_string_lossy().contains("llvm")));
    }
    dirs.iter().any(|d| has_libclang(d))
}

fn has_libclang(dir: &Path) -> bool {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries.flatten().any(|e| {
                e.file_name().to_string_lossy().starts_with("libclang")
                    && e.file_name().to_string_lossy().contains(".so")
            })
        })
        .unwrap_or(false)
}

/// `cargo xtask memcheck` runs the tests under valgrind. If it is missing and Debian's apt is
/// available, installs Debian's valgrind package (as root, or through sudo).
pub fn ensure_valgrind() -> Result<()> {
    if valgrind_present() {
        return Ok(());
    }
    if !Path::new("/usr/bin/apt-get").exists() {
        return Err("valgrind is missing (cargo xtask memcheck needs it): install valgrind".into());
    }
    eprintln!("xtask: valgrind not found; installing Debian's valgrind (for cargo xtask memcheck)");
    apt_install("valgrind")?;
    if valgrind_present() { Ok(()) } else { Err("valgrind was installed but does not run".into()) }
}

fn valgrind_present() -> bool {
    Command::new("valgrind").arg("--version").output().is_ok_and(|o| o.status.success())
}

/// `apt-get install` of one Debian package, as root or through sudo.
fn apt_install(package: &str) -> Result<()> {
    let root = Command::new("id").arg("-u").output().map(|o| o.stdout == b"0\n").unwrap_or(false);
    let (program, prefix): (&str, &[&str]) = if root { ("apt-get", &[]) } else { ("sudo", &["apt-get"]) };
    for args in [&["update", "-qq"][..], &["install", "-y", "-qq", package][..]] {
        crate::run(Command::new(program).args(prefix).args(args).env("DEBIAN_FRONTEND", "noninteractive"))?;
    }
    Ok(())
}
