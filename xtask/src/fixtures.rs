//! Small FMUs of a model `t` for the unit tests of the packaging, the checks and the merge:
//! a model description rust-fmi's parser accepts, and archive entries around binaries whose
//! bytes stand in for libraries built on other machines.

use crate::{check, platform};

pub const GUID: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";

/// The model description of `t`, with one output whose description is given; no
/// generationDateAndTime when `date` is empty (as the sources leave it out).
pub fn model_description(guid: &str, date: &str, description: &str) -> String {
    let date = if date.is_empty() { String::new() } else { format!("\n  generationDateAndTime=\"{date}\"") };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"t\" \
         guid=\"{guid}\"{date} variableNamingConvention=\"structured\">\n\
         <CoSimulation modelIdentifier=\"t\"/>\n<ModelVariables>\n\
         <ScalarVariable name=\"x\" valueReference=\"0\" description=\"{description}\" causality=\"output\" \
         variability=\"continuous\"><Real/></ScalarVariable>\n</ModelVariables>\n\
         <ModelStructure><Outputs><Unknown index=\"1\"/></Outputs></ModelStructure>\n</fmiModelDescription>\n"
    )
}

/// The entries of an FMU of `t`: the model description, one binary per platform folder
/// given, the documentation and licenses, then `extra`.
pub fn entries(xml: &str, binaries: &[(&str, &[u8])], extra: &[(&str, &[u8])]) -> Vec<(String, Vec<u8>)> {
    let mut entries = vec![("modelDescription.xml".to_string(), xml.as_bytes().to_vec())];
    for (folder, bytes) in binaries {
        entries.push((platform::for_folder(folder).unwrap().binary("t"), bytes.to_vec()));
    }
    entries.push(("documentation/index.html".into(), b"<p>t</p>".to_vec()));
    entries.extend(check::LICENSE_FILES.map(|f| (f.to_string(), f.as_bytes().to_vec())));
    entries.extend(extra.iter().map(|(n, d)| (n.to_string(), d.to_vec())));
    entries
}

/// The entry names of a zip archive, in archive order.
pub fn names(archive: &[u8]) -> Vec<String> {
    let zip = zip::ZipArchive::new(std::io::Cursor::new(archive)).unwrap();
    zip.file_names().map(|n| n.unwrap().into_owned()).collect()
}
