//! Resource limits of the model language: deep nesting, long expressions and expanding lever arms end in
//! a spanned diagnostic, in bounded time, on a small stack.
//!
//! Every case runs on a thread with a 2 MiB stack (a quarter of the main thread's 8 MiB) and must finish
//! within a time bound; inputs at the limits must load, print, evaluate, clone, serialise and drop there.

use qov_core::assembly::assemble;
use qov_core::lang::parser::{MAX_EXPRESSION_DEPTH, MAX_EXPRESSION_OPERANDS};
use qov_core::symbolic::MAX_EXPANDED_TERMS;
use std::sync::mpsc;
use std::time::{Duration, Instant};

const SMALL_STACK: usize = 2 << 20;

/// Runs `f` on a thread with a 2 MiB stack; fails if it panics, overflows (aborts the test binary) or
/// takes longer than `limit`.
fn on_small_stack<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::Builder::new()
        .stack_size(SMALL_STACK)
        .spawn(move || {
            let _ = tx.send(f());
        })
        .expect("spawn a thread");
    let out = rx
        .recv_timeout(limit)
        .unwrap_or_else(|_| panic!("did not finish within {limit:?}"));
    handle.join().expect("the thread ended cleanly");
    out
}

/// A half car whose front lever arm is `x` (line 19), and whose second road's delay is `delay` (line 24).
/// The parameters `p0`..`p7` are dimensionless, so that products of them are still lengths times `a`.
fn half_car(x: &str, delay: &str) -> String {
    format!(
        "model deep\n\
         param mb = 650 kg\nparam iy = 1100 kg*m^2\nparam a = 1.2 m\nparam b = 1.5 m\n\
         param k = 20000 N/m\nparam mu = 40 kg\nparam kt = 180000 N/m\nparam t = 0.1 s\n\
         param p0 = 0.1 1\nparam p1 = 0.1 1\nparam p2 = 0.1 1\nparam p3 = 0.1 1\n\
         param p4 = 0.1 1\nparam p5 = 0.1 1\nparam p6 = 0.1 1\nparam p7 = 0.1 1\n\
         rigid body heave = zb mass = mb pitch = th pitch_inertia = iy\n\
         point front on body x = {x}\npoint rear on body x = -b\n\
         mass wf dof = zf mass = mu\nmass wr dof = zr mass = mu\n\
         road rf\nroad rr delay = {delay}\n\
         spring kf = k front -- wf\nspring kr = k rear -- wr\n\
         spring ktf = kt wf -- rf\nspring ktr = kt wr -- rr\n"
    )
}

/// Loads `text` on a small stack and returns every diagnostic as (line, message, hint).
fn errors_of(text: String) -> Vec<(usize, String, String)> {
    on_small_stack(Duration::from_secs(20), move || {
        match qov_core::load("deep.qov", &text) {
            Ok(_) => Vec::new(),
            Err(d) => {
                let rendered = d.render();
                assert!(rendered.contains("deep.qov:"), "{rendered}");
                d.errors
                    .iter()
                    .map(|e| {
                        (
                            d.source.line_column(e.span.start).line,
                            e.message.clone(),
                            e.hint.clone().unwrap_or_default(),
                        )
                    })
                    .collect()
            }
        }
    })
}

fn nested(depth: usize, inner: &str) -> String {
    format!("{}{inner}{}", "(".repeat(depth), ")".repeat(depth))
}

#[test]
fn deep_parentheses_are_a_spanned_error() {
    let errors = errors_of(half_car(&nested(7_300, "a"), "t"));
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].0, 19, "the point's line");
    assert!(errors[0].1.contains("nested too deeply"), "{errors:?}");
    assert!(errors[0].1.contains(&MAX_EXPRESSION_DEPTH.to_string()));
    assert!(errors[0].2.contains("simplify"));
}

#[test]
fn deep_parentheses_in_a_delay_are_a_spanned_error() {
    let errors = errors_of(half_car("a", &nested(20_000, "t")));
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].0, 24, "the road's line");
    assert!(errors[0].1.contains("nested too deeply"), "{errors:?}");
}

#[test]
fn many_minus_signs_are_a_spanned_error() {
    let errors = errors_of(half_car(&format!("{}a", "- ".repeat(100_000)), "t"));
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].1.contains("nested too deeply"), "{errors:?}");
}

