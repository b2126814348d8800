//! One test per class of error in a .qov text: the message, the 1-based line and column of the first
//! diagnostic, the number of diagnostics, and the caret under the place in the rendered report.

use qov_core::Diagnostics;

/// A valid two-mass model of 11 lines; each test appends its bad lines from line 12 on.
const BASE: &str = "\
param m = 100 kg
param mw = 40 kg
param k = 20000 N/m
param c = 1500 N*s/m
param kt = 180000 N/m
mass body dof = zs mass = m
mass wheel dof = zu mass = mw
road zr
spring k body -- wheel
damper c body -- wheel
spring kt wheel -- zr
";

fn errors_of(text: &str) -> Diagnostics {
    match qov_core::load("test.qov", text) {
        Ok(_) => panic!("expected errors, the model loaded:\n{text}"),
        Err(d) => d,
    }
}

/// Loads `text`, expecting `count` errors, the first at `line`:`column` with `message` in its message.
fn expect(text: &str, count: usize, line: usize, column: usize, message: &str) -> Diagnostics {
    let d = errors_of(text);
    let rendered = d.render();
    let positions = d.positions();
    assert_eq!(positions.len(), count, "{rendered}");
    let (l, c, m) = &positions[0];
    assert_eq!(
        (*l, *c),
        (line, column),
        "first error at {l}:{c}, expected {line}:{column}\n{rendered}"
    );
    assert!(
        m.contains(message),
        "message {m:?} does not contain {message:?}"
    );
    // The report shows `N | <the line>` and the caret under the column.
    let source_line = text.lines().nth(line - 1).unwrap_or("");
    let pad = " ".repeat(line.to_string().len());
    let shown = format!(
        "{line} | {source_line}\n{pad} | {}^",
        " ".repeat(column - 1)
    );
    assert!(
        rendered.contains(&shown),
        "no caret line {shown:?} in\n{rendered}"
    );
    assert!(
        rendered.contains(&format!("--> test.qov:{line}:{column}")),
        "{rendered}"
    );
    assert!(rendered.ends_with(&format!(
        "{count} error{} in test.qov",
        if count == 1 { "" } else { "s" }
    )));
    d
}

fn with_base(extra: &str) -> String {
    assert_eq!(BASE.lines().count(), 11);
    format!("{BASE}{extra}")
}

fn hint(d: &Diagnostics) -> &str {
    d.errors[0].hint.as_deref().unwrap_or("")
}

#[test]
fn the_base_model_is_valid() {
    qov_core::load("test.qov", BASE).unwrap_or_else(|d| panic!("{}", d.render()));
}

// ---- parse errors ----

#[test]
fn missing_equals_sign() {
    let d = expect(
        &with_base("param q 5 N/m\n"),
        1,
        12,
        9,
        "expected `=`, found number `5`",
    );
    assert!(hint(&d).contains("param NAME = VALUE UNIT"));
}

#[test]
fn bad_number() {
    expect(
        &with_base("param q = 1.2.3 N/m\n"),
        1,
        12,
        11,
        "`1.2.3` is not a valid number",
    );
}

#[test]
fn unknown_unit() {
    let d = expect(
        &with_base("param q = 5 furlong\n"),
        1,
        12,
        13,
        "unknown unit `furlong`",
    );
    assert!(hint(&d).contains("N*s/m"));
}

#[test]
fn unknown_statement_keyword_with_a_suggestion() {
    let d = expect(
        &with_base("sprung k body -- wheel\n"),
        1,
        12,
        1,
        "unknown statement `sprung`",
    );
    assert_eq!(hint(&d), "did you mean `spring`?");
}

#[test]
fn unterminated_string() {
    expect(
        &with_base("param q = 5 N/m \"open\n"),
        1,
        12,
        17,
        "unterminated string",
    );
}

#[test]
fn unexpected_character() {
    expect(
        &with_base("param q = 5 N/m $\n"),
        1,
        12,
        17,
        "unexpected character `$`",
    );
}

#[test]
fn several_bad_lines_are_all_reported() {
    let text = with_base("param = 1 kg\nsprung k body -- wheel\nparam q = 1 furlong\n");
    let d = expect(&text, 3, 12, 7, "expected the parameter's name, found `=`");
    let at: Vec<(usize, usize)> = d.positions().iter().map(|(l, c, _)| (*l, *c)).collect();
    assert_eq!(at, [(12, 7), (13, 1), (14, 13)]);
    assert!(d.positions()[1].2.contains("unknown statement `sprung`"));
    assert!(d.positions()[2].2.contains("unknown unit `furlong`"));
}

