//! The validation report: every check passes, and `docs/validation.md` holds exactly the
//! numbers computed now (regenerate with `evdyn_tests::validation::COMMAND`).

use evdyn_tests::validation::{self, PAPER_CASES};

#[test]
fn every_check_passes_and_docs_validation_md_is_current() {
    let cases: Vec<_> = PAPER_CASES.iter().map(|n| validation::paper_case(n)).collect();
    let sections = validation::sections(&cases);
    for s in &sections {
        for c in &s.checks {
            assert!(
                c.pass,
                "{}: {} = {} (expected {}, {})",
                s.title, c.quantity, c.measured, c.expected, c.tolerance
            );
        }
    }
    let md = validation::markdown(&sections, &cases);
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/validation.md");
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == md,
        "docs/validation.md differs from the numbers computed now; regenerate it with: {}",
        validation::COMMAND
    );
    // each paper case has its figure, drawn by the report's plotting code
    for c in &cases {
        let svg = validation::figure(c).unwrap();
        // four panels, each with the run (red) and its twin (grey), lines and legend marks
        assert_eq!(svg.matches("stroke=\"#C81E1E\"").count(), 8, "{}", c.name);
        assert_eq!(svg.matches("stroke=\"#6E6E6E\"").count(), 8, "{}", c.name);
    }
}