#[test]
fn a_flat_sum_of_15000_terms_is_a_spanned_error() {
    let sum = vec!["a"; 15_000].join(" + ");
    let errors = errors_of(half_car(&sum, "t"));
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].0, 19);
    assert!(errors[0].1.contains("expression too long"), "{errors:?}");
    assert!(errors[0].1.contains(&MAX_EXPRESSION_OPERANDS.to_string()));
    // A flat product fails the same way, at the same place.
    let product = vec!["1"; 15_000].join(" * ");
    let errors = errors_of(half_car(&format!("a * {product}"), "t"));
    assert!(errors[0].1.contains("expression too long"), "{errors:?}");
}

/// Expressions at both limits at once load on the small stack, and every later pass over them works.
#[test]
fn expressions_at_the_limits_load_on_a_small_stack() {
    // The value: (a - a + ... ) with MAX_EXPRESSION_OPERANDS operands is a (odd count: the first and the
    // last `+ a` pair up), inside MAX_EXPRESSION_DEPTH levels of `-(`...`)` pairs and parentheses.
    let n = MAX_EXPRESSION_OPERANDS - 1;
    let mut terms = vec!["a".to_string()];
    for i in 1..n {
        terms.push(if i % 2 == 1 {
            "+ a".into()
        } else {
            "- a".into()
        });
    }
    let flat = terms.join(" ");
    // n - 1 is even: the sum is a.
    assert_eq!(n % 2, 1);
    let half = MAX_EXPRESSION_DEPTH / 2;
    let x = format!("{}{flat} + 0{}", "-(".repeat(half), ")".repeat(half));
    let delay = format!(
        "{}t * 1{}",
        "(".repeat(MAX_EXPRESSION_DEPTH),
        ")".repeat(MAX_EXPRESSION_DEPTH)
    );
    let text = half_car(&x, &delay);
    on_small_stack(Duration::from_secs(60), move || {
        let model = qov_core::load("deep.qov", &text).unwrap_or_else(|d| panic!("{}", d.render()));
        let delay = model.roads[1].delay.clone().expect("a delay");
        let json = serde_json::to_string(&delay).expect("serialise the delay");
        assert!(json.contains("Binary"), "{json}");
        assert_eq!(delay.evaluate(&|_| 0.25), 0.25);
        assert!(delay.to_text().starts_with("t * 1"), "{}", delay.to_text());
        let sys = assemble(&model).expect("assembles");
        assert!(sys.a.nonzero_count() > 0);
        drop(model);
    });
    // One level more of either kind is refused.
    let too_deep = half_car(&nested(MAX_EXPRESSION_DEPTH + 1, "a"), "t");
    assert!(errors_of(too_deep)[0].1.contains("nested too deeply"));
    let too_long = half_car(&vec!["a"; MAX_EXPRESSION_OPERANDS + 1].join(" - "), "t");
    assert!(errors_of(too_long)[0].1.contains("expression too long"));
    let at_depth = half_car(&nested(MAX_EXPRESSION_DEPTH, "a"), "t");
    assert!(errors_of(at_depth).is_empty());
}

/// `a*(p0+...+p7)^4`: 330 terms; today's limit refuses it at the third factor (120 terms), fast.
#[test]
fn an_expanding_lever_arm_is_a_spanned_error_in_well_under_a_second() {
    let sum = "(p0+p1+p2+p3+p4+p5+p6+p7)";
    let x = format!("a*{sum}*{sum}*{sum}*{sum}");
    let text = half_car(&x, "t");
    let start = Instant::now();
    let errors = errors_of(text);
    let took = start.elapsed();
    assert!(took < Duration::from_secs(1), "took {took:?}");
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].0, 19);
    // (p0+..+p7)^3 has C(10, 3) = 120 distinct monomials.
    assert!(errors[0].1.contains("expands to 120 terms"), "{errors:?}");
    assert!(errors[0].1.contains(&MAX_EXPANDED_TERMS.to_string()));
}

/// `a*(p0+...+p7)^2` has C(9, 2) = 36 terms: within the limit.
#[test]
fn a_lever_arm_within_the_term_limit_assembles() {
    let sum = "(p0+p1+p2+p3+p4+p5+p6+p7)";
    let x = format!("a*{sum}*{sum}/1");
    let text = half_car(&x, "t");
    let model = on_small_stack(Duration::from_secs(20), move || {
        qov_core::load("deep.qov", &text).unwrap_or_else(|d| panic!("{}", d.render()))
    });
    let sys = assemble(&model).expect("assembles");
    assert!(sys.a.nonzero_count() > 0);
}