#[test]
fn unknown_output_kind_with_a_suggestion() {
    let d = expect(
        &with_base("output q = acceleraton(body)\n"),
        1,
        12,
        12,
        "unknown output kind `acceleraton`",
    );
    assert_eq!(hint(&d), "did you mean `acceleration`?");
}

#[test]
fn non_finite_value() {
    expect(
        &with_base("param big = 1e999 kg\n"),
        1,
        12,
        13,
        "`1e999` is too large to be a finite number",
    );
}

// ---- names ----

#[test]
fn unknown_parameter_with_a_suggestion() {
    let d = expect(
        &with_base("spring kk body -- wheel\n"),
        1,
        12,
        8,
        "unknown parameter `kk`",
    );
    assert_eq!(hint(&d), "did you mean `k`?");
}

#[test]
fn unknown_place_with_a_suggestion() {
    let d = expect(
        &with_base("spring k2 = k body -- whel\n"),
        1,
        12,
        23,
        "unknown place `whel`",
    );
    assert_eq!(hint(&d), "did you mean `wheel`?");
}

#[test]
fn duplicate_parameter() {
    let d = expect(
        &with_base("param k = 3 N/m\n"),
        1,
        12,
        7,
        "parameter `k` is declared twice",
    );
    assert!(
        d.render().contains("note: first declared at test.qov:3:7"),
        "{}",
        d.render()
    );
}

#[test]
fn duplicate_place_name() {
    let d = expect(
        &with_base("road body\n"),
        1,
        12,
        6,
        "the name `body` is already used",
    );
    assert!(
        d.render().contains("note: first used at test.qov:6:6"),
        "{}",
        d.render()
    );
}

#[test]
fn duplicate_element_name() {
    // An element is named after its coefficient unless named explicitly.
    let d = expect(
        &with_base("spring k body -- ground\n"),
        1,
        12,
        8,
        "element name `k` is used twice",
    );
    assert!(
        d.render().contains("note: first used at test.qov:9:8"),
        "{}",
        d.render()
    );
}

#[test]
fn unknown_element_in_force() {
    let d = expect(
        &with_base("output q = force(kx)\n"),
        1,
        12,
        18,
        "unknown element `kx`",
    );
    assert_eq!(hint(&d), "did you mean `k`?");
}

// ---- topology ----

#[test]
fn element_joining_a_place_to_itself() {
    expect(
        &with_base("spring k2 = k body -- body\n"),
        1,
        12,
        15,
        "this spring joins `body` to itself",
    );
}

#[test]
fn element_joining_two_points_at_the_same_place() {
    let text = "\
param m = 100 kg
param iy = 50 kg*m^2
param k = 1000 N/m
param a = 1 m
rigid b heave = z mass = m pitch = th pitch_inertia = iy
point p on b x = a
point q on b x = a
spring kf = k p -- ground
spring kr = k b -- ground
spring kq = k p -- q
";
    expect(text, 1, 10, 15, "this spring joins `p` to itself");
}

#[test]
fn element_connecting_no_body() {
    expect(
        &with_base("spring k2 = k zr -- ground\n"),
        1,
        12,
        1,
        "this spring connects no body",
    );
}

#[test]
fn body_with_no_elements() {
    expect(
        &with_base("mass lonely dof = zl mass = m\n"),
        1,
        12,
        6,
        "body `lonely` is connected to nothing",
    );
}

#[test]
fn bodies_with_no_spring_path_to_ground() {
    let text =
        with_base("mass a dof = za mass = m\nmass b dof = zb mass = m\nspring ka = k a -- b\n");
    let d = expect(
        &text,
        2,
        12,
        6,
        "body `a` (DOF `za`) has no spring path to ground or a road input",
    );
    assert!(
        d.positions()[1]
            .2
            .contains("body `b` (DOF `zb`) has no spring path")
    );
}

#[test]
fn a_damper_alone_is_no_spring_path() {
    expect(
        &with_base("mass a dof = za mass = m\ndamper ca = c a -- ground\n"),
        1,
        12,
        6,
        "has no spring path",
    );
}

