//! The generated fixed-size steps agree with the generic integrators for every built-in model, at
//! default and perturbed parameters: `...Rk4::step` with `integrate::Rk4` and the system's `rk4_step`,
//! `FixedRk4::step` (the system's `rk4_affine`) with `integrate::Rk4`, and `FixedHold::step` (the
//! system's `hold`) with `integrate::Hold::step`.

use qov_core::system::fixed_step::{FixedHold, FixedRk4};
use qov_core::system::state_space::Input;
use qov_core::time::integrate::{Hold, Rk4};
use qov_models::{FullCar, FullCarPassenger, HalfCar, Quarter2Dof, Quarter3Dof, Quarter7Dof};

/// Each component within `tol` of the reference, relative to the reference's largest component.
fn assert_close(what: &str, got: &[f64], expected: &[f64], tol: f64) {
    let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0, "{what}: the reference is zero");
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        assert!(
            (g - e).abs() <= tol * scale,
            "{what}[{i}]: {g} vs {e} (scale {scale})"
        );
    }
}

/// A deterministic pseudo-random value in [-1, 1).
fn noise(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407);
    (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

macro_rules! fixed_step_tests {
    ($module:ident, $ty:ty) => {
        mod $module {
            use super::*;
            const N: usize = <$ty>::STATES;
            const NU: usize = <$ty>::CONTROLS;
            const NR: usize = <$ty>::ROADS;

            /// The default parameters and three perturbed sets (each parameter scaled by 0.6 to 1.6).
            fn parameter_sets() -> Vec<$ty> {
                let mut seed = 7u64;
                let mut sets = vec![<$ty>::default()];
                for _ in 0..3 {
                    let mut values = <$ty>::default().parameter_values();
                    for v in values.iter_mut() {
                        *v *= 1.1 + 0.5 * noise(&mut seed);
                    }
                    sets.push(<$ty>::from_parameter_values(&values));
                }
                sets
            }

            fn inputs(seed: &mut u64) -> ([f64; N], [f64; NU], [[f64; NR]; 3]) {
                let x = std::array::from_fn(|_| 0.05 * noise(seed));
                let u = std::array::from_fn(|_| 1500.0 * noise(seed));
                let w = std::array::from_fn(|_| std::array::from_fn(|_| 0.02 * noise(seed)));
                (x, u, w)
            }

            #[test]
            fn rk4_step_equals_the_generic_rk4() {
                for (k, p) in parameter_sets().iter().enumerate() {
                    let system = p.system();
                    for dt in [1e-4, 1e-3] {
                        let rk4 = system.rk4(dt);
                        assert_eq!(rk4.dt(), dt);
                        let rk4_affine = system.rk4_affine(dt);
                        assert_eq!(rk4_affine.dt(), dt);
                        let mut generic = Rk4::new(&system);
                        let mut seed = 11 + k as u64;
                        for _ in 0..20 {
                            let (x0, u, w) = inputs(&mut seed);
                            let mut fast = x0;
                            rk4.step(&mut fast, &u, &w);
                            let mut affine = x0;
                            rk4_affine.step(&mut affine, &u, &w);
                            let mut plain = x0;
                            system.rk4_step(&mut plain, &u, &w, dt);
                            let mut reference = x0;
                            fn input<'a>(u: &'a [f64], w: &'a [f64]) -> Input<'a> {
                                Input {
                                    controls: u,
                                    roads: w,
                                    road_rates: &[],
                                }
                            }
                            let (i0, i1, i2) =
                                (input(&u, &w[0]), input(&u, &w[1]), input(&u, &w[2]));
                            generic.step(&system, &mut reference, [&i0, &i1, &i2], dt);
                            assert_close("Rk4::step vs integrate::Rk4", &fast, &reference, 1e-13);
                            assert_close("rk4_step vs integrate::Rk4", &plain, &reference, 1e-13);
                            assert_close("FixedRk4 vs integrate::Rk4", &affine, &reference, 1e-13);
                        }
                    }
                }
            }

            #[test]
            fn fixed_hold_equals_integrate_hold() {
                for (k, p) in parameter_sets().iter().enumerate() {
                    let system = p.system();
                    for dt in [1e-4, 1e-3, 1e-2] {
                        let fixed = system.hold(dt);
                        assert_eq!(fixed.dt(), dt);
                        let mut hold = Hold::new(&system, dt);
                        let mut seed = 23 + k as u64;
                        let (mut a, _, _) = inputs(&mut seed);
                        let mut b = a;
                        for _ in 0..20 {
                            let (_, u, w) = inputs(&mut seed);
                            fixed.step(&mut a, &u, &w[0], &w[2]);
                            hold.step(&mut b, &u, &w[0], &w[2]);
                            assert_close("FixedHold vs Hold", &a, &b, 1e-13);
                            b = a;
                        }
                    }
                }
            }
        }
    };
}

/// Fixed-size steps of the wrong sizes for a model are errors that name the matrix, not panics.
#[test]
fn fixed_steps_of_the_wrong_size_are_errors() {
    let system = Quarter7Dof::default().system();
    let e = FixedHold::<14, 2, 1>::new(&system, 1e-3).unwrap_err();
    assert_eq!(
        (e.matrix, e.found, e.expected),
        ("controls", (14, 1), (14, 2))
    );
    assert!(e.to_string().contains("controls is 14x1"), "{e}");
    let e = FixedRk4::<14, 1, 3>::new(&system, 1e-3).unwrap_err();
    assert_eq!(
        (e.matrix, e.found, e.expected),
        ("roads[0]", (14, 1), (14, 3))
    );
    assert!(FixedRk4::<14, 1, 1>::new(&system, 1e-3).is_ok());
}

fixed_step_tests!(quarter_2dof, Quarter2Dof);
fixed_step_tests!(quarter_3dof, Quarter3Dof);
fixed_step_tests!(quarter_7dof, Quarter7Dof);
fixed_step_tests!(half_car, HalfCar);
fixed_step_tests!(full_car, FullCar);
fixed_step_tests!(full_car_passenger, FullCarPassenger);

/// `Simulation` takes a generated model's fixed-size steps when it has at most `FIXED_STEP_STATES`
/// states (the RK4 one only where no road velocity enters) and the run-time maps beyond; either way, a
/// skyhook run over the bump agrees with the same run of the run-time model (which always takes the
/// run-time maps, `integrate::Rk4Map` and `Hold`) to 1e-10 of the state's scale, with both integrators.
#[test]
fn simulations_take_the_fixed_steps_of_small_models_and_agree_with_the_runtime_model() {
    use qov_core::model::ParameterSet;
    use qov_core::system::fixed_step::FIXED_STEP_STATES;
    use qov_core::system::state_space::{RuntimeModel, StateSpace};
    use qov_core::time::control::{Law, Limits, SkyhookVariant, Suspension};
    use qov_core::time::road::{Bump, Profile, RoadInput};
    use qov_core::time::simulate::{Integrator, Options, Simulation};
    use qov_models::{BUILTIN, Visitor, with_generated};

    /// The final state of a 1 s skyhook run of `system` over the bump.
    fn run<M: StateSpace>(
        system: &M,
        road: &RoadInput,
        controller: &Suspension,
        integrator: Integrator,
    ) -> Vec<f64> {
        let options = Options {
            dt: 1e-3,
            duration: 1.0,
            integrator,
        };
        let mut sim = Simulation::new(system, road, controller.clone(), options).expect("set up");
        sim.run(&mut ()).expect("finite");
        sim.state().as_ref().to_vec()
    }
    struct Generated<'a>(&'a RoadInput, &'a Suspension);
    impl Visitor for Generated<'_> {
        type Output = (usize, bool, bool, [Vec<f64>; 2]);
        fn visit<M: StateSpace + Sync>(self, s: &M) -> Self::Output {
            let n = s.zero_state().as_ref().len();
            let runs = [Integrator::Rk4, Integrator::Zoh].map(|i| run(s, self.0, self.1, i));
            let fixed = (s.fixed_rk4(1e-3).is_some(), s.fixed_hold(1e-3).is_some());
            (n, fixed.0, fixed.1, runs)
        }
    }
    let mut small = 0;
    for b in BUILTIN {
        let model = qov_core::load(b.file, b.text).expect("a valid built-in model");
        let symbolic = qov_core::assembly::assemble(&model).expect("assembles");
        let params = ParameterSet::defaults(&model);
        let road = RoadInput::for_model(&model, params.values(), Profile::Bump(Bump::default()))
            .expect("road");
        let law = Law::Skyhook {
            gain: 3000.0,
            variant: SkyhookVariant::Classical,
        };
        let controller =
            Suspension::new(&model, params.values(), law, Limits::default()).expect("skyhook");
        let (n, rk4, hold, generated) =
            with_generated(b.name, params.iter(), Generated(&road, &controller))
                .expect("a generated type")
                .expect("the defaults apply");
        assert_eq!(hold, n <= FIXED_STEP_STATES, "{}: fixed hold", b.name);
        assert!(!rk4 || hold, "{}: fixed RK4 beyond the limit", b.name);
        small += usize::from(hold);
        let runtime = RuntimeModel::new(&symbolic, &params);
        for (k, integrator) in [Integrator::Rk4, Integrator::Zoh].into_iter().enumerate() {
            let reference = run(&runtime, &road, &controller, integrator);
            assert_close(
                &format!("{} {integrator:?}", b.name),
                &generated[k],
                &reference,
                1e-10,
            );
        }
    }
    assert!(small >= 3, "the quarter cars take the fixed steps");
}
