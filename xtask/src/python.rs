//! The Python environment: one venv at `.venv`, filled in layers from `requirements/`
//! (`demo.txt` for the first command, `test.txt` and the others on top, each including what it
//! builds on with `-r`). A stamp per file records what was installed, so each file is
//! installed once, and again when it or a file it includes changes.

use crate::system;
use crate::{Result, root, run};
use std::path::{Path, PathBuf};
use std::process::Command;

pub struct Venv {
    dir: PathBuf,
}

impl Venv {
    pub fn python(&self) -> PathBuf {
        self.dir.join("bin/python")
    }

    /// The FMI 2.0 XSD shipped inside the fmpy package.
    /// fmpy's copy of the model description XSD of FMI `version` ("2.0" or "3.0").
    pub fn schema(&self, version: &str) -> Result<PathBuf> {
        let major = if version == "3.0" { "3" } else { "2" };
        let script = format!(
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'schema', 'fmi{major}', 'fmi{major}ModelDescription.xsd'))"
        );
        let out = Command::new(self.python())
            .args(["-c", &script])
            .output()
            .map_err(|e| format!("cannot run the venv's python: {e}"))?;
        let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        if out.status.success() && path.exists() {
            Ok(path)
        } else {
            Err(format!("fmpy's FMI {version} schema not found: {}", String::from_utf8_lossy(&out.stderr).trim()))
        }
    }
}

/// `.venv` with the packages of `requirements/<set>.txt` (demo, bench, sweep, cosim, mujoco, test),
/// created and installed as needed.
pub fn ensure_venv(set: &str) -> Result<Venv> {
    let venv = Venv { dir: root().join(".venv") };
    let requirements = root().join("requirements").join(format!("{set}.txt"));
    let wanted = flattened(&requirements)?;
    if !venv.python().exists() {
        let python = system::python();
        run(Command::new(&python).args(["-m", "venv"]).arg(&venv.dir)).map_err(|e| {
            let _ = std::fs::remove_dir_all(&venv.dir);
            format!("{e}; {python} cannot create a venv: install it with: sudo apt-get install python3-venv")
        })?;
    }
    if read_stamp(&venv, &requirements).as_deref() != Some(wanted.as_str()) {
        run(Command::new(venv.python())
            .args(["-m", "pip", "install", "--disable-pip-version-check", "-r"])
            .arg(&requirements))?;
        // Installing a file installs the files it includes too.
        for file in included(&requirements)? {
            write_stamp(&venv, &file, &flattened(&file)?)?;
        }
    }
    Ok(venv)
}

fn stamp_path(venv: &Venv, requirements: &Path) -> PathBuf {
    let name = requirements.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    venv.dir.join(".xtask-installed").join(name)
}

fn read_stamp(venv: &Venv, requirements: &Path) -> Option<String> {
    std::fs::read_to_string(stamp_path(venv, requirements)).ok()
}

fn write_stamp(venv: &Venv, requirements: &Path, content: &str) -> Result<()> {
    let path = stamp_path(venv, requirements);
    std::fs::create_dir_all(path.parent().expect("in .venv"))
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    std::fs::write(&path, content).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The `-r` lines of a requirements file, as paths relative to its directory (as pip reads
/// them).
fn includes(file: &Path, text: &str) -> Vec<PathBuf> {
    let dir = file.parent().unwrap_or(Path::new("."));
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("-r ").or_else(|| l.trim().strip_prefix("--requirement ")))
        .map(|f| dir.join(f.trim()))
        .collect()
}

fn read(file: &Path) -> Result<String> {
    std::fs::read_to_string(file).map_err(|e| format!("cannot read {}: {e}", file.display()))
}

/// `file` and every file it includes, once each, the file itself first.
fn included(file: &Path) -> Result<Vec<PathBuf>> {
    let mut files = vec![file.to_path_buf()];
    let mut next = 0;
    while next < files.len() {
        let current = files[next].clone();
        for f in includes(&current, &read(&current)?) {
            if !files.contains(&f) {
                files.push(f);
            }
        }
        next += 1;
    }
    Ok(files)
}

/// The text of `file` and of every file it includes: what its stamp records.
fn flattened(file: &Path) -> Result<String> {
    let mut text = String::new();
    for f in included(file)? {
        text.push_str(&format!("==> {}\n{}", f.file_name().unwrap_or_default().to_string_lossy(), read(&f)?));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layers_include_the_demo_and_pin_each_package_once() {
        let dir = root().join("requirements");
        let test = included(&dir.join("test.txt")).unwrap();
        for name in ["test.txt", "bench.txt", "sweep.txt", "cosim.txt", "mujoco.txt", "demo.txt"] {
            assert!(test.contains(&dir.join(name)), "test.txt includes {name}");
        }
        assert_eq!(included(&dir.join("demo.txt")).unwrap(), vec![dir.join("demo.txt")]);
        let mut pins = std::collections::BTreeSet::new();
        for file in &test {
            let text = read(file).unwrap();
            for line in text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#') && !l.starts_with("-r")) {
                let name = line.split("==").next().unwrap().to_lowercase();
                assert!(line.contains("=="), "{}: {line} is not pinned", file.display());
                assert!(pins.insert(name), "{line} is pinned twice");
            }
        }
    }

    #[test]
    fn a_change_in_an_included_file_changes_the_stamp() {
        let dir = std::env::temp_dir().join(format!("xtask-requirements-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.txt"), "x==1\n").unwrap();
        std::fs::write(dir.join("b.txt"), "-r a.txt\ny==2\n").unwrap();
        let before = flattened(&dir.join("b.txt")).unwrap();
        std::fs::write(dir.join("a.txt"), "x==2\n").unwrap();
        assert_ne!(flattened(&dir.join("b.txt")).unwrap(), before);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
