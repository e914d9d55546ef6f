//! The README's variable table is the one build.rs generates from modelDescription.xml.

#[test]
fn readme_variable_table_matches_the_model_description() {
    let generated = include_str!(concat!(env!("OUT_DIR"), "/variables.md"));
    let readme = include_str!("../README.md");
    let begin = "<!-- variables:begin -->\n";
    let end = "<!-- variables:end -->";
    let start = readme.find(begin).expect("README lacks the variables:begin marker") + begin.len();
    let stop = readme[start..].find(end).expect("README lacks the variables:end marker") + start;
    let in_readme = &readme[start..stop];
    if in_readme != generated {
        let first_difference = in_readme
            .lines()
            .zip(generated.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!("README:    {a}\ngenerated: {b}"))
            .unwrap_or_else(|| "the tables differ in length".into());
        panic!(
            "the README's variable table is out of date; copy target/*/build/ieha-*/out/variables.md between the markers.\n{first_difference}"
        );
    }
}
