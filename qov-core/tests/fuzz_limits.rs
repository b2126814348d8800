//! Robustness at the language's size limits: deep nesting, long expressions, long names and random bytes
//! never abort, panic or hang. Each case runs on a 2 MiB stack (a quarter of the main thread's) within a
//! time bound, so an unbounded recursion or expansion fails the case instead of passing by luck.

use proptest::prelude::*;
use qov_core::assembly::assemble;
use qov_core::lang::parser::{MAX_EXPRESSION_DEPTH, MAX_EXPRESSION_OPERANDS};
use qov_core::model::ParameterSet;
use qov_core::system::NumericSystem;
use std::sync::mpsc;
use std::time::Duration;

/// Loads `text` and, when it loads, assembles and evaluates it; renders any diagnostics.
fn check(text: &str) {
    match qov_core::load("fuzz.qov", text) {
        Err(d) => {
            assert!(!d.errors.is_empty(), "an Err with no diagnostics");
            let rendered = d.render();
            assert!(rendered.contains("fuzz.qov"));
            // Shown lines never carry a raw control character (but tabs and line breaks).
            assert!(
                !rendered
                    .chars()
                    .any(|c| c.is_control() && c != '\n' && c != '\t'),
                "{rendered:?}"
            );
        }
        Ok(model) => {
            if let Ok(sys) = assemble(&model) {
                let params = ParameterSet::defaults(&model);
                let numeric = NumericSystem::new(&sys, &params);
                assert_eq!(numeric.a.nrows(), model.state_count());
            }
        }
    }
}

/// [`check`] on a thread with a 2 MiB stack, failing past `limit`.
fn check_bounded(text: String, limit: Duration) {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            check(&text);
            let _ = tx.send(());
        })
        .expect("spawn a thread");
    match rx.recv_timeout(limit) {
        Ok(()) => handle.join().expect("no panic"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            // The thread ended without sending: it panicked; re-raise its panic.
            if let Err(p) = handle.join() {
                std::panic::resume_unwind(p);
            }
        }
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("no answer within {limit:?}"),
    }
}

/// A quarter car whose body carries a point with the lever arm `x` and whose road has the delay `delay`.
fn with_expressions(x: &str, delay: &str) -> String {
    format!(
        "model f\nparam mb = 650 kg\nparam iy = 1100 kg*m^2\nparam a = 1.2 m\nparam k = 20000 N/m\n\
         param mu = 40 kg\nparam kt = 180000 N/m\nparam t = 0.1 s\nparam n = 2 1\n\
         rigid body heave = zb mass = mb pitch = th pitch_inertia = iy\n\
         point front on body x = {x}\nmass wf dof = zf mass = mu\nroad rf delay = {delay}\n\
         spring kf = k front -- wf\nspring ktf = kt wf -- rf\nspring kb = k body -- ground\n"
    )
}

/// One piece of an expression's text.
#[derive(Debug, Clone)]
enum Piece {
    Open,
    Close,
    Minus,
    Operand(&'static str),
    Operator(&'static str),
}

fn piece() -> impl Strategy<Value = Piece> {
    prop_oneof![
        3 => Just(Piece::Open),
        3 => Just(Piece::Close),
        2 => Just(Piece::Minus),
        3 => proptest::sample::select(vec!["a", "n", "t", "2", "0.5", "0", "1e300", "k", "zz"]).prop_map(Piece::Operand),
        3 => proptest::sample::select(vec!["+", "-", "*", "/"]).prop_map(Piece::Operator),
    ]
}

fn text_of(pieces: &[Piece]) -> String {
    pieces
        .iter()
        .map(|p| match p {
            Piece::Open => "(",
            Piece::Close => ")",
            Piece::Minus => "- ",
            Piece::Operand(s) | Piece::Operator(s) => s,
        })
        .collect::<Vec<_>>()
        .join(" ")
}

const LIMIT: Duration = Duration::from_secs(20);

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Nesting around and beyond the depth limit, with or without balanced parentheses.
    #[test]
    fn deep_nesting_never_aborts(
        depth in 0..8 * MAX_EXPRESSION_DEPTH,
        minus_every in 1usize..6,
        balanced in any::<bool>(),
        inner in "[a-z0-9+*/ -]{0,12}",
        in_delay in any::<bool>(),
    ) {
        let mut open = String::new();
        for i in 0..depth {
            open.push_str(if i % minus_every == 0 { "-(" } else { "(" });
        }
        let close = ")".repeat(if balanced { depth } else { depth / 2 });
        let e = format!("{open}a{inner}{close}");
        let text = if in_delay { with_expressions("a", &e) } else { with_expressions(&e, "t") };
        check_bounded(text, LIMIT);
    }

    /// Random expressions of every shape, short and past the operand limit.
    #[test]
    fn random_expressions_never_abort(
        pieces in proptest::collection::vec(piece(), 0..64),
        repeat in 1usize..(2 * MAX_EXPRESSION_OPERANDS / 16),
    ) {
        let unit = text_of(&pieces);
        let e = vec![unit.as_str(); repeat].join(" + ");
        check_bounded(with_expressions(&e, "t"), LIMIT);
        check_bounded(with_expressions("a", &e), LIMIT);
    }

    /// Flat sums and products of many terms, around the operand limit, and products that expand.
    #[test]
    fn long_and_expanding_expressions_never_hang(
        terms in 1..3 * MAX_EXPRESSION_OPERANDS,
        op in proptest::sample::select(vec![" + ", " - ", " * ", "*(n+a/a)*"]),
    ) {
        let e = format!("a{}", format!("{op}n").repeat(terms.min(5_000)));
        check_bounded(with_expressions(&e, "t"), LIMIT);
    }

    /// Names of up to 100,000 characters in every place a name goes.
    #[test]
    fn long_names_never_panic(
        len in 1usize..100_000,
        ch in proptest::sample::select(vec!['a', 'z', '_', 'é', '9']),
        place in 0usize..5,
    ) {
        let name: String = std::iter::once('x').chain(std::iter::repeat_n(ch, len)).collect();
        let text = match place {
            0 => format!("model {name}\nparam m = 1 kg\n"),
            1 => with_expressions(&name, "t"),
            2 => format!("{}param {name} = 1 kg\n", with_expressions("a", "t")),
            3 => format!("{}output {name} = velocity(zb)\noutput o = force({name})\n", with_expressions("a", "t")),
            _ => format!("{}spring {name} = k wf -- {name}\n", with_expressions("a", "t")),
        };
        check_bounded(text, LIMIT);
    }

    /// Random bytes, read as a user's file would be (lossily as UTF-8), with and without a leading BOM.
    #[test]
    fn random_bytes_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..4096),
        bom in any::<bool>(),
    ) {
        let mut text = String::from_utf8_lossy(&bytes).into_owned();
        if bom {
            text.insert(0, '\u{feff}');
        }
        check_bounded(text, LIMIT);
    }
}
