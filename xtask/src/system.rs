//! System prerequisites of the commands, each detected as the program that needs it finds it.
//! Whatever is missing is installed at once with Debian's apt-get (as root, or through sudo)
//! and detected again; where that cannot be done, one line names what is missing and how to
//! install it.

use crate::Result;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A system prerequisite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Need {
    /// The C compiler and linker `cc`: rustc links with it, the C host is compiled with it.
    Cc,
    /// Python 3.11 or later with venv and ensurepip, for `.venv`.
    Python,
    /// libclang, which bindgen loads to build fmi-sys (a dev-dependency: tests, benches,
    /// examples).
    Libclang,
    /// valgrind, for `cargo xtask memcheck`.
    Valgrind,
}

/// The pinned packages (numpy 2.4 among them) need Python 3.11 or later.
const PYTHON_MIN: (u32, u32) = (3, 11);

impl Need {
    /// The Debian packages that provide it.
    fn packages(self) -> &'static [&'static str] {
        match self {
            Need::Cc => &["gcc", "libc6-dev"],
            Need::Python => &["python3-venv"],
            Need::Libclang => &["libclang-dev"],
            Need::Valgrind => &["valgrind"],
        }
    }

    /// What it is and who needs it, for the messages.
    fn what(self) -> &'static str {
        match self {
            Need::Cc => "a C compiler `cc` (rustc links with it; the C host is compiled with it)",
            Need::Python => "Python 3.11 or later with venv and ensurepip (for .venv; the pinned numpy needs 3.11)",
            Need::Libclang => "libclang (bindgen needs it to build fmi-sys for the tests)",
            Need::Valgrind => "valgrind (cargo xtask memcheck, cargo xtask bench --instructions)",
        }
    }

    /// Where it was found, or why it counts as missing.
    fn detect(self) -> std::result::Result<String, Missing> {
        match self {
            Need::Cc => links_a_program().map_err(Missing::installable),
            Need::Python => {
                let venv = crate::root().join(".venv/bin/python");
                if venv.exists() { venv_python(&venv) } else { python_version(&python()) }
            }
            Need::Libclang => {
                let search = LibclangSearch::from_env();
                match (search.find().first(), &search.libclang_path) {
                    (Some(found), _) => Ok(format!("libclang: {}", found.display())),
                    // bindgen looks nowhere else: installing cannot help.
                    (None, Some(p)) => Err(Missing {
                        why: format!("no libclang in LIBCLANG_PATH={}", p.display()),
                        installable: false,
                    }),
                    (None, None) => Err(Missing::installable(
                        "no libclang.so, libclang-*.so or libclang.so.* where bindgen looks".into(),
                    )),
                }
            }
            Need::Valgrind => version_line("valgrind", &["--version"]).map_err(Missing::installable),
        }
    }

    /// The one-line advice when it is still missing.
    fn advice(self, missing: &Missing) -> String {
        let (what, why) = (self.what(), &missing.why);
        let install = format!("sudo apt-get install {}", self.packages().join(" "));
        match self {
            Need::Libclang if !missing.installable => format!(
                "{what} not found: {why} (bindgen looks nowhere else when it is set); point it at the directory of \
                 libclang.so, or unset it and install libclang with: {install}"
            ),
            Need::Libclang => format!("{what} not found: {why}; install it with: {install}, or set LIBCLANG_PATH"),
            Need::Python if !missing.installable => format!("{what} not found: {why}"),
            _ => format!("{what} not found: {why}; install it with: {install}"),
        }
    }
}

/// Why a prerequisite counts as missing, and whether its Debian package would help.
#[derive(Debug)]
struct Missing {
    why: String,
    installable: bool,
}

impl Missing {
    fn installable(why: String) -> Self {
        Missing { why, installable: true }
    }
}

/// The Python that creates `.venv`: `$PYTHON`, else `python3`.
pub fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Where `need` was found, without installing anything; None where it is missing.
pub fn found(need: Need) -> Option<String> {
    need.detect().ok()
}

