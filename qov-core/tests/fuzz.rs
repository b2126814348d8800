//! Robustness: no text makes `load`, `assemble`, the evaluator or the diagnostics renderer panic.
//!
//! (a) random strings, over all of Unicode and over the language's own alphabet and vocabulary;
//! (b) the built-in models (and a half car) mutated by character, word and line edits, and truncated;
//!     about one mutant in seven still loads and goes on to assembly and evaluation.

use proptest::prelude::*;
use qov_core::assembly::assemble;
use qov_core::assembly::dense;
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;

const MODELS: [&str; 3] = [
    include_str!("../../models/quarter-2dof.qov"),
    include_str!("../../models/quarter-3dof.qov"),
    include_str!("../../models/quarter-7dof.qov"),
];

/// A half car, so that mutations also reach rigid bodies, points, lever arms, delays and inerters.
const HALF_CAR: &str = "\
model half_car \"half car\"
param mb = 650 kg
param iy = 1100 kg*m^2
param a = 1.2 m
param b = 1.5 m
param k = 20000 N/m
param c = 1500 N*s/m
param mu = 40 kg
param kt = 180000 N/m
param bi = 30 kg
param wheelbase = 2.7 m
param speed = 20 m/s
rigid body heave = zb mass = mb pitch = theta pitch_inertia = iy
point front on body x = a
point rear on body x = -b
mass wf dof = zuf mass = mu
mass wr dof = zur mass = mu
road zrf
road zrr delay = wheelbase / speed
spring kf = k front -- wf
spring kr = k rear -- wr
damper cf = c front -- wf
damper cr = c rear -- wr
inerter bf = bi front -- wf
spring ktf = kt wf -- zrf
spring ktr = kt wr -- zrr
actuator fa front -- wf
output pitch_rate = velocity(theta)
output front_deflection = deflection(front, wf)
output tyre_force = force(ktf)
";

/// Words of the language and values at the edges of what it accepts.
const VOCABULARY: &[&str] = &[
    "model",
    "param",
    "mass",
    "rigid",
    "point",
    "road",
    "spring",
    "damper",
    "inerter",
    "actuator",
    "output",
    "dof",
    "heave",
    "pitch",
    "pitch_inertia",
    "roll",
    "roll_inertia",
    "on",
    "x",
    "y",
    "delay",
    "ground",
    "displacement",
    "velocity",
    "acceleration",
    "deflection",
    "force",
    "body",
    "wheel",
    "chassis",
    "zr",
    "zu",
    "k",
    "kt",
    "mu",
    "m",
    "a",
    "=",
    "--",
    "-",
    "(",
    ")",
    ",",
    "*",
    "/",
    "+",
    "^",
    ":",
    "#",
    "\"",
    "\"d\"",
    "\n",
    "0",
    "1",
    "-1",
    "0.5",
    "1e999",
    "1e-999",
    "1.5e-2147483648",
    "1e2147483647",
    "1.2.3",
    ".5",
    "1_000",
    "kg",
    "N/m",
    "N*s/m",
    "kg*m^2",
    "m/s",
    "s",
    "N",
    "rad",
    "kg m^2",
    "m^-1",
    "furlong",
    "é",
    "\t",
    "\r",
];

/// Characters an edit may insert: the language's punctuation, and some awkward ones.
const CHARS: &[char] = &[
    ' ', '\n', '\r', '\t', '=', '-', '(', ')', ',', '*', '/', '+', '^', ':', '#', '"', '\\', '.',
    '_', 'e', 'x', 'k', '0', '1', '9', 'é', '∞', '\0', '$',
];

fn check(text: &str) {
    match qov_core::load("fuzz.qov", text) {
        Err(d) => {
            assert!(!d.errors.is_empty(), "an Err with no diagnostics");
            let _ = d.render();
            let _ = d.positions();
        }
        Ok(model) => {
            let Ok(sys) = assemble(&model) else { return };
            let params = ParameterSet::defaults(&model);
            let numeric = NumericSystem::new(&sys, &params);
            assert_eq!(numeric.a.nrows(), model.state_count());
            assert_eq!(numeric.c.nrows(), model.outputs.len());
            let _ = dense::state_space(&dense::assemble(&model, params.values()));
        }
    }
}

