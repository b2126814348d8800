//! The model-language example in README.md is a valid model.

#[test]
fn the_readme_model_example_loads() {
    let readme = include_str!("../README.md");
    let start = readme
        .find("```qov\n")
        .expect("a ```qov block in README.md")
        + "```qov\n".len();
    let end = start + readme[start..].find("```").expect("the block ends");
    let model =
        qov::load("README.md", &readme[start..end]).unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(model.dof_count(), 2);
    assert_eq!(model.actuators.len(), 1);
}

#[test]
fn the_readme_library_example_is_the_crate_root_doc_test() {
    let readme = include_str!("../README.md");
    let start = readme
        .find("```rust\nuse qov::")
        .expect("the library example in README.md")
        + 8;
    let end = start + readme[start..].find("```").expect("the block ends");
    let example: Vec<&str> = readme[start..end].lines().collect();
    let lib: Vec<&str> = include_str!("../src/lib.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .collect();
    let at = lib
        .iter()
        .position(|l| *l == example[0])
        .expect("the crate-root doc test has the README's first line");
    assert_eq!(&lib[at..at + example.len()], &example[..]);
}
