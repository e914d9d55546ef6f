//! The README's generated blocks: the variable table build.rs makes from
//! modelDescription.xml, and the equation table of docs/equations.md.

/// The text between `<!-- {name}:begin -->` and `<!-- {name}:end -->`.
fn block<'a>(readme: &'a str, name: &str) -> &'a str {
    let begin = format!("<!-- {name}:begin -->\n");
    let end = format!("<!-- {name}:end -->");
    let start = readme.find(&begin).unwrap_or_else(|| panic!("README lacks the {name}:begin marker")) + begin.len();
    let stop = readme[start..].find(&end).unwrap_or_else(|| panic!("README lacks the {name}:end marker")) + start;
    &readme[start..stop]
}

fn assert_same(name: &str, in_readme: &str, source: &str) {
    if in_readme != source {
        let first_difference = in_readme
            .lines()
            .zip(source.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!("README: {a}\nsource: {b}"))
            .unwrap_or_else(|| "the tables differ in length".into());
        panic!("the README's {name} block is out of date; run `cargo xtask readme`.\n{first_difference}");
    }
}

#[test]
fn readme_variable_table_matches_the_model_description() {
    let generated = include_str!(concat!(env!("OUT_DIR"), "/variables.md"));
    assert_same("variables", block(include_str!("../README.md"), "variables"), generated);
}

#[test]
fn readme_equation_table_is_docs_equations_md() {
    let equations = include_str!("../docs/equations.md");
    assert_same("equations", block(include_str!("../README.md"), "equations"), equations);
}