/// Detects every prerequisite in `needs`; installs the missing ones in one apt-get call when
/// it can, then detects them again. Fails with one line on what is still missing.
pub fn ensure(needs: &[Need]) -> Result<()> {
    let mut missing = Vec::new();
    for &need in needs {
        match need.detect() {
            Ok(found) => eprintln!("xtask: found {found}"),
            Err(m) => missing.push((need, m)),
        }
    }
    let packages: Vec<&str> =
        missing.iter().filter(|(_, m)| m.installable).flat_map(|(n, _)| n.packages().iter().copied()).collect();
    let mut not_installed = None;
    if !packages.is_empty() {
        for (need, m) in &missing {
            eprintln!("xtask: {} not found: {}", need.what(), m.why);
        }
        match apt_get_prefix().and_then(|prefix| apt_install(&prefix, &packages)) {
            Ok(()) => missing.retain_mut(|(need, m)| match need.detect() {
                Ok(found) => {
                    eprintln!("xtask: found {found}");
                    false
                }
                Err(again) => {
                    *m = again;
                    true
                }
            }),
            Err(cannot) => not_installed = Some(cannot),
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    let mut line = missing.iter().map(|(need, m)| need.advice(m)).collect::<Vec<_>>().join("; ");
    if let Some(cannot) = not_installed {
        line.push_str(&format!(" (the xtask could not install it: {cannot})"));
    }
    Err(line)
}

/// `$CC` (else `cc`) compiles and links a C program, as rustc's link step and the C host need.
fn links_a_program() -> std::result::Result<String, String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let version = version_line(&cc, &["--version"])?;
    let dir = std::env::temp_dir().join(format!("ieha-xtask-cc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    std::fs::write(dir.join("main.c"), "int main(void) { return 0; }\n").map_err(|e| format!("{e}"))?;
    let out = Command::new(&cc).current_dir(&dir).args(["main.c", "-o", "main"]).output();
    let _ = std::fs::remove_dir_all(&dir);
    match out {
        Ok(o) if o.status.success() => Ok(format!("{cc}: {version}")),
        Ok(o) => {
            let error = String::from_utf8_lossy(&o.stderr);
            Err(format!("`{cc}` cannot link a C program ({})", error.lines().next().unwrap_or("").trim()))
        }
        Err(e) => Err(format!("`{cc}` does not run ({e})")),
    }
}

/// The first line a program prints for `args`, if it runs and succeeds.
fn version_line(program: &str, args: &[&str]) -> std::result::Result<String, String> {
    let out = Command::new(program).args(args).output().map_err(|e| format!("`{program}` does not run ({e})"))?;
    if !out.status.success() {
        return Err(format!("`{program} {}` failed ({})", args.join(" "), out.status));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    Ok(text.lines().next().unwrap_or("").trim().to_string())
}

/// Runs `script` (which prints the version first) with `python`: its version, and the last
/// line of its error output if it failed.
fn run_python(python: &Path, script: &str) -> std::result::Result<(String, Option<String>), String> {
    let out = Command::new(python)
        .args(["-c", &format!("import sys; print('%d.%d.%d' % sys.version_info[:3], flush=True); {script}")])
        .output()
        .map_err(|e| format!("`{}` does not run ({e})", python.display()))?;
    let version = String::from_utf8_lossy(&out.stdout).lines().next().unwrap_or("").trim().to_string();
    let error = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("").trim().to_string();
    Ok((version, (!out.status.success()).then_some(error)))
}

fn too_old(version: &str) -> bool {
    let mut parts = version.split('.').map(|p| p.parse::<u32>().unwrap_or(0));
    (parts.next().unwrap_or(0), parts.next().unwrap_or(0)) < PYTHON_MIN
}

/// The Python that will create `.venv`: recent enough, with venv and ensurepip (Debian's
/// python3 has neither without python3-venv, which cannot help a Python that PYTHON chose).
fn python_version(python: &str) -> std::result::Result<String, Missing> {
    let installable = std::env::var_os("PYTHON").is_none();
    let missing = |why: String| {
        let hint = if installable { "" } else { "; point PYTHON at a Python 3.11 or later with venv and ensurepip" };
        Missing { why: format!("{why}{hint}"), installable }
    };
    let (version, failed) =
        run_python(Path::new(python), "import venv, ensurepip; ensurepip.version()").map_err(missing)?;
    if !version.is_empty() && too_old(&version) {
        let why = format!("{python} is {version}; install Python 3.11 or later and point PYTHON at it");
        return Err(Missing { why, installable: false });
    }
    match failed {
        Some(error) => Err(missing(format!("{python} {version} lacks venv or ensurepip ({error})"))),
        None => Ok(format!("{python} {version} with venv and ensurepip")),
    }
}

/// The Python of an existing `.venv`: recent enough, with pip.
fn venv_python(python: &Path) -> std::result::Result<String, Missing> {
    let broken = |why: String| Missing { why: format!("{why}; remove .venv to create it again"), installable: false };
    let (version, failed) = run_python(python, "import pip").map_err(broken)?;
    if too_old(&version) {
        return Err(broken(format!("{} is {version:?}", python.display())));
    }
    match failed {
        Some(error) => Err(broken(format!("{} {version} has no pip ({error})", python.display()))),
        None => Ok(format!("{} {version}", python.display())),
    }
}

/// How to call apt-get: directly as root, through sudo otherwise (which passes on only the
/// environment given on its command line).
fn apt_get_prefix() -> std::result::Result<Vec<&'static str>, String> {
    if !Path::new("/usr/bin/apt-get").exists() {
        return Err("this is not a Debian-like system (no /usr/bin/apt-get)".into());
    }
    let root = Command::new("id").arg("-u").output().is_ok_and(|o| o.stdout == b"0\n");
    if root {
        Ok(vec!["env", "DEBIAN_FRONTEND=noninteractive", "apt-get"])
    } else if on_path("sudo") {
        Ok(vec!["sudo", "DEBIAN_FRONTEND=noninteractive", "apt-get"])
    } else {
        Err("not root, and sudo is not installed".into())
    }
}

fn on_path(program: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|path| std::env::split_paths(&path).any(|d| d.join(program).is_file()))
}

/// `apt-get update` and `apt-get install` of Debian packages, output shown.
fn apt_install(prefix: &[&str], packages: &[&str]) -> std::result::Result<(), String> {
    eprintln!("xtask: installing Debian's {}", packages.join(" "));
    let install = ["install", "-y", "--no-install-recommends"];
    for args in [&["update"][..], &install[..]] {
        let mut cmd = Command::new(prefix[0]);
        cmd.args(&prefix[1..]).args(args);
        if args[0] == "install" {
            cmd.args(packages);
        }
        crate::run(&mut cmd)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// libclang, found as clang-sys finds it (bindgen's loader with its `runtime` feature, on Linux).

/// The file names clang-sys accepts on Linux when it loads libclang at run time; any name
/// containing `-cpp.` (libclang-cpp, another library) is refused.
const LIBCLANG_FILES: [&str; 4] = ["libclang.so", "libclang-*.so", "libclang.so.*", "libclang-*.so.*"];

/// clang-sys' directory patterns for Linux, searched after the environment's directories.
const LIBCLANG_DIRECTORIES: [&str; 7] = [
    "/usr/local/llvm*/lib*",
    "/usr/local/lib*/*/*",
    "/usr/local/lib*/*",
    "/usr/local/lib*",
    "/usr/lib*/*/*",
    "/usr/lib*/*",
    "/usr/lib*",
];

/// Where clang-sys looks for libclang, as parameters (the tests point them at temporary
/// directories).
pub struct LibclangSearch {
    /// `LIBCLANG_PATH`, a file or a directory: when set, the only place searched.
    pub libclang_path: Option<PathBuf>,
    /// `llvm-config --prefix` (its bin, lib and lib64 are searched).
    pub llvm_prefix: Option<PathBuf>,
    /// The directories of `LD_LIBRARY_PATH`, then of `LIBRARY_PATH`.
    pub library_dirs: Vec<PathBuf>,
    /// The directory the patterns of [`LIBCLANG_DIRECTORIES`] start from: `/` on the system.
    pub root: PathBuf,
}

impl LibclangSearch {
    pub fn from_env() -> Self {
        let libclang_path = std::env::var_os("LIBCLANG_PATH").map(PathBuf::from);
        let llvm_config = std::env::var("LLVM_CONFIG_PATH").unwrap_or_else(|_| "llvm-config".into());
        let llvm_prefix = libclang_path
            .is_none()
            .then(|| Command::new(llvm_config).arg("--prefix").output().ok())
            .flatten()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8_lossy(&o.stdout).lines().next().map(PathBuf::from));
        let library_dirs = ["LD_LIBRARY_PATH", "LIBRARY_PATH"]
            .iter()
            .filter_map(std::env::var_os)
            .flat_map(|v| std::env::split_paths(&v).collect::<Vec<_>>())
            .collect();
        LibclangSearch { libclang_path, llvm_prefix, library_dirs, root: PathBuf::from("/") }
    }

    /// Every libclang found, in clang-sys' order of preference of the places.
    pub fn find(&self) -> Vec<PathBuf> {
        if let Some(path) = &self.libclang_path {
            // A matching file itself, else a directory holding one.
            if let (Some(parent), Some(name)) = (path.parent(), path.file_name())
                && search_directory(parent).iter().any(|f| f.file_name() == Some(name))
            {
                return vec![path.clone()];
            }
            return search_directory(path);
        }
        let mut found = Vec::new();
        if let Some(prefix) = &self.llvm_prefix {
            for sub in ["bin", "lib", "lib64"] {
                found.extend(search_directory(&prefix.join(sub)));
            }
        }
        for dir in &self.library_dirs {
            found.extend(search_directory(dir));
        }
        let options =
            glob::MatchOptions { case_sensitive: false, require_literal_separator: true, ..Default::default() };
        let root = glob::Pattern::escape(&self.root.to_string_lossy());
        for pattern in LIBCLANG_DIRECTORIES {
            let pattern = format!("{}/{}", root.trim_end_matches('/'), pattern.trim_start_matches('/'));
            for dir in glob::glob_with(&pattern, options).into_iter().flatten().flatten().filter(|p| p.is_dir()) {
                found.extend(search_directory(&dir));
            }
        }
        found
    }
}

/// The libclang files in one directory (not below it) that are 64-bit ELF shared objects,
/// as clang-sys validates them.
fn search_directory(dir: &Path) -> Vec<PathBuf> {
    let options = glob::MatchOptions { require_literal_separator: true, ..Default::default() };
    let dir = glob::Pattern::escape(&dir.to_string_lossy());
    LIBCLANG_FILES
        .iter()
        .filter_map(|name| glob::glob_with(&format!("{dir}/{name}"), options).ok())
        .flatten()
        .flatten()
        .filter(|p| p.file_name().is_some_and(|n| !n.to_string_lossy().contains("-cpp.")))
        .filter(|p| elf_of_this_width(p))
        .collect()
}

/// The ELF class (byte 4 of the header) matches this build: 2 for 64 bits, 1 for 32.
fn elf_of_this_width(path: &Path) -> bool {
    use std::io::Read;
    let mut header = [0u8; 5];
    let class = if cfg!(target_pointer_width = "64") { 2 } else { 1 };
    std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut header)).is_ok()
        && header[..4] == *b"\x7fELF"
        && header[4] == class
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory under the system's temporary directory.
    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-libclang-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A file that starts as a 64-bit ELF object does.
    fn library(path: &Path) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, b"\x7fELF\x02\x01\x01\0rest of the header").unwrap();
    }

    fn search(root: &Path) -> LibclangSearch {
        LibclangSearch { libclang_path: None, llvm_prefix: None, library_dirs: vec![], root: root.to_path_buf() }
    }

    #[test]
    fn libclang_cpp_alone_counts_as_missing() {
        let root = temp("cpp");
        library(&root.join("usr/lib/x86_64-linux-gnu/libclang-cpp.so.14"));
        library(&root.join("usr/lib/llvm-14/lib/libclang-cpp.so"));
        assert!(search(&root).find().is_empty());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn an_empty_root_has_no_libclang() {
        let root = temp("empty");
        assert!(search(&root).find().is_empty());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn versioned_and_plain_names_count_as_present() {
        for (i, name) in ["libclang.so.1", "libclang-14.so", "libclang.so", "libclang-14.so.1"].iter().enumerate() {
            let root = temp(&format!("name{i}"));
            let file = root.join("usr/lib/llvm-14/lib").join(name);
            library(&file);
            library(&root.join("usr/lib/llvm-14/lib/libclang-cpp.so.14"));
            assert_eq!(search(&root).find(), vec![file], "{name}");
            let _ = std::fs::remove_dir_all(&root);
        }
    }

    #[test]
    fn every_system_pattern_is_searched() {
        let root = temp("patterns");
        let dirs = ["usr/local/llvm19/lib", "usr/local/lib64/a/b", "usr/local/lib/x", "usr/lib64", "usr/lib/x/y"];
        for dir in dirs {
            library(&root.join(dir).join("libclang.so.19"));
        }
        let found = search(&root).find();
        for dir in dirs {
            assert!(found.contains(&root.join(dir).join("libclang.so.19")), "{dir}: {found:?}");
        }
        // Only directories of the patterns: one level deeper is not searched.
        let deep = root.join("usr/lib/a/b/c/libclang.so");
        library(&deep);
        assert!(!search(&root).find().contains(&deep));
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn not_an_elf_object_of_this_width_is_refused() {
        let root = temp("elf");
        let dir = root.join("usr/lib");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("libclang.so"), b"INPUT(libclang.so.1)").unwrap();
        std::fs::write(dir.join("libclang.so.1"), b"\x7fELF\x01\x01\x01\0").unwrap();
        assert!(search(&root).find().is_empty());
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn libclang_path_is_the_only_place_when_set() {
        let root = temp("env");
        library(&root.join("usr/lib/libclang.so"));
        let own = root.join("opt/llvm [x]/lib");
        let file = own.join("libclang-18.so.18.1");
        library(&file);
        let mut s = search(&root);
        s.libclang_path = Some(own.clone());
        assert_eq!(s.find(), vec![file.clone()], "a directory, with glob characters in its name");
        s.libclang_path = Some(file.clone());
        assert_eq!(s.find(), vec![file.clone()], "the file itself");
        s.libclang_path = Some(root.join("nonexistent"));
        assert!(s.find().is_empty(), "nothing elsewhere is taken");
        s.libclang_path = Some(own.join("libclang-cpp.so.18"));
        library(&own.join("libclang-cpp.so.18"));
        assert!(s.find().is_empty(), "libclang-cpp named: no libclang, and nothing elsewhere");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn environment_directories_come_first() {
        let root = temp("dirs");
        let prefix = root.join("llvm");
        let ld = root.join("ld");
        library(&prefix.join("lib64/libclang.so"));
        library(&ld.join("libclang.so.20"));
        library(&root.join("usr/lib/libclang.so"));
        let mut s = search(&root);
        s.llvm_prefix = Some(prefix.clone());
        s.library_dirs = vec![ld.clone(), root.join("missing")];
        assert_eq!(
            s.find(),
            vec![prefix.join("lib64/libclang.so"), ld.join("libclang.so.20"), root.join("usr/lib/libclang.so")]
        );
        let _ = std::fs::remove_dir_all(&root);
    }
}