/// Lever arms at the term limit on a body coupled to its wheel through inerters: the exact inverse of M
/// would multiply out without bound; assembly stops at its budget of term products instead.
#[test]
fn assembly_stops_at_its_budget_of_term_products() {
    use qov_core::assembly::AssembleError;
    use qov_core::symbolic::MAX_TERM_PRODUCTS;
    let params: String = (0..MAX_EXPANDED_TERMS)
        .map(|i| format!("param q{i} = 0.01 m\n"))
        .collect();
    let x: Vec<String> = (0..MAX_EXPANDED_TERMS).map(|i| format!("q{i}")).collect();
    let x = x.join("+");
    let text = format!(
        "model lim\nparam mb = 650 kg\nparam iy = 1100 kg*m^2\nparam ix = 500 kg*m^2\n\
         param k = 1000 N/m\nparam b = 10 kg\nparam mu = 40 kg\n{params}\
         rigid body heave = zb mass = mb pitch = th pitch_inertia = iy roll = ph roll_inertia = ix\n\
         point p on body x = {x} y = {x}\npoint r on body x = -({x}) y = {x}\n\
         point s on body x = 0 y = -({x})\nmass w dof = zw mass = mu\n\
         spring k1 = k p -- w\nspring k2 = k r -- ground\nspring k3 = k s -- ground\n\
         spring k4 = k w -- ground\ninerter b1 = b p -- w\ninerter b2 = b r -- ground\n\
         inerter b3 = b s -- ground\n"
    );
    let result = on_small_stack(Duration::from_secs(120), move || {
        let model = qov_core::load("lim.qov", &text).unwrap_or_else(|d| panic!("{}", d.render()));
        assemble(&model).map(|_| ())
    });
    assert_eq!(
        result,
        Err(AssembleError::TooLarge {
            limit: MAX_TERM_PRODUCTS
        })
    );
    let message = result.unwrap_err().to_string();
    assert!(message.contains("fewer terms"), "{message}");
}

/// Sizes for `QOV_MAX_MEMORY`, and the trajectory's size: samples x (time, 2 x roads, states,
/// states / 2 accelerations, actuators, outputs) values of 8 bytes.
#[test]
fn memory_sizes_and_the_trajectory_bound() {
    use qov_core::system::state_space::RuntimeModel;
    use qov_core::time::simulate::{
        Recorder, SimulateError, format_bytes, parse_bytes, set_max_trajectory_bytes,
    };
    assert_eq!(parse_bytes("8GiB"), Some(8 << 30));
    assert_eq!(parse_bytes(" 1.5 MiB "), Some(3 << 19));
    assert_eq!(parse_bytes("2_000KB"), Some(2_000_000));
    assert_eq!(parse_bytes("512"), Some(512));
    for bad in ["", "lots", "-1GiB", "0", "1 furlong", "1e3", "NaN"] {
        assert_eq!(parse_bytes(bad), None, "{bad}");
    }
    assert_eq!(format_bytes(512), "512 B");
    assert_eq!(format_bytes(3 << 19), "1.5 MiB");
    assert_eq!(format_bytes(2 << 30), "2.0 GiB");

    let text = include_str!("../../models/quarter-2dof.qov");
    let model = qov_core::load("q.qov", text).expect("loads");
    let sys = assemble(&model).expect("assembles");
    let params = qov_core::model::ParameterSet::defaults(&model);
    let rt = RuntimeModel::new(&sys, &params);
    // 4 states, 1 road, 1 actuator, 7 outputs: 1 + 2 + 4 + 2 + 1 + 7 = 17 values a sample.
    assert_eq!(Recorder::size(&rt, 1000, 1), (1002, 17));
    assert_eq!(Recorder::size(&rt, 1000, 10), (102, 17));
    let bytes = 1002 * 17 * 8;
    set_max_trajectory_bytes(bytes);
    assert_eq!(Recorder::check_memory(&rt, 1000, 1), Ok(()));
    set_max_trajectory_bytes(bytes - 1);
    assert_eq!(
        Recorder::check_memory(&rt, 1000, 1),
        Err(SimulateError::TooMuchMemory {
            samples: 1002,
            values: 17,
            bytes,
            max: bytes - 1
        })
    );
    set_max_trajectory_bytes(qov_core::time::simulate::DEFAULT_MAX_TRAJECTORY_BYTES);
}
