//! The platforms an FMU's binary can be built for: one table from Rust target triples to
//! FMI 2.0's platform folder and the library's file names, used by the packaging, the checks
//! and the merge of FMUs built on several machines.

use crate::Result;
use std::process::Command;

/// One row of [`PLATFORMS`]: the Rust targets of one FMI platform folder.
#[derive(Debug, PartialEq)]
pub struct Platform {
    /// The target triples: one triple, or a prefix ending in `*`.
    pub triples: &'static str,
    /// The folder under `binaries/` (FMI 2.0, 2.3 "FMU Distribution").
    pub folder: &'static str,
    /// FMI 3.0's platform tuple, its folder under `binaries/` (FMI 3.0, 2.5.1.4).
    pub fmi3_folder: &'static str,
    /// The shared library's extension, without the dot.
    pub extension: &'static str,
    /// What cargo puts before a cdylib's name (`libieha.so`, but `ieha.dll`).
    pub cdylib_prefix: &'static str,
    /// An ELF library, whose exported symbols the checks read.
    pub elf: bool,
}

/// The platforms by target, with their FMI 2.0 folder and FMI 3.0 tuple. musl's Linux targets
/// are left out: a musl library loaded into a glibc importer brings a second C library. The
/// platforms only FMI 3.0 has (`aarch64-linux`, `aarch64-darwin`) are one row each once the
/// FMI 2.0 FMU can leave them out.
pub const PLATFORMS: [Platform; 5] = [
    Platform {
        triples: "x86_64-unknown-linux-gnu",
        folder: "linux64",
        fmi3_folder: "x86_64-linux",
        extension: "so",
        cdylib_prefix: "lib",
        elf: true,
    },
    Platform {
        triples: "x86_64-pc-windows-*",
        folder: "win64",
        fmi3_folder: "x86_64-windows",
        extension: "dll",
        cdylib_prefix: "",
        elf: false,
    },
    Platform {
        triples: "x86_64-apple-darwin",
        folder: "darwin64",
        fmi3_folder: "x86_64-darwin",
        extension: "dylib",
        cdylib_prefix: "lib",
        elf: false,
    },
    Platform {
        triples: "i686-unknown-linux-gnu",
        folder: "linux32",
        fmi3_folder: "x86-linux",
        extension: "so",
        cdylib_prefix: "lib",
        elf: true,
    },
    Platform {
        triples: "i686-pc-windows-*",
        folder: "win32",
        fmi3_folder: "x86-windows",
        extension: "dll",
        cdylib_prefix: "",
        elf: false,
    },
];

impl Platform {
    fn matches(&self, triple: &str) -> bool {
        match self.triples.strip_suffix('*') {
            Some(prefix) => triple.starts_with(prefix) && triple.len() > prefix.len(),
            None => triple == self.triples,
        }
    }

    /// The binary's path in the archive: `binaries/<folder>/<modelIdentifier>.<extension>`.
    pub fn binary(&self, identifier: &str) -> String {
        format!("binaries/{}/{identifier}.{}", self.folder, self.extension)
    }

    /// The binary's path in an FMI 3.0 archive: `binaries/<tuple>/<modelIdentifier>.<extension>`.
    pub fn binary3(&self, identifier: &str) -> String {
        format!("binaries/{}/{identifier}.{}", self.fmi3_folder, self.extension)
    }

    /// The file name cargo gives the cdylib of the library target `lib_name`.
    pub fn cdylib_file(&self, lib_name: &str) -> String {
        format!("{}{lib_name}.{}", self.cdylib_prefix, self.extension)
    }
}

/// The platform of a target triple, or an error naming the triples there are.
pub fn for_triple(triple: &str) -> Result<&'static Platform> {
    PLATFORMS.iter().find(|p| p.matches(triple)).ok_or_else(|| {
        let known: Vec<_> = PLATFORMS.iter().map(|p| format!("{} ({})", p.triples, p.folder)).collect();
        format!("no FMI 2.0 platform for the target {triple}; the FMU builds for {}", known.join(", "))
    })
}

/// The platform of a folder under `binaries/`.
pub fn for_folder(folder: &str) -> Option<&'static Platform> {
    PLATFORMS.iter().find(|p| p.folder == folder)
}

/// The platform of an FMI 3.0 platform tuple.
pub fn for_fmi3_folder(folder: &str) -> Option<&'static Platform> {
    PLATFORMS.iter().find(|p| p.fmi3_folder == folder)
}

