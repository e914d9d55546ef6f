//! `cargo xtask fmu --merge`: one FMU from FMUs of the same model built on several machines,
//! each adding the binary folder of its platform. The model descriptions must be the same
//! but for the generation date, and a platform given twice must be the same bytes.

use crate::platform::{PLATFORMS, Platform};
use crate::{Result, check, package};
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};

/// An FMU's archive as read: its name for the messages and its entries in archive order.
pub struct Archive {
    pub name: String,
    pub entries: Vec<(String, Vec<u8>)>,
}

impl Archive {
    pub fn read(path: &Path) -> Result<Archive> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Archive::from_bytes(&path.display().to_string(), &bytes)
    }

    pub fn from_bytes(name: &str, bytes: &[u8]) -> Result<Archive> {
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| format!("{name}: {e}"))?;
        let mut entries = Vec::new();
        for i in 0..zip.len() {
            let mut file = zip.by_index(i).map_err(|e| format!("{name}: {e}"))?;
            let entry = file.name().map_err(|e| format!("{name}: {e}"))?.into_owned();
            let mut data = Vec::new();
            file.read_to_end(&mut data).map_err(|e| format!("{name}: {entry}: {e}"))?;
            entries.push((entry, data));
        }
        Ok(Archive { name: name.to_string(), entries })
    }

    fn entry(&self, name: &str) -> Option<&[u8]> {
        self.entries.iter().find(|(n, _)| n == name).map(|(_, d)| d.as_slice())
    }

    fn model_description(&self) -> Result<String> {
        let xml =
            self.entry("modelDescription.xml").ok_or_else(|| format!("{} has no modelDescription.xml", self.name))?;
        String::from_utf8(xml.to_vec()).map_err(|_| format!("{}: modelDescription.xml is not UTF-8", self.name))
    }

    /// The entries of one platform's folder.
    fn folder(&self, platform: &Platform) -> Vec<&(String, Vec<u8>)> {
        let prefix = format!("binaries/{}/", platform.folder);
        self.entries.iter().filter(|(n, _)| n.starts_with(&prefix)).collect()
    }
}

/// `--merge A.fmu B.fmu ... [-o OUT]`: the FMUs to merge and where the result goes (the
/// first FMU when no `-o` is given).
pub fn parse(args: &[&str]) -> Result<(Vec<PathBuf>, PathBuf)> {
    let mut inputs = Vec::new();
    let mut out = None;
    let mut args = args.iter();
    while let Some(&arg) = args.next() {
        match arg {
            "-o" => out = Some(PathBuf::from(args.next().ok_or("-o needs the path of the merged FMU")?)),
            _ => inputs.push(PathBuf::from(arg)),
        }
    }
    if inputs.len() < 2 {
        return Err("--merge needs two FMUs or more: cargo xtask fmu --merge A.fmu B.fmu [-o OUT.fmu]".into());
    }
    let out = out.unwrap_or_else(|| inputs[0].clone());
    Ok((inputs, out))
}

/// `cargo xtask fmu --merge`: reads, merges, checks and writes.
pub fn command(args: &[&str]) -> Result<()> {
    let (inputs, out) = parse(args)?;
    let archives = inputs.iter().map(|p| Archive::read(p)).collect::<Result<Vec<_>>>()?;
    let (bytes, platforms) = merge(&archives)?;
    package::write_atomically(&out, &bytes)?;
    let folders: Vec<_> = platforms.iter().map(|p| p.folder).collect();
    eprintln!("xtask: wrote {} with binaries for {}", out.display(), folders.join(", "));
    Ok(())
}

/// The model description without its generationDateAndTime attribute, which differs from one
/// build to the next; the lines stay where they were.
fn undated(xml: &str) -> String {
    const ATTRIBUTE: &str = "generationDateAndTime=\"";
    let Some(start) = xml.find(ATTRIBUTE) else { return xml.to_string() };
    let value = start + ATTRIBUTE.len();
    let end = xml[value..].find('"').map_or(xml.len(), |i| value + i + 1);
    format!("{}{}", &xml[..start], &xml[end..])
}

