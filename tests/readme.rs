//! The README's copy of the custom-mechanism program is the example file
//! itself (which CI runs), so the documented program cannot go stale.

#[test]
fn readme_shows_the_custom_mechanism_example_verbatim() {
    let readme = include_str!("../README.md");
    let program = include_str!("../examples/custom_mechanism.rs");
    assert!(
        readme.contains(&format!("```rust\n{program}```")),
        "README.md's Rust program differs from examples/custom_mechanism.rs: paste the file again"
    );
}