/// What a build is for: the host, as cargo builds by default (into target/release), or a
/// target given with `--target` (into target/<triple>/release).
#[derive(Debug)]
pub struct BuildTarget {
    /// The triple for cargo's `--target`; `None` for the host.
    pub triple: Option<String>,
    pub platform: &'static Platform,
}

impl BuildTarget {
    /// The host rustc builds for by default.
    pub fn host() -> Result<BuildTarget> {
        let out = rustc().arg("-vV").output().map_err(|e| format!("cannot run rustc -vV: {e}"))?;
        let text = String::from_utf8_lossy(&out.stdout);
        let host = text.lines().find_map(|l| l.strip_prefix("host: ")).ok_or("rustc -vV names no host")?;
        Ok(BuildTarget { triple: None, platform: for_triple(host.trim())? })
    }

    /// `triple`, if the table has it and the toolchain has its standard library.
    pub fn named(triple: &str) -> Result<BuildTarget> {
        let platform = for_triple(triple)?;
        let out = rustc()
            .args(["--print", "target-libdir", "--target", triple])
            .output()
            .map_err(|e| format!("cannot run rustc: {e}"))?;
        let libdir = String::from_utf8_lossy(&out.stdout).trim().to_string();
        if !out.status.success() || libdir.is_empty() || !std::path::Path::new(&libdir).is_dir() {
            return Err(format!(
                "the Rust target {triple} is not installed in this toolchain; install it with `rustup target add {triple}`"
            ));
        }
        Ok(BuildTarget { triple: Some(triple.to_string()), platform })
    }

    /// cargo's arguments for this target.
    pub fn cargo_args(&self) -> Vec<&str> {
        self.triple.as_deref().map_or_else(Vec::new, |t| vec!["--target", t])
    }
}

/// The rustc cargo runs (RUSTC when set; rustup's proxy keeps the xtask's toolchain).
fn rustc() -> Command {
    Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_triple_of_the_fmi2_platforms_names_its_folder_and_files() {
        let cases = [
            ("x86_64-unknown-linux-gnu", "binaries/linux64/ieha.so", "libieha.so"),
            ("x86_64-pc-windows-msvc", "binaries/win64/ieha.dll", "ieha.dll"),
            ("x86_64-pc-windows-gnu", "binaries/win64/ieha.dll", "ieha.dll"),
            ("x86_64-apple-darwin", "binaries/darwin64/ieha.dylib", "libieha.dylib"),
            ("i686-unknown-linux-gnu", "binaries/linux32/ieha.so", "libieha.so"),
            ("i686-pc-windows-msvc", "binaries/win32/ieha.dll", "ieha.dll"),
        ];
        for (triple, binary, cdylib) in cases {
            let platform = for_triple(triple).unwrap();
            assert_eq!((platform.binary("ieha").as_str(), platform.cdylib_file("ieha").as_str()), (binary, cdylib));
        }
        assert_eq!(for_triple("x86_64-apple-darwin").unwrap().binary("monopod"), "binaries/darwin64/monopod.dylib");
    }

    #[test]
    fn other_triples_are_refused_with_the_list() {
        for triple in ["aarch64-unknown-linux-gnu", "x86_64-unknown-linux-musl", "x86_64-pc-windows-", "x86_64"] {
            let e = for_triple(triple).unwrap_err();
            assert!(e.contains(triple) && e.contains("x86_64-pc-windows-* (win64)"), "{e}");
        }
    }

    #[test]
    fn folders_are_unique_and_found_back() {
        for p in &PLATFORMS {
            assert_eq!(for_folder(p.folder), Some(p));
        }
        assert_eq!(for_folder("aarch64-linux"), None);
    }

    #[test]
    fn a_target_the_toolchain_lacks_says_how_to_install_it() {
        // No toolchain has std for this one unless someone installed it: then it is not lacking.
        let triple = "i686-pc-windows-gnu";
        match BuildTarget::named(triple) {
            Ok(t) => assert_eq!(t.triple.as_deref(), Some(triple)),
            Err(e) => {
                assert_eq!(e.lines().count(), 1, "{e}");
                assert!(e.contains(&format!("`rustup target add {triple}`")), "{e}");
            }
        }
        assert!(BuildTarget::named("aarch64-apple-darwin").unwrap_err().contains("no FMI 2.0 platform"));
    }

    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    #[test]
    fn the_host_here_is_linux64() {
        let host = BuildTarget::host().unwrap();
        assert!(host.triple.is_none() && host.cargo_args().is_empty());
        assert_eq!(host.platform.folder, "linux64");
    }
}