/// Refuses `other` unless it describes the same model as `first`: the same GUID, and the
/// same model description but for the generation date.
fn same_model(first: &Archive, other: &Archive) -> Result<String> {
    let (a, b) = (first.model_description()?, other.model_description()?);
    let (da, db) = (check::model_description(&a)?, check::model_description(&b)?);
    if da.guid != db.guid {
        return Err(format!(
            "{} and {} are different models: GUID {} and {}; build both from the same sources",
            first.name, other.name, da.guid, db.guid
        ));
    }
    let (ua, ub) = (undated(&a), undated(&b));
    if ua != ub {
        let shorter = ua.lines().count().min(ub.lines().count());
        let line = ua.lines().zip(ub.lines()).position(|(x, y)| x != y).unwrap_or(shorter) + 1;
        return Err(format!(
            "{} and {} have the same GUID but their modelDescription.xml differ (beyond generationDateAndTime) \
             from line {line}",
            first.name, other.name
        ));
    }
    Ok(da.identifier)
}

/// Each platform's binary folder and the FMU it comes from, in the table's order; a folder in
/// two FMUs must be byte-identical.
fn binaries<'a>(archives: &'a [Archive], identifier: &str) -> Result<Vec<(&'static Platform, &'a Archive)>> {
    let mut binaries: Vec<(&'static Platform, &Archive)> = Vec::new();
    for archive in archives {
        let names: BTreeSet<String> = archive.entries.iter().map(|(n, _)| n.clone()).collect();
        for platform in check::platforms(&names, identifier).map_err(|e| format!("{}: {e}", archive.name))? {
            match binaries.iter().find(|(p, _)| *p == platform) {
                Some((_, earlier)) if earlier.folder(platform) != archive.folder(platform) => {
                    return Err(format!(
                        "{} and {} both have binaries/{} and they differ: give each platform from one build",
                        earlier.name, archive.name, platform.folder
                    ));
                }
                Some(_) => {}
                None => binaries.push((platform, archive)),
            }
        }
    }
    binaries.sort_by_key(|(p, _)| PLATFORMS.iter().position(|q| q == *p));
    Ok(binaries)
}

/// The merged archive and its platforms: the first FMU's model description, every platform's
/// binary folder, then the first FMU's other files and those only later FMUs have (the step
/// demo's plot); of a file two FMUs have with different bytes, the one given first is kept,
/// with a warning. The binaries' symbols are not read again (`cargo xtask check` does).
pub fn merge(archives: &[Archive]) -> Result<(Vec<u8>, Vec<&'static Platform>)> {
    let first = archives.first().ok_or("nothing to merge")?;
    let mut identifier = String::new();
    for other in archives {
        identifier = same_model(first, other)?;
    }
    let mut entries: Vec<(String, Vec<u8>)> = vec![("modelDescription.xml".into(), first.model_description()?.into())];
    for (platform, archive) in binaries(archives, &identifier)? {
        entries.extend(archive.folder(platform).into_iter().cloned());
    }
    for archive in archives {
        let others = archive.entries.iter().filter(|(n, _)| n != "modelDescription.xml" && !n.starts_with("binaries/"));
        for (name, data) in others {
            match entries.iter().find(|(n, _)| n == name) {
                Some((_, kept)) if kept != data => {
                    eprintln!(
                        "xtask: warning: {name} differs in {}; the merged FMU keeps the one given first",
                        archive.name
                    );
                }
                Some(_) => {}
                None => entries.push((name.clone(), data.clone())),
            }
        }
    }
    let bytes = package::zip_entries(&entries)?;
    let with_plot = entries.iter().any(|(n, _)| n == "documentation/step_response.png");
    let platforms = check::archive(&bytes, &identifier, with_plot)?;
    Ok((bytes, platforms))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{GUID, entries, model_description};

    fn fmu(name: &str, xml: &str, binaries: &[(&str, &[u8])], extra: &[(&str, &[u8])]) -> Archive {
        Archive::from_bytes(name, &package::zip_entries(&entries(xml, binaries, extra)).unwrap()).unwrap()
    }

    fn linux(date: &str) -> Archive {
        fmu("linux.fmu", &model_description(GUID, date, "x"), &[("linux64", b"\x7fELF so")], &[])
    }

    #[test]
    fn binaries_of_two_machines_make_one_fmu() {
        let windows = || {
            let xml = model_description(GUID, "2026-12-24T08:00:00Z", "x");
            let mut fmu =
                fmu("windows.fmu", &xml, &[("win64", b"MZ dll")], &[("documentation/step_response.png", b"png")]);
            fmu.entries.iter_mut().find(|(n, _)| n == "documentation/index.html").unwrap().1 = b"<p>w</p>".to_vec();
            fmu
        };
        let (bytes, platforms) = merge(&[linux("2026-12-23T22:00:00Z"), windows()]).unwrap();
        let folders: Vec<_> = platforms.iter().map(|p| p.folder).collect();
        assert_eq!(folders, ["linux64", "win64"]);
        let merged = Archive::from_bytes("merged", &bytes).unwrap();
        let names: Vec<_> = merged.entries.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names[..3], ["modelDescription.xml", "binaries/linux64/t.so", "binaries/win64/t.dll"]);
        assert!(names.contains(&"documentation/step_response.png"));
        assert_eq!(merged.entry("binaries/win64/t.dll"), Some(&b"MZ dll"[..]));
        assert!(merged.model_description().unwrap().contains("2026-12-23T22:00:00Z"), "the first FMU's description");
        assert_eq!(merged.entry("documentation/index.html"), Some(&b"<p>t</p>"[..]), "the first FMU's page");
        let (_, platforms) = merge(&[windows(), linux("2026-12-23T22:00:00Z")]).unwrap();
        assert_eq!(platforms.iter().map(|p| p.folder).collect::<Vec<_>>(), folders, "the table's order");
    }

    /// An FMU of `t` built later, with one binary.
    fn later(name: &str, guid: &str, description: &str, binary: (&str, &[u8])) -> Archive {
        fmu(name, &model_description(guid, "2026-12-24T00:00:00Z", description), &[binary], &[])
    }

    /// Why the Linux FMU and `other` cannot be merged.
    fn refusal(other: Archive) -> String {
        merge(&[linux("2026-12-23T22:00:00Z"), other]).unwrap_err()
    }

    #[test]
    fn another_guid_is_refused() {
        let e = refusal(later("windows.fmu", "{8c4e810f-3df3-4a00-8276-176fa3c9f001}", "x", ("win64", b"MZ")));
        assert!(e.contains("different models: GUID") && e.contains("windows.fmu"), "{e}");
    }

    #[test]
    fn another_model_description_under_the_same_guid_is_refused() {
        let e = refusal(later("windows.fmu", GUID, "y", ("win64", b"MZ")));
        assert!(e.contains("modelDescription.xml differ") && e.contains("from line 6"), "{e}");
    }

    #[test]
    fn a_platform_twice_must_be_the_same_bytes() {
        let again = later("again.fmu", GUID, "x", ("linux64", b"\x7fELF so"));
        let (_, platforms) = merge(&[linux("2026-12-23T22:00:00Z"), again]).unwrap();
        assert_eq!(platforms.len(), 1);
        let e = refusal(later("rebuilt.fmu", GUID, "x", ("linux64", b"\x7fELF 2")));
        assert!(e.contains("both have binaries/linux64 and they differ"), "{e}");
    }

    #[test]
    fn a_binary_not_named_after_the_model_is_refused() {
        let mut odd = later("odd.fmu", GUID, "x", ("win64", b"MZ"));
        odd.entries.iter_mut().find(|(n, _)| n.starts_with("binaries/")).unwrap().0 = "binaries/win64/libt.dll".into();
        let e = refusal(odd);
        assert!(e.contains("odd.fmu") && e.contains("binaries/win64/t.dll"), "{e}");
    }

    #[test]
    fn the_command_line_takes_two_fmus_or_more_and_an_output() {
        let (inputs, out) = parse(&["a.fmu", "b.fmu", "-o", "all.fmu"]).unwrap();
        assert_eq!((inputs, out), (vec![PathBuf::from("a.fmu"), PathBuf::from("b.fmu")], PathBuf::from("all.fmu")));
        assert_eq!(parse(&["a.fmu", "b.fmu"]).unwrap().1, PathBuf::from("a.fmu"));
        assert!(parse(&["a.fmu"]).unwrap_err().contains("two FMUs or more"));
        assert!(parse(&["a.fmu", "b.fmu", "-o"]).is_err());
    }

    #[test]
    fn the_generation_date_alone_is_left_out_of_the_comparison() {
        let xml = model_description(GUID, "2026-12-23T22:00:00Z", "x");
        assert_eq!(undated(&xml), undated(&model_description(GUID, "2027-01-01T00:00:00Z", "x")));
        assert!(!undated(&xml).contains("generationDateAndTime") && !undated(&xml).contains("2026"));
        assert_eq!(undated(&xml).lines().count(), xml.lines().count());
    }
}