#[derive(Debug, Clone)]
enum Edit {
    DeleteChar(usize),
    InsertChar(usize, char),
    ReplaceChar(usize, char),
    DeleteWord(usize),
    InsertWord(usize, &'static str),
    ReplaceWord(usize, &'static str),
    SwapLines(usize, usize),
    DuplicateLine(usize),
    DeleteLine(usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let ch = proptest::sample::select(CHARS);
    let word = proptest::sample::select(VOCABULARY);
    prop_oneof![
        any::<usize>().prop_map(Edit::DeleteChar),
        (any::<usize>(), ch.clone()).prop_map(|(i, c)| Edit::InsertChar(i, c)),
        (any::<usize>(), ch).prop_map(|(i, c)| Edit::ReplaceChar(i, c)),
        any::<usize>().prop_map(Edit::DeleteWord),
        (any::<usize>(), word.clone()).prop_map(|(i, w)| Edit::InsertWord(i, w)),
        (any::<usize>(), word).prop_map(|(i, w)| Edit::ReplaceWord(i, w)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Edit::SwapLines(i, j)),
        any::<usize>().prop_map(Edit::DuplicateLine),
        any::<usize>().prop_map(Edit::DeleteLine),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(text: &str, edit: &Edit) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    let mut words: Vec<String> = text.split(' ').map(str::to_string).collect();
    let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
    let (nc, nw, nl) = (chars.len(), words.len(), lines.len());
    // Indices are taken modulo the length (plus one where the end is a valid place).
    match edit {
        Edit::DeleteChar(_) | Edit::ReplaceChar(..) if nc == 0 => {}
        Edit::DeleteChar(i) => {
            chars.remove(i % nc);
        }
        Edit::ReplaceChar(i, c) => chars[i % nc] = *c,
        Edit::InsertChar(i, c) => chars.insert(i % (nc + 1), *c),
        Edit::Truncate(i) => chars.truncate(i % (nc + 1)),
        Edit::DeleteWord(i) => {
            words.remove(i % nw);
            return words.join(" ");
        }
        Edit::InsertWord(i, w) => {
            words.insert(i % (nw + 1), w.to_string());
            return words.join(" ");
        }
        Edit::ReplaceWord(i, w) => {
            words[i % nw] = w.to_string();
            return words.join(" ");
        }
        Edit::SwapLines(i, j) => {
            lines.swap(i % nl, j % nl);
            return lines.join("\n");
        }
        Edit::DuplicateLine(i) => {
            let l = lines[i % nl].clone();
            lines.insert(i % nl, l);
            return lines.join("\n");
        }
        Edit::DeleteLine(i) => {
            lines.remove(i % nl);
            return lines.join("\n");
        }
    }
    chars.into_iter().collect()
}

fn seed_text() -> impl Strategy<Value = &'static str> {
    proptest::sample::select(vec![MODELS[0], MODELS[1], MODELS[2], HALF_CAR])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_models_never_panic(seed in seed_text(), edits in proptest::collection::vec(edit(), 1..6)) {
        let mut text = seed.to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        check(&text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn random_unicode_never_panics(text in any::<String>()) {
        check(&text);
    }

    #[test]
    fn random_strings_over_the_alphabet_never_panic(text in "[a-z0-9_ =*/^()\",:#.\\\\\n\t-]{0,200}") {
        check(&text);
    }

    #[test]
    fn random_word_soups_never_panic(
        words in proptest::collection::vec(proptest::sample::select(VOCABULARY), 0..80),
    ) {
        check(&words.join(" "));
    }
}

#[test]
fn unmutated_seeds_load() {
    // The mutation tests start from valid texts.
    for text in MODELS.iter().chain([&HALF_CAR]) {
        qov_core::load("seed.qov", text).unwrap_or_else(|d| panic!("{}", d.render()));
        check(text);
    }
}

#[test]
fn edits_do_what_they_say() {
    assert_eq!(apply("ab\ncd", &Edit::SwapLines(0, 1)), "cd\nab");
    assert_eq!(apply("ab cd", &Edit::ReplaceWord(1, "x")), "ab x");
    assert_eq!(apply("aé", &Edit::DeleteChar(1)), "a");
    assert_eq!(apply("abc", &Edit::Truncate(1)), "a");
    assert_eq!(apply("", &Edit::DeleteChar(5)), "");
    assert_eq!(apply("abc", &Edit::InsertChar(3, 'z')), "abcz");
    assert_eq!(apply("abc", &Edit::InsertChar(5, 'z')), "azbc");
}