#[test]
fn pitch_without_restoring_stiffness() {
    // One spring at the centre of mass restrains heave but not pitch.
    let text = "\
param m = 100 kg
param iy = 50 kg*m^2
param k = 1000 N/m
rigid b heave = z mass = m pitch = th pitch_inertia = iy
spring k b -- ground
";
    expect(
        text,
        1,
        4,
        7,
        "DOF `th` of body `b` has no restoring stiffness",
    );
}

#[test]
fn model_without_bodies() {
    expect("param m = 1 kg\n", 1, 1, 1, "the model declares no body");
    expect("model empty\n", 1, 1, 7, "the model declares no body");
    expect("", 1, 1, 1, "the model declares no body");
}

// ---- values and units ----

#[test]
fn non_positive_mass() {
    let d = expect(
        &with_base("param m0 = 0 kg\nmass a dof = za mass = m0\nspring ka = k a -- ground\n"),
        1,
        12,
        12,
        "parameter `m0`, a mass, must be positive; found 0",
    );
    assert!(
        d.render().contains("note: used at test.qov:13:24"),
        "{}",
        d.render()
    );
}

#[test]
fn negative_damping() {
    expect(
        &with_base("param cn = -5 N*s/m\ndamper cn body -- ground\n"),
        1,
        12,
        12,
        "parameter `cn`, a damping coefficient, must not be negative; found -5",
    );
}

#[test]
fn zero_damping_is_allowed() {
    qov_core::load(
        "test.qov",
        &with_base("param c0 = 0 N*s/m\ndamper c0 body -- ground\n"),
    )
    .unwrap_or_else(|d| panic!("{}", d.render()));
}

#[test]
fn zero_stiffness() {
    expect(
        &with_base("param k0 = 0 N/m\nspring k0 body -- ground\n"),
        1,
        12,
        12,
        "parameter `k0`, a stiffness, must be positive; found 0",
    );
}

#[test]
fn unit_mismatch() {
    let d = expect(
        &with_base("param ks = 5 N*s/m\nspring ks body -- ground\n"),
        1,
        13,
        8,
        "unit mismatch: `ks` is used as a stiffness (N/m) but declared in N*s/m",
    );
    assert!(
        d.render().contains("note: unit declared at test.qov:12:14"),
        "{}",
        d.render()
    );
}

#[test]
fn lever_arm_that_is_not_a_length() {
    let text = "\
param m = 100 kg
param iy = 50 kg*m^2
param k = 1000 N/m
param a = 1 m
rigid b heave = z mass = m pitch = th pitch_inertia = iy
point front on b x = a
point rear on b x = m
spring kf = k front -- ground
spring kr = k rear -- ground
";
    expect(
        text,
        1,
        7,
        21,
        "a lever arm must be a length (m), this is kg",
    );
}

#[test]
fn lever_arm_on_a_body_without_pitch() {
    let d = expect(
        &with_base("param a = 1 m\npoint p on body x = a\n"),
        1,
        13,
        21,
        "body `body` has no pitch DOF, so `x` has no effect",
    );
    assert!(hint(&d).contains("rigid"));
}

#[test]
fn lever_arm_with_an_unrepresentable_exponent_is_an_error_not_a_panic() {
    let text = "\
param m = 100 kg
param iy = 50 kg*m^2
param k = 1000 N/m
rigid b heave = z mass = m pitch = th pitch_inertia = iy
point p on b x = 1.5e-2147483648
spring k b -- ground
spring kp = k p -- ground
";
    expect(text, 1, 5, 18, "cannot be used as an exact lever arm");
    // Beyond the exact range, a lever arm is reported rather than dropped.
    let tiny = text.replace("1.5e-2147483648", "1e-500");
    expect(
        &tiny,
        1,
        5,
        18,
        "`1e-500` cannot be used as an exact lever arm",
    );
}

#[test]
fn inerter_to_a_road() {
    expect(
        &with_base("param b = 10 kg\ninerter b wheel -- zr\n"),
        1,
        13,
        1,
        "an inerter to a road input needs the road's acceleration",
    );
}

#[test]
fn acceleration_output_of_a_road() {
    expect(
        &with_base("output ar = acceleration(zr)\n"),
        1,
        12,
        26,
        "`zr` is a road: its acceleration is not an input",
    );
}

// ---- coefficient expressions and derived parameters ----

