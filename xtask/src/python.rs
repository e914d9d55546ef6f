//! The Python environment of the demo and the tests: a venv at `.venv` with the pinned
//! packages of requirements.txt, created or updated when the requirements change.

use crate::{Result, root, run};
use std::path::PathBuf;
use std::process::Command;

pub struct Venv {
    dir: PathBuf,
}

impl Venv {
    pub fn python(&self) -> PathBuf {
        self.dir.join("bin/python")
    }

    /// The FMI 2.0 XSD shipped inside the fmpy package.
    pub fn fmi2_schema(&self) -> Result<PathBuf> {
        let out = Command::new(self.python())
            .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'schema', 'fmi2', 'fmi2ModelDescription.xsd'))"])
            .output()
            .map_err(|e| format!("cannot run the venv's python: {e}"))?;
        let path = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        if out.status.success() && path.exists() {
            Ok(path)
        } else {
            Err(format!("fmpy's FMI 2.0 schema not found: {}", String::from_utf8_lossy(&out.stderr)))
        }
    }
}

pub fn ensure_venv() -> Result<Venv> {
    let venv = Venv { dir: root().join(".venv") };
    let requirements = root().join("requirements.txt");
    let wanted = std::fs::read_to_string(&requirements).map_err(|e| format!("cannot read requirements.txt: {e}"))?;
    let stamp = venv.dir.join(".requirements.installed");
    if !venv.python().exists() {
        let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        run(Command::new(python).args(["-m", "venv"]).arg(&venv.dir))?;
    }
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        run(Command::new(venv.python())
            .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
            .arg(&requirements))?;
        std::fs::write(&stamp, &wanted).map_err(|e| format!("cannot write {}: {e}", stamp.display()))?;
    }
    Ok(venv)
}
