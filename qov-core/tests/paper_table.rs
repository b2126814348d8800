//! The 7-DOF model's state-space matrices against the table of `docs/paper-model.md` (Eq. (9)).

use qov_core::assembly::{SymMatrix, SymbolicSystem, assemble};
use std::collections::BTreeMap;

const QUARTER_7DOF: &str = include_str!("../../models/quarter-7dof.qov");

/// The nonzero entries of A as printed in paper-model.md, copied verbatim (the paper writes no spaces
/// inside an entry; a line starting with `x` continues the row above).
const PAPER_A: &str = "
row  1: x2 = 1
row  2: x1 = -k1/m1            x2 = -c1/m1            x7 = k1/m1      x8 = c1/m1
row  3: x4 = 1
row  4: x3 = -k3/m3            x4 = -c3/m3            x5 = k3/m3      x6 = c3/m3
row  5: x6 = 1
row  6: x3 = k3/m2   x4 = c3/m2   x5 = -(k2+k3)/m2   x6 = -(c2+c3)/m2   x7 = k2/m2   x8 = c2/m2
row  7: x8 = 1
row  8: x1 = k1/m4   x2 = c1/m4   x5 = k2/m4   x6 = c2/m4
        x7 = -(k1+k2+k4)/m4   x8 = -(c1+c2+c4)/m4   x9 = k4/m4   x10 = c4/m4
row  9: x10 = 1
row 10: x7 = k4/mst  x8 = c4/mst  x9 = -(k4+kst)/mst  x10 = -(c4+cst)/mst  x11 = kst/mst  x12 = cst/mst
row 11: x12 = 1
row 12: x9 = kst/msp x10 = cst/msp x11 = -(ksp+kst)/msp x12 = -(csp+cst)/msp x13 = ksp/msp x14 = csp/msp
row 13: x14 = 1
row 14: x11 = ksp/mu x12 = csp/mu  x13 = -(ksp+kt)/mu   x14 = -csp/mu
";

fn system() -> SymbolicSystem {
    let model =
        qov_core::load("quarter-7dof.qov", QUARTER_7DOF).expect("the built-in 7-DOF model loads");
    assemble(&model).expect("the 7-DOF model assembles")
}

fn state_columns(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("x{i}")).collect()
}

/// Parses the paper's table into ((row, col) 1-based) -> entry text.
fn paper_entries(table: &str) -> BTreeMap<(usize, usize), String> {
    let mut out = BTreeMap::new();
    let mut row = 0;
    for line in table.lines().filter(|l| !l.trim().is_empty()) {
        let mut words: Vec<&str> = line.split_whitespace().collect();
        if words[0] == "row" {
            row = words[1]
                .trim_end_matches(':')
                .parse()
                .expect("a row number");
            words.drain(..2);
        }
        assert!(row > 0, "a continuation line before the first row");
        for cell in words.chunks(3) {
            assert_eq!(
                cell.len(),
                3,
                "a cell is `xN = ENTRY`: {cell:?} in {line:?}"
            );
            assert_eq!(cell[1], "=", "{line:?}");
            let col: usize = cell[0]
                .strip_prefix('x')
                .expect("a state column")
                .parse()
                .expect("a column number");
            let previous = out.insert((row, col), cell[2].to_string());
            assert!(
                previous.is_none(),
                "({row}, {col}) listed twice in the paper table"
            );
        }
    }
    out
}

/// The symbolic printer writes `-(k1 + k2 + k4)/m4` where the paper writes `-(k1+k2+k4)/m4`.
fn normalise(text: &str) -> String {
    text.chars().filter(|c| !c.is_whitespace()).collect()
}

fn symbolic_entries(m: &SymMatrix) -> BTreeMap<(usize, usize), String> {
    m.nonzeros()
        .map(|(r, c, e)| ((r + 1, c + 1), normalise(&e.to_text())))
        .collect()
}

#[test]
fn snapshot_of_a_bu_bw() {
    let s = system();
    let text = format!(
        "A:\n{}\nBu ({}):\n{}\nBw ({}):\n{}",
        s.a.to_table(&state_columns(s.states.len())),
        s.controls.join(", "),
        s.bu.to_table(&s.controls),
        s.roads.join(", "),
        s.bw.to_table(&s.roads),
    );
    insta::assert_snapshot!("quarter_7dof_a_bu_bw", text);
}

#[test]
fn a_has_exactly_the_paper_nonzeros() {
    let s = system();
    assert_eq!((s.a.rows(), s.a.cols()), (14, 14));
    let expected = paper_entries(PAPER_A);
    // Counted from the table: 7 ones, and 4 + 4 + 6 + 8 + 6 + 6 + 4 coupling terms.
    assert_eq!(expected.len(), 45);
    let actual = symbolic_entries(&s.a);
    for (at, entry) in &expected {
        assert_eq!(
            actual.get(at),
            Some(entry),
            "A{at:?}: paper {entry}, symbolic {:?}",
            actual.get(at)
        );
    }
    for (at, entry) in &actual {
        assert!(
            expected.contains_key(at),
            "A{at:?} = {entry} is not in the paper's table"
        );
    }
    assert_eq!(s.a.nonzero_count(), expected.len());
}

#[test]
fn bu_and_bw_are_the_papers() {
    let s = system();
    assert_eq!(s.controls, ["fd"]);
    assert_eq!(s.roads, ["zr"]);
    let bu: BTreeMap<_, _> = [((12, 1), "-1/msp"), ((14, 1), "1/mu")]
        .into_iter()
        .map(|(at, e)| (at, e.to_string()))
        .collect();
    let bw: BTreeMap<_, _> = [((14, 1), "kt/mu".to_string())].into_iter().collect();
    assert_eq!(symbolic_entries(&s.bu), bu);
    assert_eq!(symbolic_entries(&s.bw), bw);
    // No damper ends on the road, so the road velocity does not enter.
    assert_eq!(s.bw_rate.nonzero_count(), 0);
}

#[test]
fn the_table_parser_reads_continuation_lines() {
    // Guards the parser above: row 8 is split over two lines in the paper.
    let e = paper_entries(PAPER_A);
    assert_eq!(e.get(&(8, 10)).map(String::as_str), Some("c4/m4"));
    assert_eq!(e.get(&(8, 1)).map(String::as_str), Some("k1/m4"));
    assert_eq!(e.keys().filter(|(r, _)| *r == 8).count(), 8);
}