#[test]
fn wrong_units_in_a_coefficient_expression() {
    let d = expect(
        &with_base("spring kk = k*m body -- wheel\n"),
        1,
        12,
        13,
        "unit mismatch: the spring coefficient `k * m` is in kg^2/s^2, but must be a stiffness (N/m)",
    );
    assert!(d.render().contains("expected N/m, found kg^2/s^2"));
}

#[test]
fn wrong_units_in_a_derived_parameter() {
    let d = expect(
        &with_base("param kt2 = kt/m N/m\n"),
        1,
        12,
        13,
        "unit mismatch: `kt / m` is in 1/s^2, but `kt2` is declared in N/m",
    );
    // The note points at the declared unit.
    assert!(d.render().contains("unit declared"), "{}", d.render());
}

#[test]
fn unknown_name_in_a_coefficient_expression() {
    let d = expect(
        &with_base("spring kk = 2*kq body -- wheel\n"),
        1,
        12,
        15,
        "unknown parameter `kq`",
    );
    assert!(hint(&d).contains("did you mean `k"), "{}", hint(&d));
}

#[test]
fn unknown_name_in_a_derived_parameter() {
    expect(
        &with_base("param k2 = 2*kk N/m\n"),
        1,
        12,
        14,
        "unknown parameter `kk`",
    );
}

#[test]
fn cycle_of_derived_parameters() {
    let d = expect(
        &with_base("param ka = 2*kb N/m\nparam kb = kc/2 N/m\nparam kc = ka + k N/m\n"),
        1,
        12,
        12,
        "derived parameter `ka` depends on itself: ka -> kb -> kc -> ka",
    );
    assert!(d.render().contains("next in the cycle"));
}

#[test]
fn a_parameter_that_is_its_own_expression() {
    expect(
        &with_base("param ka = ka*2 N/m\n"),
        1,
        12,
        12,
        "derived parameter `ka` depends on itself: ka -> ka",
    );
}

#[test]
fn a_derived_parameter_declared_twice() {
    expect(
        &with_base("param k = 2*kt N/m\n"),
        1,
        12,
        7,
        "parameter `k` is declared twice",
    );
}

#[test]
fn a_non_integer_exponent() {
    let d = expect(
        &with_base("spring kk = k*2^0.5 body -- wheel\n"),
        1,
        12,
        16,
        "`0.5` is not an allowed exponent",
    );
    assert!(hint(&d).contains("whole number"));
}

#[test]
fn a_coefficient_negative_at_the_defaults() {
    expect(
        &with_base("damper cc = c - 2*c body -- wheel\n"),
        1,
        12,
        13,
        "the damper coefficient `c - (2 * c)` is -1500; it is a damping coefficient, must not be negative",
    );
}

#[test]
fn a_derived_parameter_in_a_lever_arm() {
    let text = "param m = 100 kg\nparam i = 20 kg*m^2\nparam k = 1000 N/m\nparam a = 1 m\n\
                param a2 = 2*a m\nrigid b heave = z mass = m pitch = p pitch_inertia = i\n\
                point f on b x = a2\npoint r on b x = -a\nspring k f -- ground\nspring kr = k r -- ground\n";
    expect(
        text,
        1,
        7,
        18,
        "`a2` is a derived parameter, which lever arms and delays cannot use",
    );
}

#[test]
fn a_derived_parameter_as_a_mass() {
    let d = expect(
        &with_base(
            "param m2 = 2*m kg\nmass extra dof = ze mass = m2\nspring ke = k extra -- ground\n",
        ),
        1,
        13,
        28,
        "`m2` is a derived parameter; a mass names a plain parameter",
    );
    assert!(hint(&d).contains("declare `m2` with a value"));
}

#[test]
fn powers_of_powers_past_the_limit() {
    // (m^16)^16 = m^256 passes, (m^256)^16 = m^4096 is refused before any exponent can overflow.
    expect(
        &with_base("param r = 2 1\nspring kk = k*r^16^16^16^16^16^16^16^16 body -- wheel\n"),
        1,
        13,
        15,
        "powers too high: the expression reaches a power beyond 1024",
    );
    expect(
        &with_base("param l = 2 m\nspring kk = k*l^16^16^16^16^16^16^16^16/l^2 body -- wheel\n"),
        1,
        13,
        15,
        "powers too high: the expression reaches a power beyond 1024",
    );
}

