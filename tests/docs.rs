//! The generated documentation is current: docs/variables.md is the page build.rs makes from
//! modelDescription.xml (`cargo xtask docs` rewrites it).

#[test]
fn docs_variables_md_is_the_page_generated_from_the_model_description() {
    let generated = include_str!(concat!(env!("OUT_DIR"), "/variables.md"));
    let committed = include_str!("../docs/variables.md");
    if committed != generated {
        let first_difference = committed
            .lines()
            .zip(generated.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!("docs/variables.md: {a}\ngenerated:         {b}"))
            .unwrap_or_else(|| "the pages differ in length".into());
        panic!("docs/variables.md is out of date; run `cargo xtask docs`.\n{first_difference}");
    }
}