#[test]
fn unknown_node_with_a_suggestion() {
    // `top` is declared; `topp` is not.
    let d = expect(
        &with_base(
            "param kb = 150000 N/m\nnode top\nspring kb body -- topp\ndamper cn = c top -- wheel\n",
        ),
        1,
        14,
        19,
        "unknown place `topp`",
    );
    assert!(hint(&d).contains("did you mean `top`?"), "{}", d.render());
}

#[test]
fn node_on_one_spring_is_fixed_by_nothing() {
    let d = expect(
        &with_base("param kb = 150000 N/m\nnode top\nspring kb body -- top\n"),
        1,
        13,
        6,
        "node `top` is held by one element only (`kb`): nothing fixes it",
    );
    assert!(
        hint(&d).contains("connect a second element"),
        "{}",
        d.render()
    );
}

#[test]
fn node_with_one_damper_is_fixed_by_nothing() {
    expect(
        &with_base("node top\ndamper cn = c top -- wheel\n"),
        1,
        12,
        6,
        "node `top` is held by one element only (`cn`)",
    );
}

#[test]
fn node_connected_to_nothing() {
    let d = expect(
        &with_base("node top \"unused\"\n"),
        1,
        12,
        6,
        "node `top` is connected to nothing",
    );
    assert!(hint(&d).contains("or remove it"), "{}", d.render());
}

#[test]
fn node_between_dampers_only_is_free_to_drift() {
    let d = expect(
        &with_base("node top\ndamper c1 = c body -- top\ndamper c2 = c top -- wheel\n"),
        1,
        12,
        6,
        "node `top` is joined only by dampers: nothing fixes its position",
    );
    assert!(hint(&d).contains("c1*c2/(c1 + c2)"), "{}", d.render());
}

#[test]
fn node_between_inerters_only_has_nothing_to_fix_its_velocity() {
    let d = expect(
        &with_base(
            "param b = 100 kg\nnode top\ninerter b1 = b body -- top\ninerter b2 = b top -- wheel\n",
        ),
        1,
        13,
        6,
        "node `top` is joined only by inerters",
    );
    assert!(hint(&d).contains("b1*b2/(b1 + b2)"), "{}", d.render());
}

#[test]
fn a_mass_declaration_on_a_node_is_an_error() {
    let d = expect(
        &with_base("node top mass = m\n"),
        1,
        12,
        10,
        "a node takes no `mass`",
    );
    assert!(
        hint(&d).contains("mass top dof = z mass = m"),
        "{}",
        d.render()
    );
}

#[test]
fn maxwell_element_alone_leaves_the_body_free_to_drift() {
    // A mass on a spring in series with a damper to the road, and nothing else: it creeps under any
    // steady force.
    let text = "\
param m = 100 kg
param k = 20000 N/m
param c = 1500 N*s/m
mass body dof = zs mass = m
node joint
road zr
spring k body -- joint
damper c joint -- zr
";
    let d = expect(text, 2, 4, 6, "body `body` (DOF `zs`) has no spring path");
    assert!(
        hint(&d).contains("nor a node reached through one"),
        "{}",
        d.render()
    );
    assert!(
        d.render().contains("node `joint` has no spring path"),
        "{}",
        d.render()
    );
}

#[test]
fn nodes_joined_by_a_spring_between_dampers_have_no_spring_path() {
    // A damper, a spring and a damper in series between the bodies: both nodes creep together.
    let d = expect(
        &with_base(
            "param k2 = 5000 N/m\nnode fa\nnode fb\ndamper c1 = c body -- fa\nspring k2 fa -- fb\ndamper c2 = c fb -- wheel\n",
        ),
        2,
        13,
        6,
        "node `fa` has no spring path to ground or a road input",
    );
    assert_eq!(d.positions()[1].0, 14, "{}", d.render());
    assert!(d.positions()[1].2.contains("node `fb`"), "{}", d.render());
    assert!(hint(&d).contains("join `fa` by springs"), "{}", d.render());
}

#[test]
fn actuator_on_a_node_is_an_error() {
    expect(
        &with_base(
            "param kb = 150000 N/m\nnode top\nspring kb body -- top\ndamper cn = c top -- wheel\nactuator f top -- wheel\n",
        ),
        1,
        16,
        12,
        "actuator `f` ends on node `top`",
    );
}

#[test]
fn output_of_a_node_motion_is_an_error() {
    let d = expect(
        &with_base(
            "param kb = 150000 N/m\nnode top\nspring kb body -- top\ndamper cn = c top -- wheel\noutput travel = deflection(body, top)\n",
        ),
        1,
        16,
        34,
        "output `travel` measures the motion of node `top`",
    );
    assert!(hint(&d).contains("force(NAME)"), "{}", d.render());
}

#[test]
fn node_name_clashing_with_a_generated_name() {
    expect(
        &with_base(
            "param kb = 150000 N/m\nnode zs_dot\nspring kb body -- zs_dot\ndamper cn = c zs_dot -- wheel\n",
        ),
        1,
        13,
        6,
        "the name `zs_dot` is already the velocity state of DOF `zs`",
    );
}

// ---- roles ----

#[test]
fn roles_on_the_right_elements_load() {
    let m = qov_core::load(
        "test.qov",
        &with_base(
            "actuator f body -- wheel\noutput travel = deflection(body, wheel)\n\
             role tyre kt\nrole travel travel limit = 3 cm\nrole comfort body\nrole suspension f\n",
        ),
    )
    .unwrap_or_else(|d| panic!("{}", d.render()));
    assert_eq!(m.roles.tyres, vec![2]);
    assert_eq!(m.roles.comfort, vec![0]);
    assert_eq!(m.roles.suspension, vec![0]);
    assert_eq!(m.roles.travel.len(), 1);
    assert!((m.roles.travel[0].limit - 0.03).abs() < 1e-15);
    assert_eq!(m.tyres().len(), 1);
}

#[test]
fn a_tyre_role_on_a_spring_between_bodies() {
    let d = expect(
        &with_base("role tyre k\n"),
        1,
        12,
        11,
        "spring `k` (body -- wheel) does not join a body to a road",
    );
    assert!(hint(&d).contains("road"), "{}", d.render());
}

#[test]
fn a_tyre_role_on_a_damper() {
    expect(
        &with_base("role tyre c\n"),
        1,
        12,
        11,
        "`c` is a damper; a tyre is a spring",
    );
}

#[test]
fn a_comfort_role_on_an_element() {
    let d = expect(
        &with_base("role comfort kt\n"),
        1,
        12,
        14,
        "`kt` is an element; the `comfort` role needs a body or its vertical DOF",
    );
    assert!(hint(&d).contains("body, wheel"), "{}", d.render());
}

#[test]
fn a_comfort_role_on_a_road() {
    expect(
        &with_base("role comfort zr\n"),
        1,
        12,
        14,
        "`zr` is a road; a comfort point is a body's vertical DOF",
    );
}

#[test]
fn a_suspension_role_on_a_spring() {
    expect(
        &with_base("actuator f body -- wheel\nrole suspension k\n"),
        1,
        13,
        17,
        "`k` is an element; the `suspension` role needs an actuator",
    );
}

#[test]
fn a_travel_role_without_a_limit_or_on_a_force() {
    expect(
        &with_base("actuator f body -- wheel\nrole travel f\n"),
        1,
        13,
        13,
        "the travel role of `f` needs its limit",
    );
    expect(
        &with_base("output load = force(kt)\nrole travel load limit = 25 mm\n"),
        1,
        13,
        13,
        "output `load` is not a deflection",
    );
}

#[test]
fn a_limit_in_the_wrong_unit_or_on_another_role() {
    let d = expect(
        &with_base("actuator f body -- wheel\nrole travel f limit = 25 s\n"),
        1,
        13,
        26,
        "`s` is not a unit of length",
    );
    assert!(hint(&d).contains("mm"), "{}", d.render());
    expect(
        &with_base("role tyre kt limit = 25 mm\n"),
        1,
        12,
        14,
        "a `tyre` role takes no limit",
    );
}

#[test]
fn an_unknown_role_with_a_suggestion() {
    let d = expect(
        &with_base("role tire kt\n"),
        1,
        12,
        6,
        "unknown role `tire`",
    );
    assert!(hint(&d).contains("tyre"), "{}", d.render());
}

#[test]
fn a_role_given_twice() {
    expect(
        &with_base("role tyre kt\nrole tyre kt\n"),
        1,
        13,
        11,
        "`kt` is given the role `tyre` twice",
    );
}
